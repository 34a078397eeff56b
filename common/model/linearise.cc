#include "aero/model/linearise.h"

#include <Eigen/Dense>

#include "aero/model/parts.h"

namespace aero {

LinearDesign linear_design(const PlantModel& model, const LinearisationBox& box) {
  LinearDesign out;
  // A linear structure with nothing added is its own design; with parts (a dead zone, a lag,
  // friction) it is regressed like any other, so the design sees their average effect.
  if (model.body() == BodyKind::kLinear && parts_on(model.params()).empty()) {
    out.a = model.params().linear.a;
    out.b = model.params().linear.b;
    out.r2[0] = out.r2[1] = 1.0;
    return out;
  }
  const int n = box.points_per_axis;
  const auto at = [n](double half, int i) { return half * (2.0 * i / (n - 1) - 1.0); };
  const int rows = n * n * n * n * n;
  Eigen::MatrixXd phi_p(rows, 4), phi_y(rows, 3);
  Eigen::VectorXd acc_p(rows), acc_y(rows);
  int row = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k)
        for (int l = 0; l < n; ++l)
          for (int m = 0; m < n; ++m, ++row) {
            const StateVector x(at(box.pitch_rad, i), 0.0, at(box.pitch_rate_rad_s, j),
                                at(box.yaw_rate_rad_s, k));
            const InputVector u(at(box.voltage_v, l), at(box.voltage_v, m));
            const StateVector dx = model.body_derivative(x, u);
            phi_p.row(row) << x[kPitch], x[kPitchRate], u[kV0], u[kV1];
            phi_y.row(row) << x[kYawRate], u[kV0], u[kV1];
            acc_p[row] = dx[kPitchRate];
            acc_y[row] = dx[kYawRate];
          }
  const Eigen::VectorXd bp = phi_p.colPivHouseholderQr().solve(acc_p);
  const Eigen::VectorXd by = phi_y.colPivHouseholderQr().solve(acc_y);
  out.a(kPitch, kPitchRate) = 1.0;
  out.a(kYaw, kYawRate) = 1.0;
  out.a(kPitchRate, kPitch) = bp[0];
  out.a(kPitchRate, kPitchRate) = bp[1];
  out.b(kPitchRate, kV0) = bp[2];
  out.b(kPitchRate, kV1) = bp[3];
  out.a(kYawRate, kYawRate) = by[0];
  out.b(kYawRate, kV0) = by[1];
  out.b(kYawRate, kV1) = by[2];
  const auto r2 = [](const Eigen::MatrixXd& phi, const Eigen::VectorXd& beta,
                     const Eigen::VectorXd& y) {
    const double ss = (y.array() - y.mean()).square().sum();
    return ss > 0.0 ? 1.0 - (y - phi * beta).squaredNorm() / ss : 1.0;
  };
  out.r2[0] = r2(phi_p, bp, acc_p);
  out.r2[1] = r2(phi_y, by, acc_y);
  return out;
}

}  // namespace aero
