#include "sensorplan/ur_ik.hpp"

#include <algorithm>
#include <cmath>

#include "detail/trig.hpp"

namespace sensorplan {

namespace {

constexpr double kCosineSlack = 1e-9;     // see opw_ik.cpp
constexpr double kWristSingular = 1e-10;  // sin(theta5) below which joint 6's axis is joint 4's

// The rotation of one standard DH row, Rz(theta) Rx(alpha), with cos/sin of theta and alpha given.
Eigen::Matrix3d dh_rotation(double ct, double st, double ca, double sa) {
  Eigen::Matrix3d r;
  r << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
  return r;
}
Eigen::Matrix3d dh_rotation(double theta, double ca, double sa) {
  double st, ct;
  detail::sincos(theta, st, ct);
  return dh_rotation(ct, st, ca, sa);
}
// One standard DH row, Rz(theta) Tz(d) Tx(a) Rx(alpha), with cos/sin of theta and alpha given.
Eigen::Isometry3d dh_cs(double ct, double st, double d, double a, double ca, double sa) {
  Eigen::Isometry3d t;
  t.linear() = dh_rotation(ct, st, ca, sa);
  t.translation() << a * ct, a * st, d;
  t.makeAffine();
  return t;
}
Eigen::Isometry3d dh(double theta, double d, double a, double ca, double sa) {
  double st, ct;
  detail::sincos(theta, st, ct);
  return dh_cs(ct, st, d, a, ca, sa);
}

}  // namespace

Eigen::Isometry3d ur_fk(const UrGeometry& g, const Joints6& t) {
  return dh(t[0], 0.0, 0.0, 0.0, 1.0) * dh(t[1], 0.0, g.a2, 1.0, 0.0) * dh(t[2], 0.0, g.a3, 1.0, 0.0) *
         dh(t[3], g.d4, 0.0, 0.0, 1.0) * dh(t[4], g.d5, 0.0, 0.0, -1.0) * dh(t[5], 0.0, 0.0, 1.0, 0.0);
}

Eigen::Matrix3d ur_fk_rotation(const Joints6& t) {
  // The rotation of a product of rigid transforms is the product of their rotations, in the same order
  // and by the same 3x3 product: ur_fk's bits.
  return dh_rotation(t[0], 0.0, 1.0) * dh_rotation(t[1], 1.0, 0.0) * dh_rotation(t[2], 1.0, 0.0) *
         dh_rotation(t[3], 0.0, 1.0) * dh_rotation(t[4], 0.0, -1.0) * dh_rotation(t[5], 1.0, 0.0);
}

UrStages::UrStages(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                   std::array<Joints6, 8>& out, bool joint6)
    : g_(g), flange_(flange), seed_(seed), out_(out), joint6_(joint6) {
  const Eigen::Vector3d p = flange.translation();
  // Shoulder: frame 6's origin lies d4 along z1 = (sin theta1, -cos theta1, 0) from the base's origin.
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  if (!(rho > 0.0)) return;  // on joint 1's axis, which a lateral offset d4 != 0 never reaches
  double ratio = g.d4 / rho;
  shoulder_margin_ = 1.0 - std::abs(ratio);
  has_shoulder_margin_ = true;
  if (std::abs(ratio) > 1.0 + kCosineSlack) return;
  reachable_ = true;
  ratio_ = ratio = std::clamp(ratio, -1.0, 1.0);
  // theta1 = heading + lean or heading + pi - lean (heading = atan2(p_y, p_x), sin lean = ratio): its
  // cosine and sine from those of the two angles.
  ch_ = p.x() / rho;
  sh_ = p.y() / rho;
  cl_ = std::sqrt(std::max(0.0, 1.0 - ratio * ratio));
  a2a3_ = 2.0 * g.a2 * g.a3;
  reach2_ = g.a2 * g.a2 + g.a3 * g.a3;
  // Frame 4 from frame 3 is Tz(d4) Rx(pi/2): its inverse's translation, less frame 5's origin (d5
  // along z) in frame 4, is where T13's origin lies seen from frame 4 (below).
  const Eigen::Vector3d p34_inv = dh_cs(1.0, 0.0, g.d4, 0.0, 0.0, 1.0).inverse(Eigen::Isometry).translation();
  to_origin_ = p34_inv - Eigen::Vector3d(0.0, 0.0, g.d5);
}

void UrStages::shoulder(int shoulder) {
  if (shoulder_done_[shoulder]) return;
  shoulder_done_[shoulder] = true;
  const Eigen::Vector3d p = flange_.translation();
  const Eigen::Matrix3d& R = flange_.linear();
  const double cosl = shoulder == 0 ? cl_ : -cl_;
  const double c1 = ch_ * cosl - sh_ * ratio_, s1 = sh_ * cosl + ch_ * ratio_;
  const double theta1 = detail::atan2(s1, c1);
  const Eigen::Vector3d z1(s1, -c1, 0.0);
  // Wrist: cos theta5 = z6 . z1; z1 in frame 6 is (s5 c6, -s5 s6, c5).
  const Eigen::Vector3d u = R.transpose() * z1;
  const double c5 = std::clamp(u.z(), -1.0, 1.0);
  const double sin_t5 = std::sqrt(std::max(0.0, (1.0 - c5) * (1.0 + c5)));  // theta5 in wrist()
  // T1F = T01^-1 flange, T01 = dh(theta1, 0, 0, alpha = pi/2): rows 0 and 1 of its rotation and
  // translation are all the planar 3R below needs (T01's columns are (c1, s1, 0), (0, 0, 1), ...).
  u_[shoulder] = u;
  c5_[shoulder] = c5;
  sin_t5_[shoulder] = sin_t5;
  f0_[shoulder] = c1 * R.row(0) + s1 * R.row(1);
  f1_[shoulder] = R.row(2);
  fx_[shoulder] = c1 * p.x() + s1 * p.y();
  fy_[shoulder] = p.z();
  for (int slot = 4 * shoulder; slot < 4 * shoulder + 4; ++slot) out_[slot][0] = theta1;
}

bool UrStages::wrist(int shoulder, int flip) {
  const int pair = 2 * shoulder + flip;
  if (wrist_state_[pair] >= 0) return wrist_state_[pair] == 1;
  const Eigen::Vector3d& u = u_[shoulder];
  const double c5 = c5_[shoulder];
  if (!t5_done_[shoulder]) {
    t5_[shoulder] = detail::atan2(sin_t5_[shoulder], c5);
    t5_done_[shoulder] = true;
  }
  const double theta5 = flip == 0 ? t5_[shoulder] : -t5_[shoulder];
  const double s5 = flip == 0 ? sin_t5_[shoulder] : -sin_t5_[shoulder];
  double theta6, c6, s6;
  if (std::abs(s5) < kWristSingular) {
    theta6 = seed_[5];
    detail::sincos(theta6, s6, c6);
  } else {
    // (c6, s6) = (u_x, -u_y) / s5.
    const double e = flip == 0 ? -u.y() : u.y(), f = flip == 0 ? u.x() : -u.x();
    theta6 = joint6_ ? detail::atan2(e, f) : 0.0;
    const double r = std::sqrt(e * e + f * f);
    c6 = f / r;
    s6 = e / r;
  }
  // The planar 3R of joints 2-4: Rz(theta2) Tx(a2) Rz(theta3) Tx(a3) Rz(theta4).
  // T13 = T1F T46^-1 T34^-1 with T46 = dh(theta5, d5, 0, -pi/2) Rz(theta6) = [R46, (0, 0, d5)]:
  // its origin is T1F R46^T (p34_inv - (0, 0, d5)), its x axis T1F R46^T e_x = T1F (row 0 of R46).
  Eigen::Matrix3d R5;
  R5 << c5, 0.0, -s5, s5, 0.0, c5, 0.0, -1.0, 0.0;
  Eigen::Matrix3d R6;
  R6 << c6, -s6, 0.0, s6, c6, 0.0, 0.0, 0.0, 1.0;
  const Eigen::Matrix3d R46 = R5 * R6;
  const Eigen::Vector3d o = R46.transpose() * to_origin_, ex = R46.row(0).transpose();
  const Eigen::RowVector3d &f0 = f0_[shoulder], &f1 = f1_[shoulder];
  const double x = f0.dot(o) + fx_[shoulder], y = f1.dot(o) + fy_[shoulder];
  double c3 = (x * x + y * y - reach2_) / a2a3_;
  wrist_margin_[pair] = 1.0 - std::abs(c3);
  if (std::abs(c3) > 1.0 + kCosineSlack) {
    wrist_state_[pair] = 0;
    return false;
  }
  c3 = std::clamp(c3, -1.0, 1.0);
  // (theta3 and theta2 + theta3 + theta4 from these in elbow(), when asked for.)
  x_[pair] = x;
  y_[pair] = y;
  c3_[pair] = c3;
  sin_t3_[pair] = std::sqrt(std::max(0.0, (1.0 - c3) * (1.0 + c3)));
  sum_y_[pair] = f1.dot(ex);
  sum_x_[pair] = f0.dot(ex);
  const int slot = 2 * pair;
  out_[slot][4] = out_[slot + 1][4] = theta5;
  out_[slot][5] = out_[slot + 1][5] = theta6;
  wrist_state_[pair] = 1;
  return true;
}

unsigned UrStages::elbow(int shoulder, int flip, unsigned elbows) {
  const int pair = 2 * shoulder + flip, slot = 2 * pair;
  const unsigned todo = elbows & 3u & ~elbows_done_[pair];
  if (todo == 0) return elbows_done_[pair] << slot;
  const double x = x_[pair], y = y_[pair], c3 = c3_[pair], sin_t3 = sin_t3_[pair];
  if (elbows_done_[pair] == 0) {
    t3_[pair] = detail::atan2(sin_t3, c3);
    sum_[pair] = detail::atan2(sum_y_[pair], sum_x_[pair]);
  }
  const double t3 = t3_[pair], sum = sum_[pair];
  for (int elbow = 0; elbow < 2; ++elbow) {
    if (!(todo & (1u << elbow))) continue;  // theta2's atan2 only for the elbows asked for
    const double theta3 = elbow == 0 ? t3 : -t3, s3 = elbow == 0 ? sin_t3 : -sin_t3;
    // theta2 = atan2(y, x) - atan2(a3 sin theta3, a2 + a3 cos theta3), as one atan2.
    const double X = g_.a2 + g_.a3 * c3, Y = g_.a3 * s3;
    const double theta2 = detail::atan2(y * X - x * Y, x * X + y * Y);
    Joints6& q = out_[slot + elbow];
    q[1] = theta2;
    q[2] = theta3;
    q[3] = sum - theta2 - theta3;
  }
  elbows_done_[pair] |= todo;
  return elbows_done_[pair] << slot;
}

unsigned ur_solve(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                  std::array<Joints6, 8>& out, unsigned wanted, double* margin) {
  UrStages stages(g, flange, seed, out);
  if (margin && stages.has_shoulder_margin()) *margin = stages.shoulder_margin();
  if (!stages.reachable()) return 0u;
  double best_margin = -INFINITY;
  unsigned found = 0;
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    if (!(wanted & (0xfu << (4 * shoulder)))) continue;
    stages.shoulder(shoulder);
    for (int flip = 0; flip < 2; ++flip) {
      const int slot = 4 * shoulder + 2 * flip;
      if (!(wanted & (3u << slot))) continue;
      const bool ok = stages.wrist(shoulder, flip);
      best_margin = std::max(best_margin, stages.wrist_margin(shoulder, flip));
      if (ok) found |= stages.elbow(shoulder, flip, (wanted >> slot) & 3u);
    }
  }
  if (margin && best_margin > -INFINITY) *margin = best_margin;
  return found;
}

}  // namespace sensorplan
