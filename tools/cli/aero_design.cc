// aero_design: what a controller's design computed, as JSON, to check against MATLAB/Octave.
#include <cmath>
#include <complex>
#include <iostream>
#include <sstream>
#include <string>

#include "aero/cli/args.h"
#include "aero/cli/config_dir.h"
#include "aero/config/controller_loader.h"
#include "aero/config/text_proto.h"
#include "aero/control/cascade.h"
#include "aero/control/lqr.h"
#include "aero/control/mpc.h"
#include "aero/control/mrac.h"

namespace {

using namespace aero;

std::string num(double v) {
  if (!std::isfinite(v)) return "null";  // JSON has no inf or nan
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

std::string matrix(const Eigen::MatrixXd& m) {
  std::string s = "[";
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    s += (r ? ", [" : "[");
    for (Eigen::Index c = 0; c < m.cols(); ++c) s += (c ? ", " : "") + num(m(r, c));
    s += "]";
  }
  return s + "]";
}

std::string poles(const Eigen::VectorXcd& p) {
  std::string s = "[";
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    s += (i ? ", " : "") + std::string("{\"re\": ") + num(p(i).real()) +
         ", \"im\": " + num(p(i).imag()) + "}";
  }
  return s + "]";
}

std::string lqr_json(const LqrController& c) {
  const LqrControllerDesign& d = c.design();
  std::ostringstream os;
  os << "  \"method\": \"CARE by matrix sign function + Newton-Kleinman; observer by pole "
        "placement on the ZOH model\",\n"
     << "  \"a_aug\": " << matrix(d.a_aug) << ",\n  \"b_aug\": " << matrix(d.b_aug) << ",\n"
     << "  \"k\": " << matrix(d.lqr.k) << ",\n  \"k_x\": " << matrix(d.k_x) << ",\n"
     << "  \"k_z\": " << matrix(d.k_z) << ",\n  \"riccati_s\": " << matrix(d.lqr.s) << ",\n"
     << "  \"riccati_relative_residual\": " << num(d.lqr.relative_residual) << ",\n"
     << "  \"closed_loop_poles\": " << poles(d.lqr.poles) << ",\n"
     << "  \"prefilter\": " << matrix(d.prefilter) << ",\n"
     << "  \"plant_only_k\": " << matrix(d.plant_lqr.k) << ",\n"
     << "  \"plant_only_poles\": " << poles(d.plant_lqr.poles) << ",\n"
     << "  \"observer_period_s\": " << num(d.observer_model.period_s) << ",\n"
     << "  \"observer_ad\": " << matrix(d.observer_model.a) << ",\n"
     << "  \"observer_bd\": " << matrix(d.observer_model.b) << ",\n"
     << "  \"observer_gain\": " << matrix(d.observer_gain) << ",\n"
     << "  \"observer_poles_continuous\": " << poles(d.observer_poles_continuous) << ",\n"
     << "  \"observer_poles_discrete\": " << poles(d.observer_poles_discrete) << "\n";
  return os.str();
}

std::string mpc_json(const MpcController& c) {
  const MpcDesign& d = c.design();
  const MpcConfig& k = c.config();
  const auto pair = [](const auto& v) {
    return "[" + num(static_cast<double>(v[0])) + ", " + num(static_cast<double>(v[1])) + "]";
  };
  std::ostringstream os;
  // The tuning beside what it produced, so a table of designs needs no second file.
  os << "  \"method\": \"Laguerre MPC (Wang ch. 3), augmented model Eq. 57\",\n"
     << "  \"period_s\": " << num(d.plant.period_s) << ",\n"
     << "  \"prediction_horizon\": " << k.prediction_horizon << ",\n"
     << "  \"prediction_horizon_s\": " << num(k.prediction_horizon * k.sample_time_s) << ",\n"
     << "  \"laguerre_n\": " << pair(k.laguerre_n) << ",\n"
     << "  \"laguerre_a\": " << pair(k.laguerre_a) << ",\n"
     << "  \"output_weight_1_rad2\": " << pair(k.output_weight) << ",\n"
     << "  \"input_weight_1_v2\": " << pair(k.input_weight) << ",\n"
     << "  \"u_min_v\": " << num(k.u_min_v) << ",\n  \"u_max_v\": " << num(k.u_max_v) << ",\n"
     << "  \"du_max_v_per_sample\": " << num(k.du_max_v) << ",\n"
     << "  \"constraint_samples\": " << k.constraint_samples << ",\n"
     << "  \"voltage_limit_v\": " << num(k.voltage_limit_v) << ",\n"
     << "  \"qp_solver\": \"" << (k.qp_solver == QpSolver::kActiveSet ? "active_set" : "hildreth")
     << "\",\n  \"qp_max_iterations\": " << k.qp_max_iterations << ",\n"
     << "  \"qp_tolerance\": " << num(k.qp_tolerance) << ",\n"
     << "  \"am\": " << matrix(d.plant.a) << ",\n  \"bm\": " << matrix(d.plant.b) << ",\n"
     << "  \"a_aug\": " << matrix(d.a) << ",\n  \"b_aug\": " << matrix(d.b) << ",\n"
     << "  \"c_aug\": " << matrix(d.c) << ",\n  \"omega\": " << matrix(d.omega) << ",\n"
     << "  \"psi\": " << matrix(d.psi) << ",\n  \"l0\": " << matrix(d.l0) << ",\n"
     << "  \"k_mpc\": " << matrix(d.k_mpc) << ",\n"
     << "  \"closed_loop_poles\": " << poles(d.closed_loop_poles) << ",\n"
     << "  \"observer_gain\": " << matrix(d.observer_gain) << ",\n"
     << "  \"observer_poles\": " << poles(d.observer_poles) << ",\n"
     << "  \"constraint_matrix_rows\": " << d.m.rows() << ",\n"
     << "  \"constraint_matrix\": " << matrix(d.m) << "\n";
  return os.str();
}

std::string mrac_json(const MracController& c) {
  const MracConfig& k = c.config();
  const char* law = k.law == MracLaw::kMit             ? "MIT"
                    : k.law == MracLaw::kNormalizedMit ? "NORMALIZED_MIT"
                                                       : "LYAPUNOV";
  std::ostringstream os;
  os << "  \"law\": \"" << law << "\",\n";
  const auto axis = [&](const char* name, const MracAxisConfig& a, bool last) {
    // Model-following values of Eq. 126: b θ1 = a_m, a + b θ2 = a_m.
    os << "  \"" << name << "\": {\"kp_outer_1_s\": " << num(a.kp_outer_1_s)
       << ", \"ki_outer_1_s2\": " << num(a.ki_outer_1_s2)
       << ", \"reference_pole_1_s\": " << num(a.reference_pole_1_s)
       << ", \"theta1_initial\": " << num(a.theta1_initial)
       << ", \"theta2_initial\": " << num(a.theta2_initial)
       << ", \"theta1_model_following\": " << num(a.reference_pole_1_s / a.model_gain)
       << ", \"theta2_model_following\": "
       << num((a.reference_pole_1_s - a.model_damping_1_s) / a.model_gain)
       << ", \"gamma\": " << num(a.gamma) << "}" << (last ? "\n" : ",\n");
  };
  axis("pitch", k.pitch, false);
  axis("yaw", k.yaw, true);
  return os.str();
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_design",
      "Builds controller NAME of the configs' controllers/ (lqr, mpc, mrac, cascade, ...) and "
      "prints its design as JSON: gains, observer gains, poles and the matrices used (row-major "
      "nested arrays).",
      {
          {"--plant", "FILE", "",
           "design LQR or MPC against this plant file instead of the tuning's design model (an "
           "identified model.pbtxt of tools/aero sysid: by its linear design, the regression of "
           "its accelerations over a box)"},
          {"--json", "", "", "JSON, the only output format (taken for the scripts that say it)"},
          cli::config_dir_option(),
      },
      {{"NAME", "the controller"}});
  const std::string& name = args.positional("NAME");
  const std::string& plant = args.get("--plant");
  const std::string config_dir = cli::config_dir(args);
  try {
    const LoadedController loaded =
        load_controller_config(config_dir + "/controllers/" + name + ".pbtxt");
    if (!plant.empty() && loaded.algorithm != "lqr" && loaded.algorithm != "mpc") {
      std::cerr << "aero_design: --plant applies to lqr and mpc; " << loaded.path << " is a '"
                << loaded.algorithm << "' controller (its tuning is its design)\n";
      return 2;
    }
    const auto controller = make_controller(loaded, config_dir, plant);
    std::string body;
    if (const auto* lqr = dynamic_cast<const LqrController*>(controller.get())) {
      body = lqr_json(*lqr);
    } else if (const auto* mpc = dynamic_cast<const MpcController*>(controller.get())) {
      body = mpc_json(*mpc);
    } else if (const auto* mrac = dynamic_cast<const MracController*>(controller.get())) {
      body = mrac_json(*mrac);
    } else {
      body = "  \"note\": \"no model-based design: the tuning is the design\"\n";
    }
    std::cout << "{\n  \"controller\": \"" << loaded.id << "\",\n  \"algorithm\": \""
              << loaded.algorithm << "\",\n  \"file\": \"" << loaded.path << "\",\n"
              << "  \"design_model\": \"" << (plant.empty() ? "the tuning's" : plant) << "\",\n"
              << body << "}\n";
  } catch (const std::exception& e) {
    std::cerr << "aero_design: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
