#include "aero/bound/box_lq.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <utility>
#include <vector>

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

// A Mehrotra predictor-corrector interior point on the box's slacks s = hi − u, u − lo and
// their multipliers λ; the Newton system is the LQ's own, solved by a Riccati pass.
template <int NX>
class InteriorPoint {
 public:
  using Problem = typename BoxLq<NX>::Problem;
  using Input = typename BoxLq<NX>::Input;
  using State = typename BoxLq<NX>::State;
  using Z = typename BoxLq<NX>::Z;

  // A strictly interior start: the guess (or the box centre) kept 1 % of the width inside.
  InteriorPoint(const Problem& p, const std::vector<Input>* u_start)
      : p_(p),
        n_(p.stages.size()),
        u_(n_),
        s_hi_(n_),
        s_lo_(n_),
        l_hi_(n_),
        l_lo_(n_),
        grad_(n_),
        grad_u_(n_),
        sigma_(n_),
        w_(n_),
        du_(n_),
        ds_hi_(n_),
        ds_lo_(n_),
        dl_hi_(n_),
        dl_lo_(n_) {
    for (std::size_t i = 0; i < n_; ++i) {
      const auto& s = p.stages[i];
      const Input margin = 0.01 * (s.hi - s.lo);
      const Input guess = u_start ? (*u_start)[i] : Input(0.5 * (s.hi + s.lo));
      u_[i] = guess.cwiseMax(s.lo + margin).cwiseMin(s.hi - margin);
    }
    x_ = rollout<NX>(p, u_);
    gradients();
    for (const Input& g : grad_u_) gscale_ = std::max(gscale_, g.cwiseAbs().maxCoeff());
    // Multipliers start at μ0 / s with μ0 the size of the gradient times the slack, so the
    // first complementarity residual is on the scale of the problem, not of a unit.
    for (std::size_t i = 0; i < n_; ++i) {
      s_hi_[i] = p.stages[i].hi - u_[i];
      s_lo_[i] = u_[i] - p.stages[i].lo;
      const double mu0 = std::max(gscale_, 1e-300) * 0.5 * (p.stages[i].hi - p.stages[i].lo).mean();
      l_hi_[i] = (mu0 / s_hi_[i].array()).matrix();
      l_lo_[i] = (mu0 / s_lo_[i].array()).matrix();
    }
  }

  double gradient_scale() const { return gscale_; }
  const std::vector<Input>& u() const { return u_; }
  const std::vector<State>& x() const { return x_; }
  double cost() const { return cost_of<NX>(p_, x_, u_); }

  // The duality gap Σ s·λ and the stationarity max |∇_u J + λ_hi − λ_lo|.
  std::pair<double, double> residuals() const {
    double gap = 0.0, stat = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      gap += s_hi_[i].dot(l_hi_[i]) + s_lo_[i].dot(l_lo_[i]);
      stat = std::max(stat, (grad_u_[i] + l_hi_[i] - l_lo_[i]).cwiseAbs().maxCoeff());
    }
    return {gap, stat};
  }

  // One predictor-corrector step from the point whose duality gap is `gap`.
  void step(double gap) {
    const double count = 4.0 * static_cast<double>(n_);  // two bounds on two inputs
    const double mu = gap / count;
    for (std::size_t i = 0; i < n_; ++i) {
      sigma_[i] =
          (l_hi_[i].array() / s_hi_[i].array() + l_lo_[i].array() / s_lo_[i].array()).matrix();
    }
    factorise<NX>(p_, sigma_, factor_);
    // Predictor: the affine-scaling direction (σ = 0).
    std::vector<Input> rc_hi(n_), rc_lo(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      rc_hi[i] = -(s_hi_[i].array() * l_hi_[i].array()).matrix();
      rc_lo[i] = -(s_lo_[i].array() * l_lo_[i].array()).matrix();
    }
    solve_with(rc_hi, rc_lo);
    const double a_aff = longest_step(1.0);
    double gap_aff = 0.0;
    for (std::size_t i = 0; i < n_; ++i) {
      gap_aff += (s_hi_[i] + a_aff * ds_hi_[i]).dot(l_hi_[i] + a_aff * dl_hi_[i]) +
                 (s_lo_[i] + a_aff * ds_lo_[i]).dot(l_lo_[i] + a_aff * dl_lo_[i]);
    }
    const double centring = std::pow(std::max(gap_aff, 0.0) / gap, 3.0);
    // Corrector: centring σμ and the second-order term δs_aff ∘ δλ_aff.
    for (std::size_t i = 0; i < n_; ++i) {
      rc_hi[i] = (centring * mu - s_hi_[i].array() * l_hi_[i].array() -
                  ds_hi_[i].array() * dl_hi_[i].array())
                     .matrix();
      rc_lo[i] = (centring * mu - s_lo_[i].array() * l_lo_[i].array() -
                  ds_lo_[i].array() * dl_lo_[i].array())
                     .matrix();
    }
    solve_with(rc_hi, rc_lo);
    // One step length for primal and dual: the problem is a QP, whose stationarity row couples
    // them.
    const double alpha = longest_step(0.995);
    for (std::size_t i = 0; i < n_; ++i) {
      u_[i] += alpha * du_[i];
      l_hi_[i] += alpha * dl_hi_[i];
      l_lo_[i] += alpha * dl_lo_[i];
      // Slacks from u itself, so the box holds exactly, not only to rounding of the updates.
      s_hi_[i] = (p_.stages[i].hi - u_[i]).cwiseMax(1e-300);
      s_lo_[i] = (u_[i] - p_.stages[i].lo).cwiseMax(1e-300);
    }
    x_ = rollout<NX>(p_, u_);
    gradients();
  }

 private:
  // The gradient of the cost at (x, u) per stage, and the reduced gradient ∇_u J by an adjoint
  // pass.
  void gradients() {
    for (std::size_t i = 0; i < n_; ++i) {
      Z z;
      z << x_[i], u_[i];
      grad_[i] = p_.stages[i].h * z + p_.stages[i].g;
    }
    grad_terminal_ = p_.h_terminal * x_[n_] + p_.g_terminal;
    State adj = grad_terminal_;
    for (std::size_t i = n_; i-- > 0;) {
      grad_u_[i] = grad_[i].template tail<2>() + p_.stages[i].b.transpose() * adj;
      adj = grad_[i].template head<NX>() + p_.stages[i].a.transpose() * adj;
    }
  }

  // δλ = (rc − λ δs) / s with δs_hi = −δu, δs_lo = δu; substituted into the stationarity row
  // this is the linear term w = λ_hi − λ_lo + rc_hi / s_hi − rc_lo / s_lo.
  void solve_with(const std::vector<Input>& rc_hi, const std::vector<Input>& rc_lo) {
    for (std::size_t i = 0; i < n_; ++i) {
      w_[i] = l_hi_[i] - l_lo_[i] + (rc_hi[i].array() / s_hi_[i].array()).matrix() -
              (rc_lo[i].array() / s_lo_[i].array()).matrix();
    }
    newton_step<NX>(p_, factor_, grad_, grad_terminal_, w_, du_);
    for (std::size_t i = 0; i < n_; ++i) {
      ds_hi_[i] = -du_[i];
      ds_lo_[i] = du_[i];
      dl_hi_[i] =
          ((rc_hi[i].array() - l_hi_[i].array() * ds_hi_[i].array()) / s_hi_[i].array()).matrix();
      dl_lo_[i] =
          ((rc_lo[i].array() - l_lo_[i].array() * ds_lo_[i].array()) / s_lo_[i].array()).matrix();
    }
  }

  double longest_step(double tau) const {
    return std::min({step_to_boundary(s_hi_, ds_hi_, tau), step_to_boundary(s_lo_, ds_lo_, tau),
                     step_to_boundary(l_hi_, dl_hi_, tau), step_to_boundary(l_lo_, dl_lo_, tau)});
  }

  const Problem& p_;
  std::size_t n_;
  std::vector<Input> u_, s_hi_, s_lo_, l_hi_, l_lo_;
  std::vector<State> x_;
  std::vector<Z> grad_;
  std::vector<Input> grad_u_, sigma_, w_, du_, ds_hi_, ds_lo_, dl_hi_, dl_lo_;
  State grad_terminal_;
  Factor<NX> factor_;
  double gscale_ = 0.0;
};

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
  InteriorPoint<NX> ip(p, u_start);
  typename BoxLq<NX>::Result r;
  r.gradient_scale = ip.gradient_scale();
  for (int it = 0;; ++it) {
    const auto [gap, stat] = ip.residuals();
    r.iterations = it;
    r.duality_gap = gap;
    r.stationarity = stat;
    r.cost = ip.cost();
    if (gap <= options.tolerance * std::max(std::abs(r.cost), options.cost_floor) &&
        stat <= options.tolerance * std::max(ip.gradient_scale(), 1e-300)) {
      r.status = BoxLqStatus::kOptimal;
      break;
    }
    if (it >= options.max_iterations) {
      r.status = BoxLqStatus::kIterationLimit;
      break;
    }
    ip.step(gap);
  }
  r.u = ip.u();
  r.x = ip.x();
  return r;
}

template BoxLq<4>::Result solve_box_lq<4>(const BoxLq<4>::Problem&, const BoxLqOptions&,
                                          const std::vector<BoxLq<4>::Input>*);
template BoxLq<6>::Result solve_box_lq<6>(const BoxLq<6>::Problem&, const BoxLqOptions&,
                                          const std::vector<BoxLq<6>::Input>*);
template double box_lq_cost<4>(const BoxLq<4>::Problem&, const std::vector<BoxLq<4>::Input>&);
template double box_lq_cost<6>(const BoxLq<6>::Problem&, const std::vector<BoxLq<6>::Input>&);

}  // namespace aero
