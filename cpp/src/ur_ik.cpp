#include "sensorplan/ur_ik.hpp"

#include <algorithm>
#include <cmath>

namespace sensorplan {

namespace {

constexpr double kCosineSlack = 1e-9;     // see opw_ik.cpp
constexpr double kWristSingular = 1e-10;  // sin(theta5) below which joint 6's axis is joint 4's

// One standard DH row, Rz(theta) Tz(d) Tx(a) Rx(alpha), with cos/sin of alpha given.
Eigen::Isometry3d dh(double theta, double d, double a, double ca, double sa) {
  const double ct = std::cos(theta), st = std::sin(theta);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  t.translation() << a * ct, a * st, d;
  return t;
}

}  // namespace

Eigen::Isometry3d ur_fk(const UrGeometry& g, const Joints6& t) {
  return dh(t[0], 0.0, 0.0, 0.0, 1.0) * dh(t[1], 0.0, g.a2, 1.0, 0.0) * dh(t[2], 0.0, g.a3, 1.0, 0.0) *
         dh(t[3], g.d4, 0.0, 0.0, 1.0) * dh(t[4], g.d5, 0.0, 0.0, -1.0) * dh(t[5], 0.0, 0.0, 1.0, 0.0);
}

unsigned ur_solve(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                  std::array<Joints6, 8>& out, unsigned wanted, double* margin) {
  const Eigen::Vector3d p = flange.translation();
  const Eigen::Matrix3d& R = flange.linear();
  // Shoulder: frame 6's origin lies d4 along z1 = (sin theta1, -cos theta1, 0) from the base's origin.
  const double rho = std::hypot(p.x(), p.y());
  if (!(rho > 0.0)) return 0u;  // on joint 1's axis, which a lateral offset d4 != 0 never reaches
  double ratio = g.d4 / rho;
  if (margin) *margin = 1.0 - std::abs(ratio);
  if (std::abs(ratio) > 1.0 + kCosineSlack) return 0u;
  double best_margin = -INFINITY;
  ratio = std::clamp(ratio, -1.0, 1.0);
  const double heading = std::atan2(p.y(), p.x()), lean = std::asin(ratio);
  const double a2a3 = 2.0 * g.a2 * g.a3, reach2 = g.a2 * g.a2 + g.a3 * g.a3;
  unsigned found = 0;
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    if (!(wanted & (0xfu << (4 * shoulder)))) continue;
    const double theta1 = shoulder == 0 ? heading + lean : heading + M_PI - lean;
    const double c1 = std::cos(theta1), s1 = std::sin(theta1);
    const Eigen::Vector3d z1(s1, -c1, 0.0);
    // Wrist: cos theta5 = z6 . z1; z1 in frame 6 is (s5 c6, -s5 s6, c5).
    const Eigen::Vector3d u = R.transpose() * z1;
    const double c5 = std::clamp(u.z(), -1.0, 1.0);
    const double t5 = std::acos(c5);
    const Eigen::Isometry3d T01 = dh(theta1, 0.0, 0.0, 0.0, 1.0);
    for (int flip = 0; flip < 2; ++flip) {
      const int slot = 4 * shoulder + 2 * flip;
      if (!(wanted & (3u << slot))) continue;
      const double theta5 = flip == 0 ? t5 : -t5;
      const double s5 = std::sin(theta5);
      const double theta6 = std::abs(s5) < kWristSingular ? seed[5] : std::atan2(-u.y() / s5, u.x() / s5);
      // The planar 3R of joints 2-4: Rz(theta2) Tx(a2) Rz(theta3) Tx(a3) Rz(theta4).
      const Eigen::Isometry3d T46 = dh(theta5, g.d5, 0.0, 0.0, -1.0) * dh(theta6, 0.0, 0.0, 1.0, 0.0);
      const Eigen::Isometry3d T13 = T01.inverse(Eigen::Isometry) * flange * T46.inverse(Eigen::Isometry) *
                                    dh(0.0, g.d4, 0.0, 0.0, 1.0).inverse(Eigen::Isometry);
      const double x = T13.translation().x(), y = T13.translation().y();
      double c3 = (x * x + y * y - reach2) / a2a3;
      best_margin = std::max(best_margin, 1.0 - std::abs(c3));
      if (std::abs(c3) > 1.0 + kCosineSlack) continue;
      c3 = std::clamp(c3, -1.0, 1.0);
      const double t3 = std::acos(c3);
      const double sum = std::atan2(T13.linear()(1, 0), T13.linear()(0, 0));
      for (int elbow = 0; elbow < 2; ++elbow) {
        const double theta3 = elbow == 0 ? t3 : -t3;
        const double theta2 = std::atan2(y, x) - std::atan2(g.a3 * std::sin(theta3), g.a2 + g.a3 * std::cos(theta3));
        out[slot + elbow] = {theta1, theta2, theta3, sum - theta2 - theta3, theta5, theta6};
        found |= 1u << (slot + elbow);
      }
    }
  }
  if (margin && best_margin > -INFINITY) *margin = best_margin;
  return found;
}

}  // namespace sensorplan
