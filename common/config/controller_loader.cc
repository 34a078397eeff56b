#include "aero/config/controller_loader.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "aero/config/plant_loader.h"
#include "aero/config/rules.h"
#include "aero/config/text_proto.h"
#include "aero/control/cascade.h"
#include "aero/control/lqr.h"
#include "aero/control/mpc.h"
#include "aero/control/mrac.h"
#include "aero/model/linearise.h"
#include "aero/tuning/self_tuning_controller.h"

namespace aero {
namespace {

using config::ConfigError;
using config::TextProtoFile;

CascadeConfig cascade_config(const TextProtoFile& file, const config::CascadeTuning& t,
                             const std::string& config_dir) {
  CascadeConfig c;
#define AERO_REQ(name) c.name = t.name()
  AERO_REQ(pitch_kp_outer_1_s);
  AERO_REQ(pitch_rate_limit_rad_s);
  AERO_REQ(pitch_kp_v_s_rad);
  AERO_REQ(pitch_ki_v_rad);
  AERO_REQ(yaw_kp_outer_1_s);
  AERO_REQ(yaw_rate_limit_rad_s);
  AERO_REQ(yaw_kp_v_s_rad);
  AERO_REQ(yaw_ki_v_rad);
#undef AERO_REQ
  c.integrator_limit_v = t.integrator_limit_v();
  c.mixing_factor = t.mixing_factor();
  c.voltage_limit_v = t.voltage_limit_v();
  c.reference_filter_time_constant_s = t.reference_filter_time_constant_s();
  if (!t.feedforward_model().empty()) {
    const auto plant = config::load_plant(config_dir + "/" + t.feedforward_model());
    if (!plant.rigid()) file.fail("cascade.feedforward_model", "must name a nonlinear plant model");
    const auto model = plant.model;
    c.gravity_feedforward_v = [model](double pitch_rad) {
      return hover_voltage_v(*model, pitch_rad);
    };
  }
  return c;
}

// The design model named by a tuning (relative to the config directory), or the plant file
// that replaces it: a linear model's A and B as they are, a nonlinear one's linear design
// (aero/model/linearise.h: the regression the thesis made Eq. 145-153 by).
struct DesignMatrices {
  SystemMatrix a;
  InputMatrix b;
};
DesignMatrices design_model(const TextProtoFile& file, const std::string& field,
                            const std::string& config_dir, const std::string& path,
                            const std::string& replacement) {
  const config::LoadedPlant plant =
      config::load_plant(replacement.empty() ? config_dir + "/" + path : replacement);
  if (plant.a && plant.b) return {*plant.a, *plant.b};
  if (replacement.empty()) file.fail(field, "must name a linear plant model (A, B)");
  const LinearDesign d = linear_design(*plant.model);
  return {d.a, d.b};
}

// A repeated field of exactly N values, or the defaults when it is empty.
template <typename T, std::size_t N, typename Repeated>
std::array<T, N> fixed_list(const TextProtoFile& file, const std::string& field,
                            const Repeated& values, std::array<T, N> defaults) {
  if (values.empty()) return defaults;
  if (static_cast<std::size_t>(values.size()) != N) {
    file.fail(field,
              "must have " + std::to_string(N) + " values, has " + std::to_string(values.size()));
  }
  std::array<T, N> out{};
  for (std::size_t i = 0; i < N; ++i) {
    out[i] = static_cast<T>(values.Get(static_cast<int>(i)));
  }
  return out;
}

LqrConfig lqr_config(const TextProtoFile& file, const config::LqrTuning& t,
                     const std::string& config_dir, const std::string& replacement) {
  LqrConfig c;
  const DesignMatrices m =
      design_model(file, "lqr.design_model", config_dir, t.design_model(), replacement);
  c.a = m.a;
  c.b = m.b;
  c.q_diag = fixed_list(file, "lqr.q_diag", t.q_diag(), c.q_diag);
  c.r_diag = fixed_list(file, "lqr.r_diag", t.r_diag(), c.r_diag);
  c.observer_speed_factor = t.observer_speed_factor();
  c.use_observer = t.use_observer();
  c.use_prefilter = t.use_prefilter();
  c.control_period_s = t.control_period_s();
  c.integrator_limit_rad_s = t.integrator_limit_rad_s();
  c.voltage_limit_v = t.voltage_limit_v();
  return c;
}

MpcConfig mpc_config(const TextProtoFile& file, const config::MpcTuning& t,
                     const std::string& config_dir, const std::string& replacement) {
  MpcConfig c;
  const DesignMatrices m =
      design_model(file, "mpc.design_model", config_dir, t.design_model(), replacement);
  c.a = m.a;
  c.b = m.b;
  c.sample_time_s = t.sample_time_s();
  c.prediction_horizon = static_cast<int>(t.prediction_horizon());
  c.laguerre_n = fixed_list(file, "mpc.laguerre_n", t.laguerre_n(), c.laguerre_n);
  c.laguerre_a = fixed_list(file, "mpc.laguerre_a", t.laguerre_a(), c.laguerre_a);
  c.output_weight = fixed_list(file, "mpc.output_weight", t.output_weight(), c.output_weight);
  c.input_weight = fixed_list(file, "mpc.input_weight", t.input_weight(), c.input_weight);
  c.u_min_v = t.u_min_v();
  c.u_max_v = t.u_max_v();
  c.du_max_v = t.du_max_v();
  c.constraint_samples = static_cast<int>(t.constraint_samples());
  if (!t.observer_poles().empty()) {
    if (t.observer_poles_size() != 6) file.fail("mpc.observer_poles", "must have 6 values");
    c.observer_poles.assign(t.observer_poles().begin(), t.observer_poles().end());
  }
  c.qp_solver =
      t.qp_solver() == config::MpcTuning::HILDRETH ? QpSolver::kHildreth : QpSolver::kActiveSet;
  c.qp_max_iterations = static_cast<int>(t.qp_max_iterations());
  c.qp_tolerance = t.qp_tolerance();
  c.voltage_limit_v = t.voltage_limit_v();
  return c;
}

MracAxisConfig mrac_axis(const TextProtoFile& file, const std::string& axis, bool has,
                         const config::MracAxisTuning& t) {
  if (!has) file.fail("mrac." + axis, "is missing (the " + axis + " axis tuning)");
  MracAxisConfig c;
#define AERO_REQ(name) c.name = t.name()
  AERO_REQ(kp_outer_1_s);
  AERO_REQ(rate_limit_rad_s);
  AERO_REQ(reference_pole_1_s);
  AERO_REQ(model_damping_1_s);
  AERO_REQ(model_gain);
  AERO_REQ(theta1_initial);
  AERO_REQ(theta2_initial);
  AERO_REQ(gamma);
#undef AERO_REQ
  c.ki_outer_1_s2 = t.ki_outer_1_s2();
  c.alpha = t.alpha();
  return c;
}

MracConfig mrac_config(const TextProtoFile& file, const config::MracTuning& t,
                       const std::string& config_dir) {
  MracConfig c;
  switch (t.law()) {
    case config::MracTuning::MIT:
      c.law = MracLaw::kMit;
      break;
    case config::MracTuning::NORMALIZED_MIT:
      c.law = MracLaw::kNormalizedMit;
      break;
    default:
      c.law = MracLaw::kLyapunov;
      break;
  }
  c.pitch = mrac_axis(file, "pitch", t.has_pitch(), t.pitch());
  c.yaw = mrac_axis(file, "yaw", t.has_yaw(), t.yaw());
  c.mixing_factor = t.mixing_factor();
  c.voltage_limit_v = t.voltage_limit_v();
  c.reference_effort_limit_v = t.reference_effort_limit_v();
  c.freeze_when_saturated = t.freeze_when_saturated();
  c.theta_max = t.theta_max();
  if (!t.feedforward_model().empty()) {
    const auto plant = config::load_plant(config_dir + "/" + t.feedforward_model());
    if (!plant.rigid()) file.fail("mrac.feedforward_model", "must name a nonlinear plant model");
    const auto model = plant.model;
    c.gravity_feedforward_v = [model](double pitch_rad) {
      return hover_voltage_v(*model, pitch_rad);
    };
  }
  return c;
}

// "cascade: pitch_kp_v_s_rad must be > 0" → the line of cascade.pitch_kp_v_s_rad.
[[noreturn]] void rethrow_at(const TextProtoFile& file, const std::string& block,
                             const std::invalid_argument& e) {
  const std::string what = e.what();
  const auto colon = what.find(": ");
  const std::string rest = colon == std::string::npos ? what : what.substr(colon + 2);
  file.fail(block + "." + rest.substr(0, rest.find(' ')), rest.substr(rest.find(' ') + 1));
}

SelfTuningConfig self_tuning_config(const TextProtoFile& file, const config::SelfTuningTuning& t) {
  SelfTuningConfig c;
  InputMatrixIdentifierConfig& id = c.identifier;
  id.block_periods = static_cast<int>(t.block_periods());
  id.forgetting = t.forgetting();
  id.prior_std_rad_s2_v = t.prior_std_rad_s2_v();
  id.min_input_v = t.min_input_v();
  id.b_limit_rad_s2_v = t.b_limit_rad_s2_v();
  c.redesign_change = t.redesign_change();
  c.converged_relative_std = t.converged_relative_std();
  c.min_updates = static_cast<long>(t.min_updates());
  c.design_latency_periods = t.design_latency_periods();
  c.warm_periods = t.warm_periods();
  c.probe_pitch_rad = deg_to_rad(t.probe_pitch_deg());
  c.probe_yaw_rad = deg_to_rad(t.probe_yaw_deg());
  c.probe_hold_s = t.probe_hold_s();
  c.promotion_margin = t.promotion_margin();
  c.retry_periods = t.retry_periods();
  c.pause_periods = t.pause_periods();
  c.max_closed_loop_nrmse = t.max_closed_loop_nrmse();
  return c;
}

// The design of `base` again on another B: what the self-tuning controller's slots run. Also
// fills what the tuner takes from the design (its model, its voltage limit).
template <class Design, class Config>
Designer redesign(const Config& base, const char* variant, SelfTuningConfig* c) {
  c->variant = variant;
  c->identifier.a = base.a;
  c->identifier.b_prior = base.b;
  c->voltage_limit_v = base.voltage_limit_v;
  return [base](const InputMatrix& b) -> std::unique_ptr<Controller> {
    Config d = base;
    d.b = b;
    return std::make_unique<Design>(d);
  };
}

// Both slots of the self-tuning controller start from the config's lqr or mpc design; every
// re-design is that design with the identified B.
std::unique_ptr<Controller> make_self_tuning(const TextProtoFile& file,
                                             const config::ControllerConfig& proto,
                                             const std::string& config_dir,
                                             const std::string& replacement) {
  if (!proto.has_self_tuning()) file.fail("self_tuning", "is missing (the self_tuning block)");
  if (proto.has_lqr() == proto.has_mpc()) {
    file.fail("self_tuning", "needs exactly one design block beside it: lqr or mpc");
  }
  SelfTuningConfig c = self_tuning_config(file, proto.self_tuning());
  Designer designer;
  if (proto.has_lqr()) {
    const LqrConfig base = lqr_config(file, proto.lqr(), config_dir, replacement);
    designer = redesign<LqrController>(base, "lqr", &c);
    c.identifier.period_s = base.control_period_s;
  } else {
    designer =
        redesign<MpcController>(mpc_config(file, proto.mpc(), config_dir, replacement), "mpc", &c);
  }
  try {
    return std::make_unique<SelfTuningController>(c, designer, c.identifier.b_prior);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    rethrow_at(file,
               what.rfind("self_tuning", 0) == 0 || what.rfind("identifier", 0) == 0 ? "self_tuning"
                                                                                     : c.variant,
               e);
  }
}

}  // namespace

std::vector<std::string> known_algorithms() {
  return {"cascade", "lqr", "mpc", "mrac", "self_tuning"};
}

LoadedController load_controller_config(const std::string& path) {
  return load_controller_text(path, config::read_file(path));
}

LoadedController load_controller_text(const std::string& path, const std::string& text) {
  LoadedController out;
  out.path = path;
  out.text = text;
  TextProtoFile file(path, text, &out.proto);
  config::check_rules(file, out.proto);
  out.algorithm = out.proto.algorithm();
  const auto known = known_algorithms();
  if (std::find(known.begin(), known.end(), out.algorithm) == known.end()) {
    std::string list;
    for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
    file.fail("algorithm", "is '" + out.algorithm + "'; known algorithms: " + list);
  }
  out.id = out.proto.id().empty() ? out.algorithm : out.proto.id();
  return out;
}

std::unique_ptr<Controller> make_controller(const LoadedController& loaded,
                                            const std::string& config_dir,
                                            const std::string& design_model) {
  config::ControllerConfig proto;
  // From the text loaded (a LoadedController filled by hand has none: then from its file).
  const TextProtoFile file = loaded.text.empty() ? TextProtoFile(loaded.path, &proto)
                                                 : TextProtoFile(loaded.path, loaded.text, &proto);
  if (loaded.algorithm == "cascade") {
    if (!proto.has_cascade()) file.fail("cascade", "is missing (the cascade tuning block)");
    try {
      return std::make_unique<CascadeController>(cascade_config(file, proto.cascade(), config_dir));
    } catch (const std::invalid_argument& e) {
      rethrow_at(file, "cascade", e);
    }
  }
  if (loaded.algorithm == "lqr") {
    if (!proto.has_lqr()) file.fail("lqr", "is missing (the lqr tuning block)");
    try {
      return std::make_unique<LqrController>(
          lqr_config(file, proto.lqr(), config_dir, design_model));
    } catch (const std::invalid_argument& e) {
      rethrow_at(file, "lqr", e);
    }
  }
  if (loaded.algorithm == "mpc") {
    if (!proto.has_mpc()) file.fail("mpc", "is missing (the mpc tuning block)");
    try {
      return std::make_unique<MpcController>(
          mpc_config(file, proto.mpc(), config_dir, design_model));
    } catch (const std::invalid_argument& e) {
      rethrow_at(file, "mpc", e);
    }
  }
  if (loaded.algorithm == "mrac") {
    if (!proto.has_mrac()) file.fail("mrac", "is missing (the mrac tuning block)");
    try {
      return std::make_unique<MracController>(mrac_config(file, proto.mrac(), config_dir));
    } catch (const std::invalid_argument& e) {
      rethrow_at(file, "mrac", e);
    }
  }
  if (loaded.algorithm == "self_tuning") {
    return make_self_tuning(file, proto, config_dir, design_model);
  }
  throw ConfigError(loaded.path + ": no factory for algorithm '" + loaded.algorithm + "'");
}

}  // namespace aero
