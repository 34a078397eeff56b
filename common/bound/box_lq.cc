#include "aero/bound/box_lq.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace aero {
// Not anonymous: the solver's templates, of external linkage, hold these.
namespace box_lq_detail {

using Mat2 = Eigen::Matrix2d;

template <int NX>
struct Types {
  using Lq = BoxLq<NX>;
  using State = typename Lq::State;
  using Input = typename Lq::Input;
  using Z = typename Lq::Z;
  using MatX = Eigen::Matrix<double, NX, NX>;
  using Mat2X = Eigen::Matrix<double, 2, NX>;
  using MatX2 = Eigen::Matrix<double, NX, 2>;
};

template <int NX>
std::vector<typename BoxLq<NX>::State> rollout(const typename BoxLq<NX>::Problem& p,
                                               const std::vector<typename BoxLq<NX>::Input>& u) {
  std::vector<typename BoxLq<NX>::State> x(p.stages.size() + 1);
  x[0] = p.x0;
  for (std::size_t k = 0; k < p.stages.size(); ++k) {
    x[k + 1] = p.stages[k].a * x[k] + p.stages[k].b * u[k];
  }
  return x;
}

template <int NX>
double cost_of(const typename BoxLq<NX>::Problem& p,
               const std::vector<typename BoxLq<NX>::State>& x,
               const std::vector<typename BoxLq<NX>::Input>& u) {
  double j = 0.0;
  for (std::size_t k = 0; k < p.stages.size(); ++k) {
    typename BoxLq<NX>::Z z;
    z << x[k], u[k];
    j += 0.5 * z.dot(p.stages[k].h * z) + p.stages[k].g.dot(z);
  }
  const auto& xn = x.back();
  return j + 0.5 * xn.dot(p.h_terminal * xn) + p.g_terminal.dot(xn);
}

// Riccati factorisation of the Newton system for a given barrier weight Σ_k: the gains and
// the factors the linear passes need. Depends on Σ only, so the predictor and the corrector
// share it.
template <int NX>
struct Factor {
  std::vector<Eigen::LDLT<Mat2>> quu;
  std::vector<typename Types<NX>::Mat2X> qux;
  std::vector<typename Types<NX>::Mat2X> k;
};

template <int NX>
void factorise(const typename BoxLq<NX>::Problem& p,
               const std::vector<typename BoxLq<NX>::Input>& sigma, Factor<NX>& f) {
  using T = Types<NX>;
  const std::size_t n = p.stages.size();
  f.quu.resize(n);
  f.qux.resize(n);
  f.k.resize(n);
  typename T::MatX pm = p.h_terminal;
  for (std::size_t i = n; i-- > 0;) {
    const auto& s = p.stages[i];
    const typename T::MatX2 pb = pm * s.b;
    Mat2 quu = s.h.template block<2, 2>(NX, NX) + s.b.transpose() * pb;
    quu.diagonal() += sigma[i];
    quu = 0.5 * (quu + quu.transpose()).eval();
    f.qux[i] = s.h.template block<2, NX>(NX, 0) + pb.transpose() * s.a;
    f.quu[i].compute(quu);
    f.k[i] = -f.quu[i].solve(f.qux[i]);
    typename T::MatX next = s.h.template block<NX, NX>(0, 0) + s.a.transpose() * pm * s.a +
                            f.qux[i].transpose() * f.k[i];
    pm = 0.5 * (next + next.transpose());
  }
}

// Newton step δu for the linear terms w_k on u (the gradient of the cost at the current
// point enters through grad_x / grad_u of each stage); δx_0 = 0.
template <int NX>
void newton_step(const typename BoxLq<NX>::Problem& p, const Factor<NX>& f,
                 const std::vector<typename BoxLq<NX>::Z>& grad,
                 const typename BoxLq<NX>::State& grad_terminal,
                 const std::vector<typename BoxLq<NX>::Input>& w,
                 std::vector<typename BoxLq<NX>::Input>& du) {
  using State = typename BoxLq<NX>::State;
  using Input = typename BoxLq<NX>::Input;
  const std::size_t n = p.stages.size();
  std::vector<Input> kff(n);
  State pv = grad_terminal;
  for (std::size_t i = n; i-- > 0;) {
    const auto& s = p.stages[i];
    const Input qu = grad[i].template tail<2>() + w[i] + s.b.transpose() * pv;
    const State qx = grad[i].template head<NX>() + s.a.transpose() * pv;
    kff[i] = -f.quu[i].solve(qu);
    pv = qx + f.qux[i].transpose() * kff[i];
  }
  du.resize(n);
  State dx = State::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    du[i] = f.k[i] * dx + kff[i];
    dx = p.stages[i].a * dx + p.stages[i].b * du[i];
  }
}

// Largest α ≤ 1 with v + α dv ≥ (1 − τ) v elementwise (fraction to the boundary).
double step_to_boundary(const std::vector<Eigen::Vector2d>& v,
                        const std::vector<Eigen::Vector2d>& dv, double tau) {
  double alpha = 1.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    for (int j = 0; j < 2; ++j) {
      if (dv[i][j] < 0.0) alpha = std::min(alpha, -tau * v[i][j] / dv[i][j]);
    }
  }
  return alpha;
}

}  // namespace box_lq_detail

using namespace box_lq_detail;

template <int NX>
double box_lq_cost(const typename BoxLq<NX>::Problem& problem,
                   const std::vector<typename BoxLq<NX>::Input>& u) {
  if (u.size() != problem.stages.size()) {
    throw std::invalid_argument("box_lq_cost: one input per stage is needed");
  }
  return cost_of<NX>(problem, rollout<NX>(problem, u), u);
}

template <int NX>
typename BoxLq<NX>::Result solve_box_lq(const typename BoxLq<NX>::Problem& p,
                                        const BoxLqOptions& options,
                                        const std::vector<typename BoxLq<NX>::Input>* u_start) {
  using LqInput = typename BoxLq<NX>::Input;
  using LqState = typename BoxLq<NX>::State;
  using Z = typename BoxLq<NX>::Z;
  const std::size_t n = p.stages.size();
  if (n == 0) throw std::invalid_argument("solve_box_lq: no stages");
  for (const auto& s : p.stages) {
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
    const auto& s = p.stages[i];
    const LqInput margin = 0.01 * (s.hi - s.lo);
    const LqInput guess = u_start ? (*u_start)[i] : LqInput(0.5 * (s.hi + s.lo));
    u[i] = guess.cwiseMax(s.lo + margin).cwiseMin(s.hi - margin);
  }
  std::vector<Z> grad(n);
  std::vector<LqInput> grad_u(n), sigma(n), w(n), du(n), ds_hi(n), ds_lo(n), dl_hi(n), dl_lo(n);
  LqState grad_terminal;
  Factor<NX> factor;
  typename BoxLq<NX>::Result r;

  // The gradient of the cost at (x, u) per stage, and the reduced gradient ∇_u J by an adjoint
  // pass.
  const auto gradients = [&](const std::vector<LqState>& x) {
    for (std::size_t i = 0; i < n; ++i) {
      Z z;
      z << x[i], u[i];
      grad[i] = p.stages[i].h * z + p.stages[i].g;
    }
    grad_terminal = p.h_terminal * x[n] + p.g_terminal;
    LqState adj = grad_terminal;
    for (std::size_t i = n; i-- > 0;) {
      grad_u[i] = grad[i].template tail<2>() + p.stages[i].b.transpose() * adj;
      adj = grad[i].template head<NX>() + p.stages[i].a.transpose() * adj;
    }
  };

  std::vector<LqState> x = rollout<NX>(p, u);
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
  const double count = 4.0 * static_cast<double>(n);  // two bounds on two inputs
  for (int it = 0;; ++it) {
    double gap = 0.0, stat = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      gap += s_hi[i].dot(l_hi[i]) + s_lo[i].dot(l_lo[i]);
      stat = std::max(stat, (grad_u[i] + l_hi[i] - l_lo[i]).cwiseAbs().maxCoeff());
    }
    r.iterations = it;
    r.duality_gap = gap;
    r.stationarity = stat;
    r.cost = cost_of<NX>(p, x, u);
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
    factorise<NX>(p, sigma, factor);
    // δλ = (rc − λ δs) / s with δs_hi = −δu, δs_lo = δu; substituted into the stationarity
    // row this is the linear term w = λ_hi − λ_lo + rc_hi / s_hi − rc_lo / s_lo.
    const auto solve_with = [&](const std::vector<LqInput>& rc_hi,
                                const std::vector<LqInput>& rc_lo) {
      for (std::size_t i = 0; i < n; ++i) {
        w[i] = l_hi[i] - l_lo[i] + (rc_hi[i].array() / s_hi[i].array()).matrix() -
               (rc_lo[i].array() / s_lo[i].array()).matrix();
      }
      newton_step<NX>(p, factor, grad, grad_terminal, w, du);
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
    x = rollout<NX>(p, u);
    gradients(x);
  }
  r.u = u;
  r.x = x;
  return r;
}

template BoxLq<4>::Result solve_box_lq<4>(const BoxLq<4>::Problem&, const BoxLqOptions&,
                                          const std::vector<BoxLq<4>::Input>*);
template BoxLq<6>::Result solve_box_lq<6>(const BoxLq<6>::Problem&, const BoxLqOptions&,
                                          const std::vector<BoxLq<6>::Input>*);
template double box_lq_cost<4>(const BoxLq<4>::Problem&, const std::vector<BoxLq<4>::Input>&);
template double box_lq_cost<6>(const BoxLq<6>::Problem&, const std::vector<BoxLq<6>::Input>&);

}  // namespace aero
