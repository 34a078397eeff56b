#include "aero/tuner/parameter_space.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero::tuner {
namespace {

using config::ControllerConfig;

// A scalar field of a block: get/set by member pointers of the generated class.
template <class Block, class Get, class Set>
TunedParameter scalar(const std::string& name, double lo, double hi, bool log_scale,
                      Block* (ControllerConfig::*mutable_block)(),
                      const Block& (ControllerConfig::*block)() const, Get get, Set set) {
  TunedParameter p;
  p.name = name;
  p.lo = lo;
  p.hi = hi;
  p.log_scale = log_scale;
  p.get = [block, get](const ControllerConfig& c) {
    return static_cast<double>(((c.*block)().*get)());
  };
  p.set = [mutable_block, set](ControllerConfig& c, double v) { ((c.*mutable_block)()->*set)(v); };
  return p;
}

// Around a value: ×[1/f, f] on a log scale.
std::pair<double, double> around(double value, double factor) {
  return {value / factor, value * factor};
}

// Element i of a repeated double field with N values (the defaults filled first if absent).
template <class Block>
TunedParameter element(
    const std::string& name, int i, std::vector<double> defaults, double lo, double hi,
    bool log_scale, google::protobuf::RepeatedField<double>* (*mutable_field)(ControllerConfig&),
    const google::protobuf::RepeatedField<double>& (*field)(const ControllerConfig&)) {
  TunedParameter p;
  p.name = name + "[" + std::to_string(i) + "]";
  p.lo = lo;
  p.hi = hi;
  p.log_scale = log_scale;
  p.get = [=](const ControllerConfig& c) {
    const auto& f = field(c);
    return f.size() > i ? f.Get(i) : defaults[i];
  };
  p.set = [=](ControllerConfig& c, double v) {
    auto* f = mutable_field(c);
    if (f->size() != static_cast<int>(defaults.size())) {
      f->Clear();
      for (double d : defaults) f->Add(d);
    }
    f->Set(i, v);
  };
  return p;
}

std::vector<TunedParameter> cascade_space(const ControllerConfig& t) {
  using C = config::CascadeTuning;
  const C& c = t.cascade();
  std::vector<TunedParameter> out;
  const auto gain = [&](const std::string& name, double value, double factor, auto get, auto set) {
    const auto [lo, hi] = around(value, factor);
    out.push_back(scalar<C>("cascade." + name, lo, hi, true, &ControllerConfig::mutable_cascade,
                            &ControllerConfig::cascade, get, set));
  };
  gain("pitch_kp_outer_1_s", c.pitch_kp_outer_1_s(), 3.0, &C::pitch_kp_outer_1_s,
       &C::set_pitch_kp_outer_1_s);
  gain("pitch_rate_limit_rad_s", c.pitch_rate_limit_rad_s(), 3.0, &C::pitch_rate_limit_rad_s,
       &C::set_pitch_rate_limit_rad_s);
  gain("pitch_kp_v_s_rad", c.pitch_kp_v_s_rad(), 4.0, &C::pitch_kp_v_s_rad,
       &C::set_pitch_kp_v_s_rad);
  gain("pitch_ki_v_rad", c.pitch_ki_v_rad(), 4.0, &C::pitch_ki_v_rad, &C::set_pitch_ki_v_rad);
  gain("yaw_kp_outer_1_s", c.yaw_kp_outer_1_s(), 3.0, &C::yaw_kp_outer_1_s,
       &C::set_yaw_kp_outer_1_s);
  gain("yaw_rate_limit_rad_s", c.yaw_rate_limit_rad_s(), 3.0, &C::yaw_rate_limit_rad_s,
       &C::set_yaw_rate_limit_rad_s);
  gain("yaw_kp_v_s_rad", c.yaw_kp_v_s_rad(), 4.0, &C::yaw_kp_v_s_rad, &C::set_yaw_kp_v_s_rad);
  gain("yaw_ki_v_rad", c.yaw_ki_v_rad(), 4.0, &C::yaw_ki_v_rad, &C::set_yaw_ki_v_rad);
  out.push_back(scalar<C>("cascade.mixing_factor", 0.5, 1.3, false,
                          &ControllerConfig::mutable_cascade, &ControllerConfig::cascade,
                          &C::mixing_factor, &C::set_mixing_factor));
  return out;
}

std::vector<TunedParameter> lqr_space(const ControllerConfig& t) {
  using L = config::LqrTuning;
  std::vector<TunedParameter> out;
  const std::vector<double> q_default = {100, 100, 1, 1, 100, 100}, r_default = {0.01, 0.01};
  const auto q = [](ControllerConfig& c) { return c.mutable_lqr()->mutable_q_diag(); };
  const auto qc = [](const ControllerConfig& c) -> const auto& { return c.lqr().q_diag(); };
  const auto r = [](ControllerConfig& c) { return c.mutable_lqr()->mutable_r_diag(); };
  const auto rc = [](const ControllerConfig& c) -> const auto& { return c.lqr().r_diag(); };
  for (int i = 0; i < 6; ++i) {
    const double v = t.lqr().q_diag_size() == 6 ? t.lqr().q_diag(i) : q_default[i];
    const auto [lo, hi] = around(v, 30.0);
    out.push_back(element<L>("lqr.q_diag", i, q_default, lo, hi, true, q, qc));
  }
  for (int i = 0; i < 2; ++i) {
    const double v = t.lqr().r_diag_size() == 2 ? t.lqr().r_diag(i) : r_default[i];
    const auto [lo, hi] = around(v, 30.0);
    out.push_back(element<L>("lqr.r_diag", i, r_default, lo, hi, true, r, rc));
  }
  out.push_back(scalar<L>("lqr.observer_speed_factor", 2.0, 20.0, true,
                          &ControllerConfig::mutable_lqr, &ControllerConfig::lqr,
                          &L::observer_speed_factor, &L::set_observer_speed_factor));
  return out;
}

std::vector<TunedParameter> mpc_space(const ControllerConfig& t) {
  using M = config::MpcTuning;
  const M& m = t.mpc();
  std::vector<TunedParameter> out;
  const auto wy = [](ControllerConfig& c) { return c.mutable_mpc()->mutable_output_weight(); };
  const auto wyc = [](const ControllerConfig& c) -> const auto& { return c.mpc().output_weight(); };
  const auto rw = [](ControllerConfig& c) { return c.mutable_mpc()->mutable_input_weight(); };
  const auto rwc = [](const ControllerConfig& c) -> const auto& { return c.mpc().input_weight(); };
  const auto la = [](ControllerConfig& c) { return c.mutable_mpc()->mutable_laguerre_a(); };
  const auto lac = [](const ControllerConfig& c) -> const auto& { return c.mpc().laguerre_a(); };
  for (int i = 0; i < 2; ++i) {
    const double w = m.output_weight_size() == 2 ? m.output_weight(i) : 1.0;
    const auto [lo, hi] = around(w, 30.0);
    out.push_back(element<M>("mpc.output_weight", i, {1.0, 1.0}, lo, hi, true, wy, wyc));
  }
  for (int i = 0; i < 2; ++i) {
    const double r = m.input_weight_size() == 2 ? m.input_weight(i) : 0.1;
    const auto [lo, hi] = around(r, 100.0);
    out.push_back(element<M>("mpc.input_weight", i, {0.1, 0.1}, lo, hi, true, rw, rwc));
  }
  for (int i = 0; i < 2; ++i) {
    out.push_back(element<M>("mpc.laguerre_a", i, {0.85, 0.85}, 0.5, 0.97, false, la, lac));
  }
  for (int i = 0; i < 2; ++i) {
    TunedParameter p;
    p.name = "mpc.laguerre_n[" + std::to_string(i) + "]";
    p.lo = 2;
    p.hi = 10;
    p.integer = true;
    p.get = [i](const ControllerConfig& c) {
      return c.mpc().laguerre_n_size() == 2 ? double(c.mpc().laguerre_n(i)) : 5.0;
    };
    p.set = [i](ControllerConfig& c, double v) {
      auto* f = c.mutable_mpc()->mutable_laguerre_n();
      if (f->size() != 2) {
        f->Clear();
        f->Add(5);
        f->Add(5);
      }
      f->Set(i, static_cast<unsigned>(std::lround(v)));
    };
    out.push_back(p);
  }
  TunedParameter horizon;
  horizon.name = "mpc.prediction_horizon";
  horizon.lo = 50;
  horizon.hi = 400;
  horizon.integer = true;
  horizon.get = [](const ControllerConfig& c) { return double(c.mpc().prediction_horizon()); };
  horizon.set = [](ControllerConfig& c, double v) {
    c.mutable_mpc()->set_prediction_horizon(static_cast<unsigned>(std::lround(v)));
  };
  out.push_back(horizon);
  // The observer's six poles move together, keeping Eq. 161's spread (placement needs them
  // distinct): their centre.
  std::vector<double> spread = {-0.0015, -0.0010, 0.0, 0.0010, 0.0020, 0.0030};
  if (m.observer_poles_size() == 6) {
    for (int i = 0; i < 6; ++i) spread[i] = m.observer_poles(i) - m.observer_poles(2);
  }
  TunedParameter pole;
  pole.name = "mpc.observer_poles (centre)";
  pole.lo = 0.2;
  pole.hi = 0.95;
  pole.get = [](const ControllerConfig& c) {
    return c.mpc().observer_poles_size() == 6 ? c.mpc().observer_poles(2) : 0.6;
  };
  pole.set = [spread](ControllerConfig& c, double v) {
    auto* f = c.mutable_mpc()->mutable_observer_poles();
    f->Clear();
    for (double s : spread) f->Add(v + s);
  };
  out.push_back(pole);
  return out;
}

std::vector<TunedParameter> mrac_space(const ControllerConfig& t) {
  using A = config::MracAxisTuning;
  std::vector<TunedParameter> out;
  for (const std::string axis : {"pitch", "yaw"}) {
    const bool pitch = axis == "pitch";
    const A& a = pitch ? t.mrac().pitch() : t.mrac().yaw();
    const auto axis_of = [pitch](ControllerConfig& c) {
      return pitch ? c.mutable_mrac()->mutable_pitch() : c.mutable_mrac()->mutable_yaw();
    };
    const auto axis_c = [pitch](const ControllerConfig& c) -> const A& {
      return pitch ? c.mrac().pitch() : c.mrac().yaw();
    };
    const auto add = [&](const std::string& name, double lo, double hi, bool log_scale,
                         double (A::*get)() const, void (A::*set)(double)) {
      TunedParameter p;
      p.name = "mrac." + axis + "." + name;
      p.lo = lo;
      p.hi = hi;
      p.log_scale = log_scale;
      p.get = [=](const ControllerConfig& c) { return (axis_c(c).*get)(); };
      p.set = [=](ControllerConfig& c, double v) { (axis_of(c)->*set)(v); };
      out.push_back(p);
    };
    auto [kl, kh] = around(a.kp_outer_1_s(), 3.0);
    add("kp_outer_1_s", kl, kh, true, &A::kp_outer_1_s, &A::set_kp_outer_1_s);
    auto [rl, rh] = around(a.rate_limit_rad_s(), 3.0);
    add("rate_limit_rad_s", rl, rh, true, &A::rate_limit_rad_s, &A::set_rate_limit_rad_s);
    add("ki_outer_1_s2", 0.0, 4.0, false, &A::ki_outer_1_s2, &A::set_ki_outer_1_s2);
    auto [gl, gh] = around(std::max(a.gamma(), 1e-3), 100.0);
    add("gamma", gl, gh, true, &A::gamma, &A::set_gamma);
    // The reference model's pole, and with it the model-following start θ1 = a_m / b,
    // θ2 = (a_m − a) / b, so adaptation starts where the thesis' did relative to it.
    TunedParameter am;
    am.name = "mrac." + axis + ".reference_pole_1_s";
    std::tie(am.lo, am.hi) = around(a.reference_pole_1_s(), 3.0);
    am.log_scale = true;
    am.get = [=](const ControllerConfig& c) { return axis_c(c).reference_pole_1_s(); };
    am.set = [=](ControllerConfig& c, double v) {
      A* x = axis_of(c);
      x->set_reference_pole_1_s(v);
      x->set_theta1_initial(v / x->model_gain());
      x->set_theta2_initial(std::max(0.0, v - x->model_damping_1_s()) / x->model_gain());
    };
    out.push_back(am);
  }
  using M = config::MracTuning;
  out.push_back(scalar<M>("mrac.mixing_factor", 0.5, 1.3, false, &ControllerConfig::mutable_mrac,
                          &ControllerConfig::mrac, &M::mixing_factor, &M::set_mixing_factor));
  return out;
}

}  // namespace

std::vector<TunedParameter> parameter_space(const config::ControllerConfig& tuning) {
  if (tuning.algorithm() == "cascade") return cascade_space(tuning);
  if (tuning.algorithm() == "lqr") return lqr_space(tuning);
  if (tuning.algorithm() == "mpc") return mpc_space(tuning);
  if (tuning.algorithm() == "mrac") return mrac_space(tuning);
  throw std::invalid_argument("the tuner tunes cascade, lqr, mpc and mrac tunings, not '" +
                              tuning.algorithm() + "'");
}

double to_unit(const TunedParameter& p, double value) {
  const double v = std::clamp(value, p.lo, p.hi);
  const double u =
      p.log_scale ? std::log(v / p.lo) / std::log(p.hi / p.lo) : (v - p.lo) / (p.hi - p.lo);
  return std::clamp(u, 0.0, 1.0);
}

double from_unit(const TunedParameter& p, double unit) {
  const double u = std::clamp(unit, 0.0, 1.0);
  const double v = p.log_scale ? p.lo * std::pow(p.hi / p.lo, u) : p.lo + u * (p.hi - p.lo);
  return p.integer ? std::round(v) : v;
}

}  // namespace aero::tuner
