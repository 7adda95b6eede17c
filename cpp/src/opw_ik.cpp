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

// The flange's orientation, Rz(theta1) Ry(theta2 + theta3) Rz(theta4) Ry(theta5) Rz(theta6), from
// Rz(theta1) and the cosine and sine of theta2 + theta3: opw_fk's and opw_fk_rotation's one expression.
Eigen::Matrix3d flange_rotation(const Eigen::Matrix3d& r1, double c23, double s23, const Joints6& t) {
  return r1 * rot_y(c23, s23) * rot_z(t[3]) * rot_y(t[4]) * rot_z(t[5]);
}

}  // namespace

Eigen::Matrix3d opw_fk_rotation(const Joints6& t) {
  double c23, s23;
  detail::sincos(t[1] + t[2], s23, c23);
  return flange_rotation(rot_z(t[0]), c23, s23, t);
}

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
  f.linear() = flange_rotation(r1, c23, s23, t);
  return f;
}

OpwStages::OpwStages(const OpwGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                     std::array<Joints6, 8>& out, bool joint6)
    : g_(g), flange_(flange), seed_(seed), out_(out), joint6_(joint6) {
  const Eigen::Vector3d w = flange.translation();
  // Shoulder: Rz(theta1) (x, b) = (w_x, w_y), x = +-sqrt(rho^2 - b^2).
  n2_ = w.x() * w.x() + w.y() * w.y() - g.b * g.b;
  reachable_ = !(n2_ < -kCosineSlack * (g.b * g.b + 1e-12));
  if (!reachable_) return;
  n_ = std::sqrt(std::max(0.0, n2_));
  // Elbow: the forearm is k long at psi3 from its own axis (cos psi3 = c3 / k, sin psi3 = a2 / k).
  k2_ = g.a2 * g.a2 + g.c3 * g.c3;
  k_ = std::sqrt(k2_);
}

bool OpwStages::shoulder(int shoulder) {
  if (shoulder_state_[shoulder] >= 0) return shoulder_state_[shoulder] == 1;
  const Eigen::Vector3d w = flange_.translation();
  const double x = shoulder == 0 ? n_ : -n_;
  // theta1 = atan2(w_y, w_x) - atan2(b, x); its cosine and sine without trigonometry.
  const double e1 = w.y() * x - w.x() * g_.b, f1 = w.x() * x + w.y() * g_.b;
  const double r1 = std::sqrt(e1 * e1 + f1 * f1);
  c1_[shoulder] = r1 > 0.0 ? f1 / r1 : 1.0;
  s1_[shoulder] = r1 > 0.0 ? e1 / r1 : 0.0;
  const double dx = x - g_.a1, dz = w.z();
  const double s2 = dx * dx + dz * dz;
  const double cos_phi = (s2 - g_.c2 * g_.c2 - k2_) / (2.0 * g_.c2 * k_);
  elbow_margin_[shoulder] = 1.0 - std::abs(cos_phi);
  dx_[shoulder] = dx;
  if (std::abs(cos_phi) > 1.0 + kCosineSlack) {
    shoulder_state_[shoulder] = 0;
    return false;
  }
  const double theta1 = detail::atan2(e1, f1);
  cos_phi_[shoulder] = std::clamp(cos_phi, -1.0, 1.0);
  sin_phi0_[shoulder] = std::sqrt(std::max(0.0, 1.0 - cos_phi_[shoulder] * cos_phi_[shoulder]));
  for (int slot = 4 * shoulder; slot < 4 * shoulder + 4; ++slot) out_[slot][0] = theta1;
  shoulder_state_[shoulder] = 1;
  return true;
}

void OpwStages::elbow(int shoulder, int elbow) {
  const int pair = 2 * shoulder + elbow;
  if (elbow_done_[pair]) return;
  elbow_done_[pair] = true;
  const double dx = dx_[shoulder], dz = flange_.translation().z(), cos_phi = cos_phi_[shoulder];
  const double sin_phi = elbow == 0 ? sin_phi0_[shoulder] : -sin_phi0_[shoulder];
  // theta2 = atan2(dx, dz) - atan2(k sin phi, c2 + k cos phi), theta3 = phi - psi3.
  const double X = g_.c2 + k_ * cos_phi, Y = k_ * sin_phi;
  const double e2 = dx * X - dz * Y, f2 = dz * X + dx * Y;
  const double e3 = g_.c3 * sin_phi - g_.a2 * cos_phi, f3 = g_.c3 * cos_phi + g_.a2 * sin_phi;  // k (sin, cos)
  const double theta2 = detail::atan2(e2, f2), theta3 = detail::atan2(e3, f3);
  // cos and sin of theta2 + theta3.
  const double r23 = std::sqrt(e2 * e2 + f2 * f2) * k_;
  double c23 = 1.0, s23 = 0.0;
  if (r23 > 0.0) {
    c23 = (f2 * f3 - e2 * e3) / r23;
    s23 = (e2 * f3 + f2 * e3) / r23;
  } else {
    detail::sincos(theta2 + theta3, s23, c23);
  }
  c23_[pair] = c23;
  s23_[pair] = s23;
  const int slot = 2 * pair;
  out_[slot][1] = out_[slot + 1][1] = theta2;
  out_[slot][2] = out_[slot + 1][2] = theta3;
}

unsigned OpwStages::wrist(int shoulder, int elbow) {
  const int pair = 2 * shoulder + elbow, slot = 2 * pair;
  if (wrist_mask_[pair] >= 0) return static_cast<unsigned>(wrist_mask_[pair]) << slot;
  const Eigen::Matrix3d& R = flange_.linear();
  const double c1 = c1_[shoulder], s1 = s1_[shoulder], c23 = c23_[pair], s23 = s23_[pair];
  // Wrist: M = (Rz(theta1) Ry(theta2 + theta3))^T R = Rz(theta4) Ry(theta5) Rz(theta6), ZYZ Euler
  // angles; the columns of Rz Ry are p0, p1, p2, and M(i, j) = p_i . R_j.
  const Eigen::Vector3d p0(c1 * c23, s1 * c23, -s23), p1(-s1, c1, 0.0), p2(c1 * s23, s1 * s23, c23);
  const Eigen::Vector3d R2 = R.col(2);
  const double m02 = p0.dot(R2), m12 = p1.dot(R2), m22 = p2.dot(R2);
  const double s5 = std::sqrt(m02 * m02 + m12 * m12);
  Joints6& q = out_[slot];
  if (s5 < kWristSingular) {
    // theta5 ~ 0: Rz(theta4 + theta6); theta5 ~ pi: Rz(theta4 - theta6) Ry(pi). Joint 4 stays put.
    const Eigen::Vector3d R0 = R.col(0), R1 = R.col(1);
    q[3] = seed_[3];
    q[4] = detail::atan2(s5, m22);
    if (!joint6_) {
      q[5] = 0.0;
    } else if (m22 > 0.0) {
      q[5] = detail::atan2(p1.dot(R0), p0.dot(R0)) - q[3];
    } else {
      q[5] = q[3] - detail::atan2(-p1.dot(R0), p1.dot(R1));
    }
    wrist_mask_[pair] = 1;
    return 1u << slot;  // one solution: the flip is the same pose
  }
  q[3] = detail::atan2(m12, m02);
  q[4] = detail::atan2(s5, m22);
  q[5] = joint6_ ? detail::atan2(p2.dot(R.col(1)), -p2.dot(R.col(0))) : 0.0;
  // The flipped wrist: Rz(t4 + pi) Ry(-t5) Rz(t6 + pi) is the same rotation.
  Joints6& f = out_[slot + 1];
  f[3] = q[3] > 0.0 ? q[3] - M_PI : q[3] + M_PI;
  f[4] = -q[4];
  f[5] = q[5] > 0.0 ? q[5] - M_PI : q[5] + M_PI;
  wrist_mask_[pair] = 3;
  return 3u << slot;
}

unsigned opw_solve(const OpwGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                   std::array<Joints6, 8>& out, unsigned wanted, double* margin) {
  OpwStages stages(g, flange, seed, out);
  if (margin) *margin = std::min(0.0, stages.shoulder_margin());
  if (!stages.reachable()) return 0u;
  unsigned found = 0;
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    if (!(wanted & (0xfu << (4 * shoulder)))) continue;
    const bool ok = stages.shoulder(shoulder);
    if (margin) *margin = std::max(shoulder == 0 ? -INFINITY : *margin, stages.elbow_margin(shoulder));
    if (!ok) continue;
    for (int elbow = 0; elbow < 2; ++elbow) {
      const int slot = 4 * shoulder + 2 * elbow;
      if (!(wanted & (3u << slot))) continue;
      stages.elbow(shoulder, elbow);
      found |= stages.wrist(shoulder, elbow);
    }
  }
  return found;
}

}  // namespace sensorplan
