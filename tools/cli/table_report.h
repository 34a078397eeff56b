#pragma once
// aero_table's results and how they are written: DIR/table.md in the form of the thesis'
// Tables 5 and 6, and DIR/table.json from its schema (table.proto).
#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace aero::table {

struct Case {
  std::string plant;                      // linear | nonlinear | identified
  std::string test;                       // test1 | test2 | test1_edited
  std::string plant_file, scenario_file;  // relative to the config dir, or a path
  std::string name() const { return plant + "_" + test; }
};

// The no-preview bound of a case (docs/CONTROLLERS.md, "The bound"), NAN when not computed.
struct CaseBound {
  double pi = NAN;
  bool converged = false;
  bool exact = false;  // convex: the optimum; else a local one, an upper estimate
  double relative_gap = 0.0;
  std::string anchor;
};

// "5.34", "4.56*" (an upper estimate), "5.23*†" (not converged either).
std::string bound_text(const CaseBound& b, int digits);
// A number with `digits` decimals; "—" when it could not be computed.
std::string fmt(double v, int digits = 1);

struct Cell {
  std::string controller, plant, test;
  double pi = NAN, max_pitch_deg = NAN, saturated_fraction = NAN, seconds = NAN;
  double settled_error_deg = NAN;  // RMS of |e| over the last 2 s of every hold
  bool finite = false;
  std::string error;
};

// What the command line asks for: the rows, the cases, what the controllers see.
struct Request {
  std::string out_dir, config_dir, estimator_name, sensors_name, identified, cache;
  std::optional<std::uint64_t> seed;
  std::uint64_t seed_used = 0;  // the sensors' noise seed; 0: no noise to draw
  std::vector<std::string> controllers;
  std::vector<Case> cases;
  bool plots = true, with_bound = true;
};

struct Results {
  std::vector<Cell> cells;
  std::map<std::string, CaseBound> bounds;
};

void write_markdown(const Request& q, const Results& res);
void write_table_json(const Request& q, const Results& res);

}  // namespace aero::table
