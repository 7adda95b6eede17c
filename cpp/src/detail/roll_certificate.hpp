// Certificates that no roll of an off-axis camera goal has a solution within the joint limits
// (ClosedFormIk::solve, before its sampled rolls): each true answer is a proof, so the caller needs
// neither the samples nor the numeric solver. Derivation: docs/design.md, "Failed IK calls".
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "sensorplan/opw_ik.hpp"

namespace sensorplan::detail {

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
  constexpr double kAngleSlack = 1e-9;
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
