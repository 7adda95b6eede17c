#include "sensorplan/opw_ik.hpp"

#include <algorithm>
#include <cmath>

#include "detail/trig.hpp"

namespace sensorplan {

namespace {

// Cosines computed from a reachable pose may leave [-1, 1] by rounding; beyond this they mean "out of
// reach" (the solutions are FK-checked afterwards either way).
constexpr double kCosineSlack = 1e-9;
// Below this sin(theta5) the wrist is singular: joints 4 and 6 turn about the same axis.
constexpr double kWristSingular = 1e-10;

// Rotations about y and z from the angle's cosine and sine.
Eigen::Matrix3d rot_y(double c, double s) {
  Eigen::Matrix3d m;
  m << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return m;
}
Eigen::Matrix3d rot_z(double c, double s) {
  Eigen::Matrix3d m;
  m << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return m;
}
Eigen::Matrix3d rot_y(double a) {
  double s, c;
  detail::sincos(a, s, c);
  return rot_y(c, s);
}
Eigen::Matrix3d rot_z(double a) {
  double s, c;
  detail::sincos(a, s, c);
  return rot_z(c, s);
}

}  // namespace

Eigen::Isometry3d opw_fk(const OpwGeometry& g, const Joints6& t) {
  // Wrist centre in the arm plane (x, z), angles measured from z: the upper arm c2 at theta2, the
  // forearm (a2, c3) turned by theta2 + theta3.
  const double t23 = t[1] + t[2];
  double c2, s2, c23, s23;
  detail::sincos(t[1], s2, c2);
  detail::sincos(t23, s23, c23);
  const double x = g.a1 + g.c2 * s2 + g.a2 * c23 + g.c3 * s23;
  const double z = g.c2 * c2 - g.a2 * s23 + g.c3 * c23;
  const Eigen::Matrix3d r1 = rot_z(t[0]);
  Eigen::Isometry3d f = Eigen::Isometry3d::Identity();
  f.translation() = r1 * Eigen::Vector3d(x, g.b, z);
  f.linear() = r1 * rot_y(c23, s23) * rot_z(t[3]) * rot_y(t[4]) * rot_z(t[5]);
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
  // Elbow: the forearm is k long at psi3 from its own axis (cos psi3 = c3 / k, sin psi3 = a2 / k).
  const double k2 = g.a2 * g.a2 + g.c3 * g.c3;
  const double k = std::sqrt(k2);
  unsigned found = 0;
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    if (!(wanted & (0xfu << (4 * shoulder)))) continue;
    const double x = shoulder == 0 ? n : -n;
    // theta1 = atan2(w_y, w_x) - atan2(b, x); its cosine and sine without trigonometry.
    const double e1 = w.y() * x - w.x() * g.b, f1 = w.x() * x + w.y() * g.b;
    const double r1 = std::sqrt(e1 * e1 + f1 * f1);
    const double theta1 = detail::atan2(e1, f1);
    const double c1 = r1 > 0.0 ? f1 / r1 : 1.0, s1 = r1 > 0.0 ? e1 / r1 : 0.0;
    const double dx = x - g.a1, dz = w.z();
    const double s2 = dx * dx + dz * dz;
    double cos_phi = (s2 - g.c2 * g.c2 - k2) / (2.0 * g.c2 * k);
    if (margin) *margin = std::max(shoulder == 0 ? -INFINITY : *margin, 1.0 - std::abs(cos_phi));
    if (std::abs(cos_phi) > 1.0 + kCosineSlack) continue;
    cos_phi = std::clamp(cos_phi, -1.0, 1.0);
    const double sin_phi0 = std::sqrt(std::max(0.0, 1.0 - cos_phi * cos_phi));
    for (int elbow = 0; elbow < 2; ++elbow) {
      const int slot = 4 * shoulder + 2 * elbow;
      if (!(wanted & (3u << slot))) continue;
      const double sin_phi = elbow == 0 ? sin_phi0 : -sin_phi0;
      // theta2 = atan2(dx, dz) - atan2(k sin phi, c2 + k cos phi), theta3 = phi - psi3.
      const double X = g.c2 + k * cos_phi, Y = k * sin_phi;
      const double e2 = dx * X - dz * Y, f2 = dz * X + dx * Y;
      const double e3 = g.c3 * sin_phi - g.a2 * cos_phi, f3 = g.c3 * cos_phi + g.a2 * sin_phi;  // k (sin, cos)
      const double theta2 = detail::atan2(e2, f2), theta3 = detail::atan2(e3, f3);
      // cos and sin of theta2 + theta3.
      const double r23 = std::sqrt(e2 * e2 + f2 * f2) * k;
      double c23 = 1.0, s23 = 0.0;
      if (r23 > 0.0) {
        c23 = (f2 * f3 - e2 * e3) / r23;
        s23 = (e2 * f3 + f2 * e3) / r23;
      } else {
        detail::sincos(theta2 + theta3, s23, c23);
      }
      // Wrist: M = (Rz(theta1) Ry(theta2 + theta3))^T R = Rz(theta4) Ry(theta5) Rz(theta6), ZYZ Euler
      // angles; the columns of Rz Ry are p0, p1, p2, and M(i, j) = p_i . R_j.
      const Eigen::Vector3d p0(c1 * c23, s1 * c23, -s23), p1(-s1, c1, 0.0), p2(c1 * s23, s1 * s23, c23);
      const Eigen::Vector3d R2 = R.col(2);
      const double m02 = p0.dot(R2), m12 = p1.dot(R2), m22 = p2.dot(R2);
      const double s5 = std::sqrt(m02 * m02 + m12 * m12);
      for (int flip = 0; flip < 2; ++flip) {
        Joints6& q = out[slot + flip];
        q[0] = theta1;
        q[1] = theta2;
        q[2] = theta3;
        if (s5 < kWristSingular) {
          // theta5 ~ 0: Rz(theta4 + theta6); theta5 ~ pi: Rz(theta4 - theta6) Ry(pi). Joint 4 stays put.
          const Eigen::Vector3d R0 = R.col(0), R1 = R.col(1);
          q[3] = seed[3];
          q[4] = detail::atan2(s5, m22);
          if (m22 > 0.0) {
            q[5] = detail::atan2(p1.dot(R0), p0.dot(R0)) - q[3];
          } else {
            q[5] = q[3] - detail::atan2(-p1.dot(R0), p1.dot(R1));
          }
          found |= 1u << slot;
          break;  // one solution: the flip is the same pose
        }
        if (flip == 0) {
          q[3] = detail::atan2(m12, m02);
          q[4] = detail::atan2(s5, m22);
          q[5] = detail::atan2(p2.dot(R.col(1)), -p2.dot(R.col(0)));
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
