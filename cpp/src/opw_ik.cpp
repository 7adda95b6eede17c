#include "sensorplan/opw_ik.hpp"

#include <algorithm>
#include <cmath>

namespace sensorplan {

namespace {

// Cosines computed from a reachable pose may leave [-1, 1] by rounding; beyond this they mean "out of
// reach" (the solutions are FK-checked afterwards either way).
constexpr double kCosineSlack = 1e-9;
// Below this sin(theta5) the wrist is singular: joints 4 and 6 turn about the same axis.
constexpr double kWristSingular = 1e-10;

Eigen::Matrix3d rot_y(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitY()).toRotationMatrix(); }
Eigen::Matrix3d rot_z(double a) { return Eigen::AngleAxisd(a, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }

}  // namespace

Eigen::Isometry3d opw_fk(const OpwGeometry& g, const Joints6& t) {
  // Wrist centre in the arm plane (x, z), angles measured from z: the upper arm c2 at theta2, the
  // forearm (a2, c3) turned by theta2 + theta3.
  const double t23 = t[1] + t[2];
  const double x = g.a1 + g.c2 * std::sin(t[1]) + g.a2 * std::cos(t23) + g.c3 * std::sin(t23);
  const double z = g.c2 * std::cos(t[1]) - g.a2 * std::sin(t23) + g.c3 * std::cos(t23);
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.translation() = rot_z(t[0]) * Eigen::Vector3d(x, g.b, z);
  f.linear() = rot_z(t[0]) * rot_y(t23) * rot_z(t[3]) * rot_y(t[4]) * rot_z(t[5]);
  return f;
}

unsigned opw_solve(const OpwGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                   std::array<Joints6, 8>& out, unsigned wanted, double* margin) {
  const Eigen::Vector3d w = flange.translation();
  const Eigen::Matrix3d& R = flange.linear();
  // Shoulder: Rz(theta1) (x, b) = (w_x, w_y), x = +-sqrt(rho^2 - b^2).
  const double n2 = w.x() * w.x() + w.y() * w.y() - g.b * g.b;
  if (margin) *margin = std::min(0.0, n2);
  if (n2 < -kCosineSlack * (g.b * g.b + 1e-12)) return 0u;
  const double n = std::sqrt(std::max(0.0, n2));
  // Elbow: the forearm is k long at psi3 from its own axis.
  const double k2 = g.a2 * g.a2 + g.c3 * g.c3;
  const double k = std::sqrt(k2);
  const double psi3 = std::atan2(g.a2, g.c3);  // forearm direction, from z, in the forearm frame
  const double heading = std::atan2(w.y(), w.x());
  unsigned found = 0;
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    if (!(wanted & (0xfu << (4 * shoulder)))) continue;
    const double x = shoulder == 0 ? n : -n;
    const double theta1 = heading - std::atan2(g.b, x);
    const double dx = x - g.a1, dz = w.z();
    const double s2 = dx * dx + dz * dz;
    double cos_phi = (s2 - g.c2 * g.c2 - k2) / (2.0 * g.c2 * k);
    if (margin) *margin = std::max(shoulder == 0 ? -INFINITY : *margin, 1.0 - std::abs(cos_phi));
    if (std::abs(cos_phi) > 1.0 + kCosineSlack) continue;
    cos_phi = std::clamp(cos_phi, -1.0, 1.0);
    const double phi0 = std::acos(cos_phi);
    const double towards = std::atan2(dx, dz);
    for (int elbow = 0; elbow < 2; ++elbow) {
      const int slot = 4 * shoulder + 2 * elbow;
      if (!(wanted & (3u << slot))) continue;
      const double phi = elbow == 0 ? phi0 : -phi0;
      const double theta2 = towards - std::atan2(k * std::sin(phi), g.c2 + k * std::cos(phi));
      const double theta3 = phi - psi3;
      // Wrist: R_0c^T R = Rz(theta4) Ry(theta5) Rz(theta6), ZYZ Euler angles.
      const Eigen::Matrix3d M = (rot_z(theta1) * rot_y(theta2 + theta3)).transpose() * R;
      const double s5 = std::hypot(M(0, 2), M(1, 2));
      for (int flip = 0; flip < 2; ++flip) {
        Joints6& q = out[slot + flip];
        q[0] = theta1;
        q[1] = theta2;
        q[2] = theta3;
        if (s5 < kWristSingular) {
          // theta5 ~ 0: Rz(theta4 + theta6); theta5 ~ pi: Rz(theta4 - theta6) Ry(pi). Joint 4 stays put.
          q[3] = seed[3];
          if (M(2, 2) > 0.0) {
            q[4] = std::atan2(s5, M(2, 2));
            q[5] = std::atan2(M(1, 0), M(0, 0)) - q[3];
          } else {
            q[4] = std::atan2(s5, M(2, 2));
            q[5] = q[3] - std::atan2(-M(1, 0), M(1, 1));
          }
          found |= 1u << slot;
          break;  // one solution: the flip is the same pose
        }
        if (flip == 0) {
          q[3] = std::atan2(M(1, 2), M(0, 2));
          q[4] = std::atan2(s5, M(2, 2));
          q[5] = std::atan2(M(2, 1), -M(2, 0));
        } else {  // the flipped wrist: Rz(t4 + pi) Ry(-t5) Rz(t6 + pi) is the same rotation
          const Joints6& p = out[slot];
          q[3] = p[3] > 0.0 ? p[3] - M_PI : p[3] + M_PI;
          q[4] = -p[4];
          q[5] = p[5] > 0.0 ? p[5] - M_PI : p[5] + M_PI;
        }
        found |= 1u << (slot + flip);
      }
    }
  }
  return found;
}

}  // namespace sensorplan
