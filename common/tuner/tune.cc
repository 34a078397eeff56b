#include "aero/tuner/tune.h"

#include <google/protobuf/text_format.h>

#include <Eigen/Eigenvalues>
#include <atomic>
#include <cmath>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "aero/control/lqr.h"
#include "aero/control/mpc.h"
#include "aero/util/parallel.h"

namespace aero::tuner {

namespace {

// The nominal LQR loop at the observer's period with the plant's input gain scaled by g:
// ξ = (x, x̂, z), u = −K_x x̂ − K_z z (r = 0, as the loop is linear), the observer fed the
// commanded u, z integrating T y.
double lqr_spectral_radius(const LqrControllerDesign& d, double g) {
  const Eigen::MatrixXd& ad = d.observer_model.a;
  const Eigen::MatrixXd& bd = d.observer_model.b;
  const double t = d.observer_model.period_s;
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(2, 4);
  c(0, 0) = c(1, 1) = 1.0;
  const Eigen::MatrixXd l =
      d.observer_gain.size() ? d.observer_gain : Eigen::MatrixXd(Eigen::MatrixXd::Zero(4, 2));
  Eigen::MatrixXd m = Eigen::MatrixXd::Zero(10, 10);
  m.block(0, 0, 4, 4) = ad;
  m.block(0, 4, 4, 4) = -g * bd * d.k_x;
  m.block(0, 8, 4, 2) = -g * bd * d.k_z;
  m.block(4, 0, 4, 4) = l * c;
  m.block(4, 4, 4, 4) = ad - l * c - bd * d.k_x;
  m.block(4, 8, 4, 2) = -bd * d.k_z;
  m.block(8, 0, 2, 4) = t * c;
  m.block(8, 8, 2, 2) = Eigen::Matrix2d::Identity();
  return m.eigenvalues().cwiseAbs().maxCoeff();
}

std::string fmt(double v, int digits = 3) {
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace

std::string tuning_text(const config::ControllerConfig& proto) {
  std::string text;
  google::protobuf::TextFormat::Printer printer;
  printer.PrintToString(proto, &text);
  return text;
}

LoadedController candidate(const std::string& name, const config::ControllerConfig& proto) {
  return load_controller_text(name, tuning_text(proto));
}

std::string check_design(const LoadedController& c, const std::string& config_dir,
                         std::string* what) {
  std::unique_ptr<Controller> built;
  try {
    built = make_controller(c, config_dir);
  } catch (const std::exception& e) {
    return std::string("design refused: ") + e.what();
  }
  if (const auto* lqr = dynamic_cast<const LqrController*>(built.get())) {
    // The margin: the gains on either side of 1 where the loop goes unstable, to 0.1 / 10.
    double lo = 1.0, hi = 1.0;
    while (lo > 0.1 && lqr_spectral_radius(lqr->design(), lo * 0.95) < 1.0) lo *= 0.95;
    while (hi < 10.0 && lqr_spectral_radius(lqr->design(), hi * 1.05) < 1.0) hi *= 1.05;
    if (what) {
      *what = "input gain margin " + (lo <= 0.1 ? std::string("<0.1") : fmt(lo)) + " to " +
              (hi >= 10.0 ? std::string(">10") : fmt(hi));
    }
    if (lqr_spectral_radius(lqr->design(), 1.0) >= 1.0) return "the nominal loop is unstable";
    if (lo > 0.5 || hi < 2.0) {
      return "gain margin " + fmt(lo) + "-" + fmt(hi) + " does not hold [0.5, 2]";
    }
  } else if (const auto* mpc = dynamic_cast<const MpcController*>(built.get())) {
    const double loop = mpc->design().closed_loop_poles.cwiseAbs().maxCoeff();
    const double observer = mpc->design().observer_poles.cwiseAbs().maxCoeff();
    if (what) *what = "max |pole| loop " + fmt(loop, 4) + ", observer " + fmt(observer, 4);
    if (loop >= 1.0) return "the unconstrained loop's poles leave the unit circle";
    if (observer >= 1.0) return "the observer's poles leave the unit circle";
  }
  return "";
}

std::vector<Evaluation> evaluate(const std::vector<LoadedController>& candidates,
                                 const std::vector<TuneCase>& cases, const TuneOptions& o,
                                 bool all_cases) {
  std::vector<Evaluation> out(candidates.size());
  std::vector<std::pair<int, int>> runs;  // (candidate, case)
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    out[i].rejected = check_design(candidates[i], o.setup.config_dir, &out[i].check);
    out[i].cases.resize(cases.size());
    if (!out[i].rejected.empty()) continue;
    for (std::size_t j = 0; j < cases.size(); ++j) {
      if (all_cases || cases[j].tuned_on) runs.push_back({int(i), int(j)});
    }
  }
  util::parallel_for(static_cast<int>(runs.size()), o.jobs, [&](int r) {
    const auto [i, j] = runs[r];
    const ClosedLoopResult run = run_case(cases[j].loaded, candidates[i], o.setup, false);
    CaseScore& s = out[i].cases[j];
    s.pi = run.performance_index;
    s.ratio = s.pi / cases[j].bound;
    s.max_abs_pitch_deg = rad_to_deg(run.max_abs_pitch_rad);
  });
  for (Evaluation& e : out) {
    if (!e.rejected.empty()) continue;
    double worst = 0.0, sum = 0.0;
    for (std::size_t j = 0; j < cases.size(); ++j) {
      if (!cases[j].tuned_on) continue;
      const double r = e.cases[j].ratio;
      if (!std::isfinite(r)) {
        e.rejected = cases[j].loaded.spec.name + ": no finite index";
        break;
      }
      worst = std::max(worst, r);
      sum += r;
    }
    if (e.rejected.empty()) e.objective = o.objective == Objective::kMaxRatio ? worst : sum;
  }
  return out;
}

TuneResult tune(const LoadedController& start, const std::vector<TuneCase>& cases,
                const TuneOptions& o, const std::function<void(const SearchProgress&)>& progress) {
  for (const TuneCase& c : cases) {
    if (c.tuned_on && !(c.bound > 0.0)) {
      throw std::invalid_argument("tune: case " + c.loaded.spec.name + " has no bound");
    }
  }
  TuneResult r;
  r.space = parameter_space(start.proto);
  const int n = static_cast<int>(r.space.size());
  Eigen::VectorXd x0(n);
  for (int i = 0; i < n; ++i) {
    r.start_values.push_back(r.space[i].get(start.proto));
    x0[i] = to_unit(r.space[i], r.start_values[i]);
  }
  const auto config_at = [&](const Eigen::VectorXd& x) {
    config::ControllerConfig c = start.proto;
    for (int i = 0; i < n; ++i) r.space[i].set(c, from_unit(r.space[i], x[i]));
    return c;
  };
  const BatchObjective objective = [&](const std::vector<Eigen::VectorXd>& xs) {
    std::vector<LoadedController> batch;
    for (const Eigen::VectorXd& x : xs) batch.push_back(candidate(start.path, config_at(x)));
    std::vector<double> f;
    for (const Evaluation& e : evaluate(batch, cases, o, false)) f.push_back(e.objective);
    return f;
  };
  r.search = minimise(objective, x0, o.search, progress);
  // x0 clipped into the ranges may differ from the start itself: the start is reported as it
  // is, and kept when the search found nothing better than it.
  r.tuned = config_at(r.search.best_x);
  const std::vector<Evaluation> both =
      evaluate({start, candidate(start.path, r.tuned)}, cases, o, true);
  r.start = both[0];
  r.best = both[1];
  if (!(r.best.objective < r.start.objective)) {
    r.tuned = start.proto;
    r.best = r.start;
  }
  for (int i = 0; i < n; ++i) r.tuned_values.push_back(r.space[i].get(r.tuned));
  return r;
}

}  // namespace aero::tuner
