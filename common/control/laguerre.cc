#include "aero/control/laguerre.h"

#include <cmath>
#include <stdexcept>

namespace aero {

LaguerreBasis laguerre_basis(double a, int n) {
  if (!(a > 0.0 && a < 1.0)) throw std::invalid_argument("laguerre: a must be in (0, 1)");
  if (n < 1) throw std::invalid_argument("laguerre: n must be >= 1");
  LaguerreBasis basis;
  basis.a = a;
  basis.n = n;
  const double beta = 1.0 - a * a;
  basis.a_l = Eigen::MatrixXd::Zero(n, n);
  basis.l0.resize(n);
  for (int j = 0; j < n; ++j) {
    basis.a_l(j, j) = a;
    for (int k = 0; k < j; ++k) basis.a_l(j, k) = std::pow(-a, j - k - 1) * beta;
    basis.l0(j) = std::sqrt(beta) * std::pow(-a, j);
  }
  return basis;
}

Eigen::MatrixXd laguerre_sequence(const LaguerreBasis& basis, int samples) {
  Eigen::MatrixXd out(basis.n, samples);
  Eigen::VectorXd l = basis.l0;
  for (int i = 0; i < samples; ++i) {
    out.col(i) = l;
    l = basis.a_l * l;
  }
  return out;
}

}  // namespace aero
