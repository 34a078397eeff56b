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
#include "aero/config/tool_output.pb.h"
#include "aero/control/cascade.h"
#include "aero/control/lqr.h"
#include "aero/control/mpc.h"
#include "aero/control/mrac.h"
#include "aero/report/json.h"

namespace {

using namespace aero;

report::Matrix matrix(const Eigen::MatrixXd& m) {
  report::Matrix out;
  out.set_rows(static_cast<std::uint32_t>(m.rows()));
  out.set_cols(static_cast<std::uint32_t>(m.cols()));
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index c = 0; c < m.cols(); ++c) out.add_row_major(m(r, c));
  }
  return out;
}

void poles(const Eigen::VectorXcd& p, google::protobuf::RepeatedPtrField<report::Pole>* out) {
  for (Eigen::Index i = 0; i < p.size(); ++i) {
    report::Pole* pole = out->Add();
    pole->set_re(p(i).real());
    pole->set_im(p(i).imag());
  }
}

report::LqrDesignReport lqr_report(const LqrController& c) {
  const LqrControllerDesign& d = c.design();
  report::LqrDesignReport o;
  o.set_method(
      "CARE by matrix sign function + Newton-Kleinman; observer by pole placement on "
      "the ZOH model");
  *o.mutable_a_aug() = matrix(d.a_aug);
  *o.mutable_b_aug() = matrix(d.b_aug);
  *o.mutable_k() = matrix(d.lqr.k);
  *o.mutable_k_x() = matrix(d.k_x);
  *o.mutable_k_z() = matrix(d.k_z);
  *o.mutable_riccati_s() = matrix(d.lqr.s);
  o.set_riccati_relative_residual(d.lqr.relative_residual);
  poles(d.lqr.poles, o.mutable_closed_loop_poles());
  *o.mutable_prefilter() = matrix(d.prefilter);
  *o.mutable_plant_only_k() = matrix(d.plant_lqr.k);
  poles(d.plant_lqr.poles, o.mutable_plant_only_poles());
  o.set_observer_period_s(d.observer_model.period_s);
  *o.mutable_observer_ad() = matrix(d.observer_model.a);
  *o.mutable_observer_bd() = matrix(d.observer_model.b);
  *o.mutable_observer_gain() = matrix(d.observer_gain);
  poles(d.observer_poles_continuous, o.mutable_observer_poles_continuous());
  poles(d.observer_poles_discrete, o.mutable_observer_poles_discrete());
  return o;
}

report::MpcDesignReport mpc_report(const MpcController& c) {
  const MpcDesign& d = c.design();
  const MpcConfig& k = c.config();
  report::MpcDesignReport o;
  o.set_method("Laguerre MPC (Wang ch. 3), augmented model Eq. 57");
  o.set_period_s(d.plant.period_s);
  o.set_prediction_horizon(k.prediction_horizon);
  o.set_prediction_horizon_s(k.prediction_horizon * k.sample_time_s);
  for (int a = 0; a < 2; ++a) {
    o.add_laguerre_n(k.laguerre_n[a]);
    o.add_laguerre_a(k.laguerre_a[a]);
    o.add_output_weight_1_rad2(k.output_weight[a]);
    o.add_input_weight_1_v2(k.input_weight[a]);
  }
  o.set_u_min_v(k.u_min_v);
  o.set_u_max_v(k.u_max_v);
  o.set_du_max_v_per_sample(k.du_max_v);
  o.set_constraint_samples(k.constraint_samples);
  o.set_voltage_limit_v(k.voltage_limit_v);
  o.set_qp_solver(k.qp_solver == QpSolver::kActiveSet ? "active_set" : "hildreth");
  o.set_qp_max_iterations(k.qp_max_iterations);
  o.set_qp_tolerance(k.qp_tolerance);
  *o.mutable_am() = matrix(d.plant.a);
  *o.mutable_bm() = matrix(d.plant.b);
  *o.mutable_a_aug() = matrix(d.a);
  *o.mutable_b_aug() = matrix(d.b);
  *o.mutable_c_aug() = matrix(d.c);
  *o.mutable_omega() = matrix(d.omega);
  *o.mutable_psi() = matrix(d.psi);
  *o.mutable_l0() = matrix(d.l0);
  *o.mutable_k_mpc() = matrix(d.k_mpc);
  poles(d.closed_loop_poles, o.mutable_closed_loop_poles());
  *o.mutable_observer_gain() = matrix(d.observer_gain);
  poles(d.observer_poles, o.mutable_observer_poles());
  *o.mutable_constraint_matrix() = matrix(d.m);
  return o;
}

report::MracDesignReport mrac_report(const MracController& c) {
  const MracConfig& k = c.config();
  report::MracDesignReport o;
  o.set_law(k.law == MracLaw::kMit             ? "MIT"
            : k.law == MracLaw::kNormalizedMit ? "NORMALIZED_MIT"
                                               : "LYAPUNOV");
  const auto axis = [](const MracAxisConfig& a, report::MracAxisReport* out) {
    out->set_kp_outer_1_s(a.kp_outer_1_s);
    out->set_ki_outer_1_s2(a.ki_outer_1_s2);
    out->set_reference_pole_1_s(a.reference_pole_1_s);
    out->set_theta1_initial(a.theta1_initial);
    out->set_theta2_initial(a.theta2_initial);
    // Model-following values of Eq. 126: b θ1 = a_m, a + b θ2 = a_m.
    out->set_theta1_model_following(a.reference_pole_1_s / a.model_gain);
    out->set_theta2_model_following((a.reference_pole_1_s - a.model_damping_1_s) / a.model_gain);
    out->set_gamma(a.gamma);
  };
  axis(k.pitch, o.mutable_pitch());
  axis(k.yaw, o.mutable_yaw());
  return o;
}

}  // namespace

int main(int argc, char** argv) {
  const cli::Args args(
      argc, argv, "aero_design",
      "Builds controller NAME of the configs' controllers/ (lqr, mpc, mrac, cascade, ...) and "
      "prints its design as JSON (common/config/tool_output.proto, DesignReport): gains, observer "
      "gains, poles and the matrices used ({rows, cols, row_major}), under the algorithm's name.",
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
    report::DesignReport out;
    out.set_controller(loaded.id);
    out.set_algorithm(loaded.algorithm);
    out.set_file(loaded.path);
    out.set_design_model(plant.empty() ? "the tuning's" : plant);
    if (const auto* lqr = dynamic_cast<const LqrController*>(controller.get())) {
      *out.mutable_lqr() = lqr_report(*lqr);
    } else if (const auto* mpc = dynamic_cast<const MpcController*>(controller.get())) {
      *out.mutable_mpc() = mpc_report(*mpc);
    } else if (const auto* mrac = dynamic_cast<const MracController*>(controller.get())) {
      *out.mutable_mrac() = mrac_report(*mrac);
    } else {
      out.set_note("no model-based design: the tuning is the design");
    }
    std::cout << report::to_json(out) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "aero_design: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
