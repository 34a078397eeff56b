#include "aero/control/lqr.h"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

namespace aero {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("lqr: " + field + " " + what);
}

Eigen::MatrixXd output_matrix() {
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(2, 4);
  c(0, kPitch) = 1.0;
  c(1, kYaw) = 1.0;
  return c;
}

}  // namespace

LqrControllerDesign design_lqr_controller(const LqrConfig& cfg) {
  require(cfg.a.allFinite() && cfg.b.allFinite(), "design_model", "must be finite");
  for (double q : cfg.q_diag) {
    require(q >= 0.0 && std::isfinite(q), "q_diag", "must be >= 0 (Q positive semidefinite)");
  }
  require(cfg.q_diag[4] > 0.0 && cfg.q_diag[5] > 0.0, "q_diag",
          "must weight both integrators (elements 5 and 6 > 0), or they are not stabilised");
  for (double r : cfg.r_diag) {
    require(r > 0.0 && std::isfinite(r), "r_diag", "must be > 0 (R positive definite)");
  }
  require(cfg.observer_speed_factor >= 1.0 && std::isfinite(cfg.observer_speed_factor),
          "observer_speed_factor", "must be >= 1");
  require(cfg.control_period_s > 0.0 && cfg.control_period_s <= 0.1, "control_period_s",
          "must be in (0, 0.1] s");
  require(cfg.integrator_limit_rad_s > 0.0, "integrator_limit_rad_s", "must be > 0");
  require(cfg.voltage_limit_v > 0.0, "voltage_limit_v", "must be > 0");

  const Eigen::MatrixXd a = cfg.a, b = cfg.b, c = output_matrix();
  const int rank = controllability_rank(a, b);
  require(rank == 4, "design_model",
          "(A, B) is not controllable (rank " + std::to_string(rank) + " < 4)");
  require(observability_rank(a, c) == 4, "design_model",
          "(A, C) is not observable from pitch and yaw");

  LqrControllerDesign d;
  d.a_aug = Eigen::MatrixXd::Zero(6, 6);
  d.a_aug.topLeftCorner(4, 4) = a;
  d.a_aug.bottomLeftCorner(2, 4) = c;
  d.b_aug = Eigen::MatrixXd::Zero(6, 2);
  d.b_aug.topRows(4) = b;
  require(controllability_rank(d.a_aug, d.b_aug) == 6, "design_model",
          "with integrators is not controllable (a zero of the plant at s = 0)");
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(6, 6), r = Eigen::MatrixXd::Zero(2, 2);
  for (int i = 0; i < 6; ++i) q(i, i) = cfg.q_diag[i];
  for (int i = 0; i < 2; ++i) r(i, i) = cfg.r_diag[i];
  try {
    d.lqr = design_lqr(d.a_aug, d.b_aug, q, r);
    d.plant_lqr = design_lqr(a, b, q.topLeftCorner(4, 4), r);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("lqr: q_diag gives no LQR solution: ") + e.what());
  }
  d.k_x = d.lqr.k.leftCols(4);
  d.k_z = d.lqr.k.rightCols(2);
  require(Eigen::FullPivLU<Eigen::MatrixXd>(d.k_z).rcond() > 1e-9, "q_diag",
          "gives integrator gains K_z that cannot be inverted for back-calculation");

  d.prefilter = Eigen::MatrixXd::Zero(2, 2);
  if (cfg.use_prefilter) {
    const Eigen::MatrixXd bk_a = b * d.k_x - a;
    Eigen::FullPivLU<Eigen::MatrixXd> lu(bk_a);
    require(lu.isInvertible(), "q_diag", "gives B K_x − A singular: no pre-filter (Eq. 44)");
    const Eigen::MatrixXd dc = c * lu.solve(b);
    Eigen::FullPivLU<Eigen::MatrixXd> dlu(dc);
    require(dlu.isInvertible(), "q_diag", "gives a singular DC gain: no pre-filter (Eq. 44)");
    d.prefilter = dlu.inverse();
  }

  d.observer_model = discretize(a, b, cfg.control_period_s);
  d.observer_poles_continuous = cfg.observer_speed_factor * d.plant_lqr.poles;
  d.observer_poles_discrete.resize(4);
  for (int i = 0; i < 4; ++i) {
    d.observer_poles_discrete(i) = std::exp(d.observer_poles_continuous(i) * cfg.control_period_s);
  }
  try {
    d.observer_gain = place_observer_poles(d.observer_model.a, c, d.observer_poles_discrete);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("lqr: observer_speed_factor: ") + e.what());
  }
  return d;
}

LqrController::LqrController(const LqrConfig& config)
    : config_(config), design_(design_lqr_controller(config)) {
  ad_ = design_.observer_model.a;
  bd_ = design_.observer_model.b;
  l_ = design_.observer_gain;
  k_x_ = design_.k_x;
  k_z_ = design_.k_z;
  k_z_inv_ = k_z_.inverse();
  v_ = design_.prefilter;
}

void LqrController::reset() { state_ = State{}; }

ControlOutput LqrController::step(const ControlInput& in) {
  if (!is_finite(in)) return finish_output(InputVector::Constant(NAN), config_.voltage_limit_v);
  State& s = state_;
  const Eigen::Vector2d y(in.x[kPitch], in.x[kYaw]);
  const double lim = config_.integrator_limit_rad_s;
  if (!s.started) {
    s.x_hat.setZero();
    s.x_hat[kPitch] = y[0];
    s.x_hat[kYaw] = y[1];
    s.z.setZero();
  } else {
    // Back-calculation: the integrators that would have produced what was applied.
    if (in.applied != s.last_output) {
      s.z = (k_z_inv_ * (s.last_free - in.applied) + s.last_increment).cwiseMax(-lim).cwiseMin(lim);
    }
    if (config_.use_observer) {
      const Eigen::Vector2d innovation(s.y_prev[0] - s.x_hat[kPitch], s.y_prev[1] - s.x_hat[kYaw]);
      s.x_hat = ad_ * s.x_hat + bd_ * in.applied + l_ * innovation;
    }
  }
  if (!config_.use_observer) s.x_hat = in.x;
  s.started = true;

  const Eigen::Vector2d r(in.reference.pitch_rad, in.reference.yaw_rad);
  const Eigen::Vector2d free = v_ * r - k_x_ * s.x_hat;
  const InputVector raw = free - k_z_ * s.z;
  s.last_free = free;
  const ControlOutput out = finish_output(raw, config_.voltage_limit_v);
  s.last_output = out.u;
  // Conditional integration: while a motor saturates the integrators hold (anti-windup).
  s.last_increment = out.status == ControlStatus::kSaturated
                         ? Eigen::Vector2d::Zero()
                         : Eigen::Vector2d(in.period_s * (y - r));
  s.z = (s.z + s.last_increment).cwiseMax(-lim).cwiseMin(lim);
  s.y_prev = y;
  return out;
}

}  // namespace aero
