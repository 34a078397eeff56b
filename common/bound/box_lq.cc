#include "aero/bound/box_lq.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {
namespace {

using Mat4 = Eigen::Matrix4d;
using Mat2 = Eigen::Matrix2d;
using Mat24 = Eigen::Matrix<double, 2, 4>;
using Vec6 = Eigen::Matrix<double, 6, 1>;

std::vector<LqState> rollout(const BoxLqProblem& p, const std::vector<LqInput>& u) {
  std::vector<LqState> x(p.stages.size() + 1);
  x[0] = p.x0;
  for (std::size_t k = 0; k < p.stages.size(); ++k) {
    x[k + 1] = p.stages[k].a * x[k] + p.stages[k].b * u[k];
  }
  return x;
}

double cost_of(const BoxLqProblem& p, const std::vector<LqState>& x,
               const std::vector<LqInput>& u) {
  double j = 0.0;
  for (std::size_t k = 0; k < p.stages.size(); ++k) {
    Vec6 z;
    z << x[k], u[k];
    j += 0.5 * z.dot(p.stages[k].h * z) + p.stages[k].g.dot(z);
  }
  const LqState& xn = x.back();
  return j + 0.5 * xn.dot(p.h_terminal * xn) + p.g_terminal.dot(xn);
}

// Riccati factorisation of the Newton system for a given barrier weight Σ_k: the gains and
// the factors the linear passes need. Depends on Σ only, so the predictor and the corrector
// share it.
struct Factor {
  std::vector<Eigen::LDLT<Mat2>> quu;
  std::vector<Mat24> qux;
  std::vector<Mat24> k;
};

void factorise(const BoxLqProblem& p, const std::vector<LqInput>& sigma, Factor& f) {
  const std::size_t n = p.stages.size();
  f.quu.resize(n);
  f.qux.resize(n);
  f.k.resize(n);
  Mat4 pm = p.h_terminal;
  for (std::size_t i = n; i-- > 0;) {
    const BoxLqStage& s = p.stages[i];
    const Eigen::Matrix<double, 4, 2> pb = pm * s.b;
    Mat2 quu = s.h.block<2, 2>(4, 4) + s.b.transpose() * pb;
    quu.diagonal() += sigma[i];
    quu = 0.5 * (quu + quu.transpose()).eval();
    f.qux[i] = s.h.block<2, 4>(4, 0) + pb.transpose() * s.a;
    f.quu[i].compute(quu);
    f.k[i] = -f.quu[i].solve(f.qux[i]);
    Mat4 next = s.h.block<4, 4>(0, 0) + s.a.transpose() * pm * s.a + f.qux[i].transpose() * f.k[i];
    pm = 0.5 * (next + next.transpose());
  }
}

// Newton step δu for the linear terms w_k on u (the gradient of the cost at the current
// point enters through grad_x / grad_u of each stage); δx_0 = 0.
void newton_step(const BoxLqProblem& p, const Factor& f, const std::vector<Vec6>& grad,
                 const LqState& grad_terminal, const std::vector<LqInput>& w,
                 std::vector<LqInput>& du) {
  const std::size_t n = p.stages.size();
  std::vector<LqInput> kff(n);
  LqState pv = grad_terminal;
  for (std::size_t i = n; i-- > 0;) {
    const BoxLqStage& s = p.stages[i];
    const LqInput qu = grad[i].tail<2>() + w[i] + s.b.transpose() * pv;
    const LqState qx = grad[i].head<4>() + s.a.transpose() * pv;
    kff[i] = -f.quu[i].solve(qu);
    pv = qx + f.qux[i].transpose() * kff[i];
  }
  du.resize(n);
  LqState dx = LqState::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    du[i] = f.k[i] * dx + kff[i];
    dx = p.stages[i].a * dx + p.stages[i].b * du[i];
  }
}

// Largest α ≤ 1 with v + α dv ≥ (1 − τ) v elementwise (fraction to the boundary).
double step_to_boundary(const std::vector<LqInput>& v, const std::vector<LqInput>& dv, double tau) {
  double alpha = 1.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (int j = 0; j < 2; ++j) {
      if (dv[i][j] < 0.0) alpha = std::min(alpha, -tau * v[i][j] / dv[i][j]);
    }
  }
  return alpha;
}

}  // namespace

double box_lq_cost(const BoxLqProblem& problem, const std::vector<LqInput>& u) {
  if (u.size() != problem.stages.size()) {
    throw std::invalid_argument("box_lq_cost: one input per stage is needed");
  }
  return cost_of(problem, rollout(problem, u), u);
}

BoxLqResult solve_box_lq(const BoxLqProblem& p, const BoxLqOptions& options,
                         const std::vector<LqInput>* u_start) {
  const std::size_t n = p.stages.size();
  if (n == 0) throw std::invalid_argument("solve_box_lq: no stages");
  for (const BoxLqStage& s : p.stages) {
    if (!s.lo.allFinite() || !s.hi.allFinite() || (s.hi - s.lo).minCoeff() <= 0.0) {
      throw std::invalid_argument("solve_box_lq: every box needs finite lo < hi");
    }
  }
  if (u_start && u_start->size() != n) {
    throw std::invalid_argument("solve_box_lq: u_start needs one input per stage");
  }
  // A strictly interior start: the guess (or the box centre) kept 1 % of the width inside.
  std::vector<LqInput> u(n), s_hi(n), s_lo(n), l_hi(n), l_lo(n);
  for (std::size_t i = 0; i < n; ++i) {
    const BoxLqStage& s = p.stages[i];
    const LqInput margin = 0.01 * (s.hi - s.lo);
    const LqInput guess = u_start ? (*u_start)[i] : LqInput(0.5 * (s.hi + s.lo));
    u[i] = guess.cwiseMax(s.lo + margin).cwiseMin(s.hi - margin);
  }
  std::vector<Vec6> grad(n);
  std::vector<LqInput> grad_u(n), sigma(n), w(n), du(n), ds_hi(n), ds_lo(n), dl_hi(n), dl_lo(n);
  LqState grad_terminal;
  Factor factor;
  BoxLqResult r;

  // The gradient of the cost at (x, u) per stage, and the reduced gradient ∇_u J by an adjoint
  // pass.
  const auto gradients = [&](const std::vector<LqState>& x) {
    for (std::size_t i = 0; i < n; ++i) {
      Vec6 z;
      z << x[i], u[i];
      grad[i] = p.stages[i].h * z + p.stages[i].g;
    }
    grad_terminal = p.h_terminal * x[n] + p.g_terminal;
    LqState adj = grad_terminal;
    for (std::size_t i = n; i-- > 0;) {
      grad_u[i] = grad[i].tail<2>() + p.stages[i].b.transpose() * adj;
      adj = grad[i].head<4>() + p.stages[i].a.transpose() * adj;
    }
  };

  std::vector<LqState> x = rollout(p, u);
  gradients(x);
  double gscale = 0.0;
  for (const LqInput& g : grad_u) gscale = std::max(gscale, g.cwiseAbs().maxCoeff());
  r.gradient_scale = gscale;
  // Multipliers start at μ0 / s with μ0 the size of the gradient times the slack, so the
  // first complementarity residual is on the scale of the problem, not of a unit.
  for (std::size_t i = 0; i < n; ++i) {
    s_hi[i] = p.stages[i].hi - u[i];
    s_lo[i] = u[i] - p.stages[i].lo;
    const double mu0 = std::max(gscale, 1e-300) * 0.5 * (p.stages[i].hi - p.stages[i].lo).mean();
    l_hi[i] = (mu0 / s_hi[i].array()).matrix();
    l_lo[i] = (mu0 / s_lo[i].array()).matrix();
  }
  const double count = 4.0 * static_cast<double>(n);
  for (int it = 0;; ++it) {
    double gap = 0.0, stat = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      gap += s_hi[i].dot(l_hi[i]) + s_lo[i].dot(l_lo[i]);
      stat = std::max(stat, (grad_u[i] + l_hi[i] - l_lo[i]).cwiseAbs().maxCoeff());
    }
    r.iterations = it;
    r.duality_gap = gap;
    r.stationarity = stat;
    r.cost = cost_of(p, x, u);
    if (gap <= options.tolerance * std::max(std::abs(r.cost), options.cost_floor) &&
        stat <= options.tolerance * std::max(gscale, 1e-300)) {
      r.status = BoxLqStatus::kOptimal;
      break;
    }
    if (it >= options.max_iterations) {
      r.status = BoxLqStatus::kIterationLimit;
      break;
    }
    const double mu = gap / count;
    for (std::size_t i = 0; i < n; ++i) {
      sigma[i] = (l_hi[i].array() / s_hi[i].array() + l_lo[i].array() / s_lo[i].array()).matrix();
    }
    factorise(p, sigma, factor);
    // δλ = (rc − λ δs) / s with δs_hi = −δu, δs_lo = δu; substituted into the stationarity
    // row this is the linear term w = λ_hi − λ_lo + rc_hi / s_hi − rc_lo / s_lo.
    const auto solve_with = [&](const std::vector<LqInput>& rc_hi,
                                const std::vector<LqInput>& rc_lo) {
      for (std::size_t i = 0; i < n; ++i) {
        w[i] = l_hi[i] - l_lo[i] + (rc_hi[i].array() / s_hi[i].array()).matrix() -
               (rc_lo[i].array() / s_lo[i].array()).matrix();
      }
      newton_step(p, factor, grad, grad_terminal, w, du);
      for (std::size_t i = 0; i < n; ++i) {
        ds_hi[i] = -du[i];
        ds_lo[i] = du[i];
        dl_hi[i] =
            ((rc_hi[i].array() - l_hi[i].array() * ds_hi[i].array()) / s_hi[i].array()).matrix();
        dl_lo[i] =
            ((rc_lo[i].array() - l_lo[i].array() * ds_lo[i].array()) / s_lo[i].array()).matrix();
      }
    };
    // Predictor: the affine-scaling direction (σ = 0).
    std::vector<LqInput> rc_hi(n), rc_lo(n);
    for (std::size_t i = 0; i < n; ++i) {
      rc_hi[i] = -(s_hi[i].array() * l_hi[i].array()).matrix();
      rc_lo[i] = -(s_lo[i].array() * l_lo[i].array()).matrix();
    }
    solve_with(rc_hi, rc_lo);
    const double a_aff =
        std::min({step_to_boundary(s_hi, ds_hi, 1.0), step_to_boundary(s_lo, ds_lo, 1.0),
                  step_to_boundary(l_hi, dl_hi, 1.0), step_to_boundary(l_lo, dl_lo, 1.0)});
    double gap_aff = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      gap_aff += (s_hi[i] + a_aff * ds_hi[i]).dot(l_hi[i] + a_aff * dl_hi[i]) +
                 (s_lo[i] + a_aff * ds_lo[i]).dot(l_lo[i] + a_aff * dl_lo[i]);
    }
    const double centring = std::pow(std::max(gap_aff, 0.0) / gap, 3.0);
    // Corrector: centring σμ and the second-order term δs_aff ∘ δλ_aff.
    for (std::size_t i = 0; i < n; ++i) {
      rc_hi[i] =
          (centring * mu - s_hi[i].array() * l_hi[i].array() - ds_hi[i].array() * dl_hi[i].array())
              .matrix();
      rc_lo[i] =
          (centring * mu - s_lo[i].array() * l_lo[i].array() - ds_lo[i].array() * dl_lo[i].array())
              .matrix();
    }
    solve_with(rc_hi, rc_lo);
    // One step length for primal and dual: the problem is a QP, whose stationarity row couples
    // them.
    const double alpha =
        std::min({step_to_boundary(s_hi, ds_hi, 0.995), step_to_boundary(s_lo, ds_lo, 0.995),
                  step_to_boundary(l_hi, dl_hi, 0.995), step_to_boundary(l_lo, dl_lo, 0.995)});
    for (std::size_t i = 0; i < n; ++i) {
      u[i] += alpha * du[i];
      l_hi[i] += alpha * dl_hi[i];
      l_lo[i] += alpha * dl_lo[i];
      // Slacks from u itself, so the box holds exactly, not only to rounding of the updates.
      s_hi[i] = (p.stages[i].hi - u[i]).cwiseMax(1e-300);
      s_lo[i] = (u[i] - p.stages[i].lo).cwiseMax(1e-300);
    }
    x = rollout(p, u);
    gradients(x);
  }
  r.u = u;
  r.x = x;
  return r;
}

}  // namespace aero
