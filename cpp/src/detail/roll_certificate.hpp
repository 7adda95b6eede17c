// Certificates that no roll of an off-axis camera goal has a solution within the joint limits
// (ClosedFormIk::solve, before its sampled rolls): each true answer is a proof, so the caller needs
// neither the samples nor the numeric solver. Derivation: docs/design.md, "Failed IK calls".
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sensorplan/opw_ik.hpp"

namespace sensorplan::detail {

// Every angle interval of a certificate is widened by this much (rad) for rounding.
constexpr double kAngleSlack = 1e-9;

// Whether some 2 pi shift of the angle interval [a, b] meets [lo, hi].
inline bool meets_modulo_turn(double a, double b, double lo, double hi) {
  constexpr double kTwoPi = 2.0 * M_PI;
  if (!(b - a < kTwoPi) || !(hi - lo < kTwoPi)) return true;
  // a + 2 pi k <= hi and b + 2 pi k >= lo for an integer k.
  return std::ceil((lo - b) / kTwoPi) <= std::floor((hi - a) / kTwoPi);
}

// OPW (opw_ik.hpp): joint 3 alone rules out every roll. The wrist centre, in the canonical frame, is
// base_goal * Rz(phi) * t for the roll phi (t: the wrist centre in the goal's frame), a circle; theta3
// is a monotone function of the distance s^2 from joint 2's axis to the wrist centre in the arm
// plane, s^2 = |w|^2 - b^2 + a1^2 -+ 2 a1 n (n^2 = w_x^2 + w_y^2 - b^2), and |w| has an exact range
// over the circle. So theta3 over every roll and both shoulders lies in two intervals (one per
// elbow) computed from that range; true when neither meets the joint's limits, shifted by 2 pi.
// The range is widened by `slack` (m) for what a numeric solver may accept near the goal, and the
// angles by 1e-9 rad for rounding. sign and offset: the chain's joint 3 is (theta3 - offset) * sign.
inline bool opw_elbow_excludes_every_roll(const OpwGeometry& g, const Eigen::Isometry3d& base_goal,
                                          const Eigen::Vector3d& t, double sign, double offset, double lo, double hi,
                                          double slack) {
  if (!(hi - lo < 2.0 * M_PI)) return false;
  // A rotation (the roll turns t on a circle only then).
  if (!((base_goal.linear().transpose() * base_goal.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-9))
    return false;
  // The circle: centre c, radius r, in the plane normal to u.
  const Eigen::Vector3d u = base_goal.linear().col(2);
  const Eigen::Vector3d c = base_goal * Eigen::Vector3d(0.0, 0.0, t.z());
  const double r = std::hypot(t.x(), t.y());
  const double across = (c - c.dot(u) * u).norm();
  // |w|^2 = |c|^2 + r^2 + 2 r (c . e(phi)) with e(phi) a unit vector of the plane: |c . e| <= across.
  const double base2 = c.squaredNorm() + r * r;
  const double w_min = std::sqrt(std::max(0.0, base2 - 2.0 * r * across)) - slack;
  const double w_max = std::sqrt(base2 + 2.0 * r * across) + slack;
  const double w_min2 = w_min > 0.0 ? w_min * w_min : 0.0, w_max2 = w_max * w_max;
  const double n_max = std::sqrt(std::max(0.0, w_max2 - g.b * g.b));
  const double s2_lo = std::max(0.0, w_min2 - g.b * g.b + g.a1 * g.a1 - 2.0 * std::abs(g.a1) * n_max);
  const double s2_hi = w_max2 - g.b * g.b + g.a1 * g.a1 + 2.0 * std::abs(g.a1) * n_max;
  // cos of the elbow angle, increasing in s^2 (opw_ik.cpp: OpwStages::shoulder).
  const double k2 = g.a2 * g.a2 + g.c3 * g.c3, k = std::sqrt(k2);
  const double cos_lo = (s2_lo - g.c2 * g.c2 - k2) / (2.0 * g.c2 * k);
  const double cos_hi = (s2_hi - g.c2 * g.c2 - k2) / (2.0 * g.c2 * k);
  if (!(std::isfinite(cos_lo) && std::isfinite(cos_hi))) return false;
  if (cos_lo > 1.0 || cos_hi < -1.0) return true;  // the elbow reaches at no roll: no branch at all
  // Elbow 0: phi_e = acos(cos) in [A, B]; elbow 1: -phi_e. theta3 = phi_e - atan2(a2, c3).
  const double A = std::acos(std::min(1.0, cos_hi)), B = std::acos(std::max(-1.0, cos_lo));
  const double delta = std::atan2(g.a2, g.c3);
  for (int elbow = 0; elbow < 2; ++elbow) {
    const double t_lo = (elbow == 0 ? A : -B) - delta, t_hi = (elbow == 0 ? B : -A) - delta;
    // The chain's joint: (theta3 - offset) * sign, an interval either way round.
    double q_lo = (t_lo - offset) * sign, q_hi = (t_hi - offset) * sign;
    if (q_lo > q_hi) std::swap(q_lo, q_hi);
    if (meets_modulo_turn(q_lo - kAngleSlack, q_hi + kAngleSlack, lo, hi)) return false;
  }
  return true;
}

}  // namespace sensorplan::detail

namespace sensorplan::detail {

// OPW: no branch is within the limits for any roll in [phi0 - h, phi0 + h]. Over the interval the
// wrist centre stays within R = r h (+ slack) of its place at phi0 (an arc of radius r), so each
// shoulder's theta1 and each (shoulder, elbow)'s theta3 and theta2 + theta3 lie within bounds of
// their values there (the azimuth moves by at most asin(R / rho), the arm-plane point by at most the
// moves of n and z, the elbow angle with s), and joint 4's axis p2 = Rz(theta1) Ry(theta2 + theta3) z
// within the sum of those moves; theta5 is the angle between p2 and the flange's z axis (which turns
// by at most h times its tilt from the roll axis), so it lies within their sum of its value there. A
// branch (shoulder, elbow, wrist flip) is out when joint 1, 3 or 5's range misses its limits, shifted
// by 2 pi. False when a bound is not available (the wrist centre near joint 1's axis or the
// shoulder, R too large).
struct OpwRollFrame {
  const OpwGeometry* g;
  Eigen::Isometry3d base_goal;
  Eigen::Vector3d t;       // wrist centre in the goal's frame (before the roll)
  Eigen::Vector3d tool_z;  // the flange's z axis in the goal's frame (before the roll)
  const double* sign;
  const double* offset;
  const double* lo;
  const double* hi;
  double slack;
};

// asin(x) for x in [0, 1): bounded above by x / sqrt(1 - x^2) (= tan(asin x)), +inf from 1.
inline double asin_bound(double x) { return x < 1.0 ? x / std::sqrt(1.0 - x * x) : INFINITY; }

// What opw_interval_excluded takes from the frame alone, the same for every interval of a goal:
// computed once a goal (opw_every_roll_excluded), by the very expressions the intervals used.
struct OpwRollConstants {
  explicit OpwRollConstants(const OpwRollFrame& f)
      : r(std::hypot(f.t.x(), f.t.y())),
        b(std::abs(f.g->b)),
        k2(f.g->a2 * f.g->a2 + f.g->c3 * f.g->c3),
        k(std::sqrt(k2)),
        delta(std::atan2(f.g->a2, f.g->c3)),
        tilt(std::hypot(f.tool_z.x(), f.tool_z.y())) {}
  double r;      // the wrist centre's distance from the roll axis
  double b;      // |b|
  double k2, k;  // a2^2 + c3^2 and its root
  double delta;  // atan2(a2, c3)
  double tilt;   // the flange z axis's component across the roll axis
};

inline bool opw_interval_excluded(const OpwRollFrame& f, const OpwRollConstants& fixed, double phi0, double h) {
  const OpwGeometry& g = *f.g;
  const auto joint_misses = [&](int j, double theta_lo, double theta_hi) {
    double q_lo = (theta_lo - f.offset[j]) * f.sign[j], q_hi = (theta_hi - f.offset[j]) * f.sign[j];
    if (q_lo > q_hi) std::swap(q_lo, q_hi);
    return !meets_modulo_turn(q_lo - kAngleSlack, q_hi + kAngleSlack, f.lo[j], f.hi[j]);
  };
  double s, c;
  ::sincos(phi0, &s, &c);
  const Eigen::Vector3d local(c * f.t.x() - s * f.t.y(), s * f.t.x() + c * f.t.y(), f.t.z());
  const Eigen::Vector3d w = f.base_goal * local;
  const double r = fixed.r;
  const double R = r * h + f.slack;
  const double rho = std::hypot(w.x(), w.y()), b = fixed.b;
  if (!(rho - R > b + 1e-6)) return false;
  const double rho_min = rho - R, rho_max = rho + R;
  const double n0 = std::sqrt(rho * rho - g.b * g.b);
  const double n_min = std::sqrt(rho_min * rho_min - g.b * g.b), n_max = std::sqrt(rho_max * rho_max - g.b * g.b);
  // theta1's move: the azimuth's, asin(R / rho), and asin(b / rho)'s over [rho_min, rho_max] (its
  // slope is largest at rho_min, and it falls more towards rho_min than towards rho_max).
  const double w1 = asin_bound(R / rho) + (b / rho_min - b / rho) / std::sqrt(1.0 - (b / rho_min) * (b / rho_min));
  const double dn = std::max(n0 - n_min, n_max - n0), D = std::hypot(dn, R);
  const double k2 = fixed.k2, k = fixed.k, delta = fixed.delta;
  // The flange's z axis at phi0 and how far it turns over the interval.
  const Eigen::Vector3d tz(c * f.tool_z.x() - s * f.tool_z.y(), s * f.tool_z.x() + c * f.tool_z.y(), f.tool_z.z());
  const Eigen::Vector3d z_flange = f.base_goal.linear() * tz;
  const double w_axis = 0.5 * M_PI * h * fixed.tilt;
  // g(phi) = phi - atan2(k sin phi, c2 + k cos phi), odd in phi: theta2 + theta3 = psi + g(phi_e) - delta.
  const auto g_of = [&](double phi, double cos_phi) {
    return phi - std::atan2(k * std::sqrt(std::max(0.0, 1.0 - cos_phi * cos_phi)), g.c2 + k * cos_phi);
  };
  for (int shoulder = 0; shoulder < 2; ++shoulder) {
    const double x = shoulder == 0 ? n0 : -n0;
    const double e1 = w.y() * x - w.x() * g.b, f1 = w.x() * x + w.y() * g.b;
    const double theta1 = std::atan2(e1, f1);
    if (joint_misses(0, theta1 - w1, theta1 + w1)) continue;
    const double dx = x - g.a1, dz = w.z();
    const double s0 = std::hypot(dx, dz);
    const double s_lo = std::max(0.0, s0 - D), s_hi = s0 + D;
    const double cos_lo = (s_lo * s_lo - g.c2 * g.c2 - k2) / (2.0 * g.c2 * k);
    const double cos_hi = (s_hi * s_hi - g.c2 * g.c2 - k2) / (2.0 * g.c2 * k);
    if (cos_lo > 1.0 || cos_hi < -1.0) continue;  // this shoulder's elbow reaches at no roll of the interval
    const double cA = std::min(1.0, cos_hi), cB = std::max(-1.0, cos_lo);
    const double A = std::acos(cA), B = std::acos(cB);
    const bool out3[2] = {joint_misses(2, A - delta, B - delta), joint_misses(2, -B - delta, -A - delta)};
    if (out3[0] && out3[1]) continue;
    if (!(D < s0)) return false;
    const double psi = std::atan2(dx, dz), w_psi = asin_bound(D / s0);
    // g's range over [A, B] (elbow 0; elbow 1's is its negative over [-B, -A]): its ends and where
    // c2 + k cos(phi) = 0, its only turning point in [0, pi].
    const double gA = g_of(A, cA), gB = g_of(B, cB);
    double g_lo = std::min(gA, gB), g_hi = std::max(gA, gB);
    if (g.c2 <= k && -g.c2 / k > cB && -g.c2 / k < cA) {
      const double turn = g_of(std::acos(-g.c2 / k), -g.c2 / k);
      g_lo = std::min(g_lo, turn);
      g_hi = std::max(g_hi, turn);
    }
    const double c1 = f1 / std::hypot(e1, f1), s1 = e1 / std::hypot(e1, f1);
    const double w5 = w1 + w_psi + 0.5 * (g_hi - g_lo) + w_axis;
    for (int elbow = 0; elbow < 2; ++elbow) {
      if (out3[elbow]) continue;
      const double g_mid = elbow == 0 ? 0.5 * (g_lo + g_hi) : -0.5 * (g_lo + g_hi);
      double s23, c23;
      ::sincos(psi + g_mid - delta, &s23, &c23);
      const Eigen::Vector3d p2(c1 * s23, s1 * s23, c23);
      const double angle = std::atan2(p2.cross(z_flange).norm(), p2.dot(z_flange));
      const double t5_lo = std::max(0.0, angle - w5), t5_hi = std::min(M_PI, angle + w5);
      if (!joint_misses(4, t5_lo, t5_hi) || !joint_misses(4, -t5_hi, -t5_lo)) return false;
    }
  }
  return true;
}

inline bool opw_interval_excluded(const OpwRollFrame& f, double phi0, double h) {
  return opw_interval_excluded(f, OpwRollConstants(f), phi0, h);
}

// Whether excluded(centre, half_width) holds on every part of the roll interval [phi0 - h, phi0 + h]:
// the interval itself, or else its four quarters (each [phi0 - h + h/2 k, phi0 - h + h/2 (k + 1)]),
// each refined the same way `depth` more times; false at the first part that cannot be ruled out.
// The quarters tile their interval exactly (tests/cpp/test_ik_fallback.cpp), so a true answer
// covers every roll of it.
template <typename Excluded>
bool span_excluded(double phi0, double h, int depth, const Excluded& excluded) {
  if (excluded(phi0, h)) return true;
  if (depth == 0) return false;
  for (int part = 0; part < 4; ++part) {
    if (!span_excluded(phi0 - h + 0.25 * h * (2 * part + 1), 0.25 * h, depth - 1, excluded)) return false;
  }
  return true;
}

// Every roll of [-h0, 2 pi - h0) ruled out, interval by interval: 16 of them, each split in four
// where the bound is too loose, and those once more (down to 1/256 of the circle).
template <typename Excluded>
bool every_roll_excluded(const Excluded& excluded) {
  constexpr int kIntervals = 16;
  constexpr double h = M_PI / kIntervals;  // half an interval
  for (int i = 0; i < kIntervals; ++i) {
    if (!span_excluded(2.0 * h * i, h, 2, excluded)) return false;
  }
  return true;
}

inline bool opw_every_roll_excluded(const OpwRollFrame& f) {
  const Eigen::Matrix3d& m = f.base_goal.linear();
  if (!((m.transpose() * m - Eigen::Matrix3d::Identity()).norm() < 1e-9)) return false;
  const OpwRollConstants fixed(f);
  return every_roll_excluded([&f, &fixed](double phi0, double h) { return opw_interval_excluded(f, fixed, phi0, h); });
}

}  // namespace sensorplan::detail
