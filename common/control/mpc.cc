#include "aero/control/mpc.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

#include "aero/control/laguerre.h"

namespace aero {
namespace {

void require(bool ok, const std::string& field, const std::string& what) {
  if (!ok) throw std::invalid_argument("mpc: " + field + " " + what);
}

// Rows of M per constrained sample and input: u ≤ u_max, −u ≤ −u_min, Δu ≤ Δu_max, −Δu ≤ Δu_max.
constexpr int kRowsPerInput = 4;

}  // namespace

MpcDesign design_mpc(const MpcConfig& c) {
  require(c.a.allFinite() && c.b.allFinite(), "design_model", "must be finite");
  require(c.sample_time_s > 0.0 && std::isfinite(c.sample_time_s), "sample_time_s", "must be > 0");
  require(c.prediction_horizon >= 1 && c.prediction_horizon <= 5000, "prediction_horizon",
          "must be in [1, 5000]");
  for (int j = 0; j < 2; ++j) {
    require(c.laguerre_a[j] > 0.0 && c.laguerre_a[j] < 1.0, "laguerre_a",
            "must be in (0, 1) for each input");
    require(c.laguerre_n[j] >= 1, "laguerre_n", "must be >= 1 for each input");
    require(c.output_weight[j] >= 0.0 && std::isfinite(c.output_weight[j]), "output_weight",
            "must be >= 0");
    require(c.input_weight[j] > 0.0 && std::isfinite(c.input_weight[j]), "input_weight",
            "must be > 0 (R_L positive definite)");
  }
  require(c.output_weight[0] + c.output_weight[1] > 0.0, "output_weight", "must not all be 0");
  const int nt = c.laguerre_n[0] + c.laguerre_n[1];
  require(nt <= kQpMaxVariables, "laguerre_n",
          "sum must be at most " + std::to_string(kQpMaxVariables));
  require(std::isfinite(c.u_min_v) && std::isfinite(c.u_max_v) && c.u_min_v < c.u_max_v, "u_min_v",
          "must be below u_max_v (infeasible constraints)");
  require(c.u_min_v <= 0.0 && c.u_max_v >= 0.0, "u_min_v",
          "and u_max_v must bracket 0 V (infeasible constraints at rest)");
  require(c.du_max_v > 0.0 && std::isfinite(c.du_max_v), "du_max_v",
          "must be > 0 (infeasible constraints)");
  require(
      c.constraint_samples >= 0 && c.constraint_samples * 2 * kRowsPerInput <= kQpMaxConstraints,
      "constraint_samples",
      "must be in [0, " + std::to_string(kQpMaxConstraints / (2 * kRowsPerInput)) + "]");
  require(c.observer_poles.size() == 6, "observer_poles", "must list 6 poles");
  for (double p : c.observer_poles) {
    require(std::abs(p) < 1.0, "observer_poles", "must lie inside the unit circle");
  }

  MpcDesign d;
  d.variables = nt;
  d.plant = discretize(c.a, c.b, c.sample_time_s);
  Eigen::MatrixXd cm = Eigen::MatrixXd::Zero(2, 4);
  cm(0, kPitch) = 1.0;
  cm(1, kYaw) = 1.0;
  const Eigen::MatrixXd& am = d.plant.a;
  const Eigen::MatrixXd& bm = d.plant.b;
  d.a = Eigen::MatrixXd::Zero(6, 6);
  d.a.topLeftCorner(4, 4) = am;
  d.a.bottomLeftCorner(2, 4) = cm * am;
  d.a.bottomRightCorner(2, 2).setIdentity();
  d.b = Eigen::MatrixXd(6, 2);
  d.b << bm, cm * bm;
  d.c = Eigen::MatrixXd::Zero(2, 6);
  d.c.rightCols(2).setIdentity();
  const int rank = controllability_rank(d.a, d.b);
  require(rank == 6, "design_model",
          "gives an uncontrollable augmented pair (rank " + std::to_string(rank) + " < 6)");

  const LaguerreBasis l1 = laguerre_basis(c.laguerre_a[0], c.laguerre_n[0]);
  const LaguerreBasis l2 = laguerre_basis(c.laguerre_a[1], c.laguerre_n[1]);
  const int np = c.prediction_horizon;
  const int samples = std::max(np, c.constraint_samples);
  const Eigen::MatrixXd s1 = laguerre_sequence(l1, samples), s2 = laguerre_sequence(l2, samples);
  // L(i)ᵀ as a 2 x Nt block-diagonal row pair.
  auto l_row = [&](int i) {
    Eigen::MatrixXd l = Eigen::MatrixXd::Zero(2, nt);
    l.block(0, 0, 1, l1.n) = s1.col(i).transpose();
    l.block(1, l1.n, 1, l2.n) = s2.col(i).transpose();
    return l;
  };
  Eigen::MatrixXd q = Eigen::MatrixXd::Zero(6, 6);
  q(4, 4) = c.output_weight[0];
  q(5, 5) = c.output_weight[1];
  d.omega = Eigen::MatrixXd::Zero(nt, nt);
  d.psi = Eigen::MatrixXd::Zero(nt, 6);
  Eigen::MatrixXd phi = Eigen::MatrixXd::Zero(6, nt);
  Eigen::MatrixXd a_pow = Eigen::MatrixXd::Identity(6, 6);
  for (int m = 1; m <= np; ++m) {
    phi = d.a * phi + d.b * l_row(m - 1);
    a_pow = d.a * a_pow;
    d.omega += phi.transpose() * q * phi;
    d.psi += phi.transpose() * q * a_pow;
  }
  for (int i = 0; i < l1.n; ++i) d.omega(i, i) += c.input_weight[0];
  for (int i = 0; i < l2.n; ++i) d.omega(l1.n + i, l1.n + i) += c.input_weight[1];
  d.omega = 0.5 * (d.omega + d.omega.transpose());
  d.l0 = l_row(0);
  d.k_mpc = d.l0 * d.omega.llt().solve(d.psi);
  d.closed_loop_poles = Eigen::EigenSolver<Eigen::MatrixXd>(d.a - d.b * d.k_mpc).eigenvalues();

  const int nc = c.constraint_samples;
  d.m = Eigen::MatrixXd::Zero(nc * 2 * kRowsPerInput, nt);
  Eigen::MatrixXd cumulative = Eigen::MatrixXd::Zero(2, nt);
  for (int i = 0; i < nc; ++i) {
    const Eigen::MatrixXd li = l_row(i);
    cumulative += li;
    for (int j = 0; j < 2; ++j) {
      const int row = (i * 2 + j) * kRowsPerInput;
      d.m.row(row) = cumulative.row(j);
      d.m.row(row + 1) = -cumulative.row(j);
      d.m.row(row + 2) = li.row(j);
      d.m.row(row + 3) = -li.row(j);
    }
  }

  Eigen::VectorXcd poles(6);
  for (int i = 0; i < 6; ++i) poles(i) = c.observer_poles[i];
  try {
    d.observer_gain = place_observer_poles(d.a, d.c, poles);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("mpc: observer_poles cannot be placed: ") + e.what());
  }
  d.observer_poles = Eigen::EigenSolver<Eigen::MatrixXd>(d.a - d.observer_gain * d.c).eigenvalues();
  return d;
}

MpcController::MpcController(const MpcConfig& config)
    : config_(config), design_(design_mpc(config)), qp_(design_.omega, design_.m) {
  if (!(config_.voltage_limit_v > 0.0)) {
    throw std::invalid_argument("mpc: voltage_limit_v must be > 0");
  }
  if (config_.qp_max_iterations < 1) {
    throw std::invalid_argument("mpc: qp_max_iterations must be >= 1");
  }
  if (!(config_.qp_tolerance > 0.0)) throw std::invalid_argument("mpc: qp_tolerance must be > 0");
  a_ = design_.a;
  b_ = design_.b;
  k_ob_ = design_.observer_gain;
}

void MpcController::reset() { state_ = State{}; }

void MpcController::sample(const ControlInput& in) {
  State& s = state_;
  const Eigen::Vector2d y(in.x[kPitch], in.x[kYaw]);
  // u(k−1): what really drove the plant, within the MPC's own limits so that η = 0 stays a
  // feasible start of the QP.
  const InputVector u_prev = in.applied.cwiseMax(config_.u_min_v).cwiseMin(config_.u_max_v);
  if (!s.started) {
    s.x_hat.setZero();
    s.x_hat.tail<2>() = y;
    s.u_before = u_prev;
  } else {
    // Eq. 78 over the last MPC interval, with the applied increment.
    const Eigen::Vector2d du = u_prev - s.u_before;
    const Eigen::Vector2d innovation = s.y_prev - s.x_hat.tail<2>();
    s.x_hat = a_ * s.x_hat + b_ * du + k_ob_ * innovation;
  }
  AugmentedVector x_err = s.x_hat;
  x_err(4) -= in.reference.pitch_rad;
  x_err(5) -= in.reference.yaw_rad;

  QpVector h(design_.variables);
  h.noalias() = design_.psi * x_err;
  const int nc = config_.constraint_samples;
  QpConstraintVector gamma(design_.m.rows());
  for (int i = 0; i < nc; ++i) {
    for (int j = 0; j < 2; ++j) {
      const int row = (i * 2 + j) * kRowsPerInput;
      gamma(row) = config_.u_max_v - u_prev[j];
      gamma(row + 1) = -config_.u_min_v + u_prev[j];
      gamma(row + 2) = config_.du_max_v;
      gamma(row + 3) = config_.du_max_v;
    }
  }
  const QpVector start = QpVector::Zero(design_.variables);
  const QpResult r = qp_.solve(h, gamma, config_.qp_solver, start, config_.qp_max_iterations,
                               config_.qp_tolerance);
  s.last_qp_iterations = r.iterations;
  s.last_qp_status = r.status;
  InputVector du;
  du.noalias() = design_.l0 * r.x;
  s.u_out = u_prev + du;
  s.u_before = u_prev;
  s.y_prev = y;
}

ControlOutput MpcController::step(const ControlInput& in) {
  if (!is_finite(in)) return finish_output(InputVector::Constant(NAN), config_.voltage_limit_v);
  const double t_s = static_cast<double>(in.k) * in.period_s;
  if (!state_.started || t_s >= state_.next_sample_s - 1e-9 ||
      t_s < state_.next_sample_s - 2.0 * config_.sample_time_s) {
    sample(in);
    state_.started = true;
    state_.next_sample_s = t_s + config_.sample_time_s;
  }
  return finish_output(state_.u_out, config_.voltage_limit_v);
}

}  // namespace aero
