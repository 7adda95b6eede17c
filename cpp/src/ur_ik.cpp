#include "sensorplan/ur_ik.hpp"

#include <algorithm>
#include <cmath>

#include "detail/trig.hpp"

namespace sensorplan {

namespace {

constexpr double kCosineSlack = 1e-9;     // see opw_ik.cpp
constexpr double kWristSingular = 1e-10;  // sin(theta5) below which joint 6's axis is joint 4's

// One standard DH row, Rz(theta) Tz(d) Tx(a) Rx(alpha), with cos/sin of theta and alpha given.
Eigen::Isometry3d dh_cs(double ct, double st, double d, double a, double ca, double sa) {
  Eigen::Isometry3d t;
  t.linear() << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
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

unsigned ur_solve(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                  std::array<Joints6, 8>& out, unsigned wanted, double* margin) {
  const Eigen::Vector3d p = flange.translation();
  const Eigen::Matrix3d& R = flange.linear();
  // Shoulder: frame 6's origin lies d4 along z1 = (sin theta1, -cos theta1, 0) from the base's origin.
  const double rho = std::sqrt(p.x() * p.x() + p.y() * p.y());
  if (!(rho > 0.0)) return 0u;  // on joint 1's axis, which a lateral offset d4 != 0 never reaches
  double ratio = g.d4 / rho;
  if (margin) *margin = 1.0 - std::abs(ratio);
  if (std::abs(ratio) > 1.0 + kCosineSlack) return 0u;
  double best_margin = -INFINITY;
  ratio = std::clamp(ratio, -1.0, 1.0);
  // theta1 = heading + lean or heading + pi - lean (heading = atan2(p_y, p_x), sin lean = ratio): its
  // cosine and sine from those of the two angles.
  const double ch = p.x() / rho, sh = p.y() / rho, cl = std::sqrt(std::max(0.0, 1.0 - ratio * ratio));
  const double a2a3 = 2.0 * g.a2 * g.a3, reach2 = g.a2 * g.a2 + g.a3 * g.a3;
  // Frame 4 from frame 3 is Tz(d4) Rx(pi/2): its inverse's translation, less frame 5's origin (d5
  // along z) in frame 4, is where T13's origin lies seen from frame 4 (below).
  const Eigen::Vector3d p34_inv = dh_cs(1.0, 0.0, g.d4, 0.0, 0.0, 1.0).inverse(Eigen::Isometry).translation();
  const Eigen::Vector3d to_origin = p34_inv - Eigen::Vector3d(0.0, 0.0, g.d5);
  unsigned found = 0;
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    if (!(wanted & (0xfu << (4 * shoulder)))) continue;
    const double cosl = shoulder == 0 ? cl : -cl;
    const double c1 = ch * cosl - sh * ratio, s1 = sh * cosl + ch * ratio;
    const double theta1 = detail::atan2(s1, c1);
    const Eigen::Vector3d z1(s1, -c1, 0.0);
    // Wrist: cos theta5 = z6 . z1; z1 in frame 6 is (s5 c6, -s5 s6, c5).
    const Eigen::Vector3d u = R.transpose() * z1;
    const double c5 = std::clamp(u.z(), -1.0, 1.0);
    const double sin_t5 = std::sqrt(std::max(0.0, (1.0 - c5) * (1.0 + c5))), t5 = detail::atan2(sin_t5, c5);
    // T1F = T01^-1 flange, T01 = dh(theta1, 0, 0, alpha = pi/2): rows 0 and 1 of its rotation and
    // translation are all the planar 3R below needs (T01's columns are (c1, s1, 0), (0, 0, 1), ...).
    const Eigen::RowVector3d f0 = c1 * R.row(0) + s1 * R.row(1), f1 = R.row(2);
    const double fx = c1 * p.x() + s1 * p.y(), fy = p.z();
    for (int flip = 0; flip < 2; ++flip) {
      const int slot = 4 * shoulder + 2 * flip;
      if (!(wanted & (3u << slot))) continue;
      const double theta5 = flip == 0 ? t5 : -t5;
      const double s5 = flip == 0 ? sin_t5 : -sin_t5;
      double theta6, c6, s6;
      if (std::abs(s5) < kWristSingular) {
        theta6 = seed[5];
        detail::sincos(theta6, s6, c6);
      } else {
        // (c6, s6) = (u_x, -u_y) / s5.
        const double e = flip == 0 ? -u.y() : u.y(), f = flip == 0 ? u.x() : -u.x();
        theta6 = detail::atan2(e, f);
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
      const Eigen::Vector3d o = R46.transpose() * to_origin, ex = R46.row(0).transpose();
      const double x = f0.dot(o) + fx, y = f1.dot(o) + fy;
      double c3 = (x * x + y * y - reach2) / a2a3;
      best_margin = std::max(best_margin, 1.0 - std::abs(c3));
      if (std::abs(c3) > 1.0 + kCosineSlack) continue;
      c3 = std::clamp(c3, -1.0, 1.0);
      const double sin_t3 = std::sqrt(std::max(0.0, (1.0 - c3) * (1.0 + c3))), t3 = detail::atan2(sin_t3, c3);
      const double sum = detail::atan2(f1.dot(ex), f0.dot(ex));
      for (int elbow = 0; elbow < 2; ++elbow) {
        const double theta3 = elbow == 0 ? t3 : -t3, s3 = elbow == 0 ? sin_t3 : -sin_t3;
        // theta2 = atan2(y, x) - atan2(a3 sin theta3, a2 + a3 cos theta3), as one atan2.
        const double X = g.a2 + g.a3 * c3, Y = g.a3 * s3;
        const double theta2 = detail::atan2(y * X - x * Y, x * X + y * Y);
        out[slot + elbow] = {theta1, theta2, theta3, sum - theta2 - theta3, theta5, theta6};
        found |= 1u << (slot + elbow);
      }
    }
  }
  if (margin && best_margin > -INFINITY) *margin = best_margin;
  return found;
}

}  // namespace sensorplan
