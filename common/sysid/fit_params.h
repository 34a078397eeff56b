#pragma once
// What identification may move in the one model (aero/model/plant_model.h): each value with
// its prior (the declared model's value and a stated uncertainty), the bounds of the search and
// the range an AERO can have; and the candidate parts the search may add. Both follow the
// body: a rigid body's are the thesis' physical values (sec. 6.2.1), a linear body's the
// entries of Eq. 156 and the parts' accelerations.
#include <functional>
#include <string>
#include <vector>

#include "aero/model/parts.h"
#include "aero/model/plant_params.h"

namespace aero::sysid {

struct FitParam {
  std::string name;  // as the model file names it ("coulomb_yaw_n_m", "motor_lag v1 time_constant_s")
  std::string unit;
  double prior = 0.0, prior_sd = 1.0;  // Gaussian prior (1 σ)
  double lo = 0.0, hi = 0.0;           // search bounds
  double phys_lo = 0.0, phys_hi = 0.0;  // plausible on an AERO: outside is flagged
  std::string part;                    // "" for the body, else the part's label ("motor_lag v1")
  std::string source;                  // where the prior comes from
  std::function<double(const PlantParams&)> get;
  std::function<void(PlantParams&, double)> set;
};

// A part the search may add: its label, whether it is on, how it is turned on (at its prior)
// and the values it brings.
struct Candidate {
  std::string label;  // "motor_lag v1", "stribeck_friction yaw", "thrust_asymmetry v1"
  std::function<bool(const PlantParams&)> is_on;
  std::function<void(PlantParams&)> turn_on;
  bool delay = false;  // an input delay: whole periods, searched by its profile, not by LM
  int motor = 0;       // the delay's motor
  // Tried only when asked for by name (SysidOptions::library, --parts): a part of the model
  // that did not predict the shared AERO records' unseen data better when the search could
  // add it (docs/SYSID.md).
  bool opt_in = false;
};

// The values of `p`'s structure that a fit moves (the body's and those of every part that is
// on), with priors from `declared`: the model the user declared, as given.
std::vector<FitParam> fit_params(const PlantParams& p, const PlantParams& declared);

// The library of parts the search may try on this body (opt-in ones only when named).
std::vector<Candidate> candidates(BodyKind body);
const Candidate* find_candidate(const std::vector<Candidate>& library, const std::string& label);

}  // namespace aero::sysid
