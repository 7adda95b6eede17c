#include "sensorplan/closed_form_ik.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>

#include "detail/kdl_eigen.hpp"
#include "detail/roll_certificate.hpp"
#include "detail/trig.hpp"

namespace sensorplan {

namespace {

using detail::to_eigen;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;
using Vector6 = ClosedFormIk::Vector6;

constexpr double kFitTolerance = 1e-9;  // FK agreement (m, rad) for a family to be accepted
constexpr double kTwoPi = 2.0 * M_PI;
constexpr double kInf = std::numeric_limits<double>::infinity();
// The roll search gives up without the numeric solver when the best sample misses the reachable set
// by more than this, in the solution's cosines (1 - |cos|).
constexpr double kGrazingMargin = 0.02;

struct ChainAxes {
  std::array<Vector3d, 6> axis, point;  // base frame, q = 0
  Isometry3d tip = Isometry3d::Identity();
};

bool rotational(const KDL::Joint& j) {
  const auto t = j.getType();
  return t == KDL::Joint::RotAxis || t == KDL::Joint::RotX || t == KDL::Joint::RotY || t == KDL::Joint::RotZ;
}

std::optional<ChainAxes> axes_of(const KDL::Chain& chain) {
  ChainAxes c;
  int k = 0;
  KDL::Frame T = KDL::Frame::Identity();
  for (const auto& seg : chain.segments) {
    const KDL::Joint& j = seg.getJoint();
    if (j.getType() != KDL::Joint::None) {
      if (!rotational(j) || k >= 6) return std::nullopt;
      const KDL::Vector a = T.M * j.JointAxis(), o = T * j.JointOrigin();
      c.axis[k] = Vector3d(a.x(), a.y(), a.z()).normalized();
      c.point[k] = Vector3d(o.x(), o.y(), o.z());
      ++k;
    }
    T = T * seg.pose(0.0);
  }
  if (k != 6) return std::nullopt;
  c.tip = to_eigen(T);
  return c;
}

Isometry3d chain_fk(const KDL::Chain& chain, const Joints6& q) {
  KDL::Frame T = KDL::Frame::Identity();
  int k = 0;
  for (const auto& seg : chain.segments) T = T * seg.pose(seg.getJoint().getType() != KDL::Joint::None ? q[k++] : 0.0);
  return to_eigen(T);
}

// The points of two lines nearest each other (their midpoint) and their distance; nullopt if parallel.
std::optional<std::pair<Vector3d, double>> meet(const Vector3d& p1, const Vector3d& d1, const Vector3d& p2,
                                                const Vector3d& d2, double* s_out = nullptr) {
  const Vector3d w = p1 - p2;
  const double b = d1.dot(d2), d = d1.dot(w), e = d2.dot(w);
  const double denom = 1.0 - b * b;
  if (denom < 1e-12) return std::nullopt;
  const double s = (b * e - d) / denom, t = (e - b * d) / denom;
  const Vector3d a = p1 + s * d1, c = p2 + t * d2;
  if (s_out) *s_out = s;
  return std::make_pair(0.5 * (a + c), (a - c).norm());
}

double angle_about(const Vector3d& from, const Vector3d& to, const Vector3d& axis) {
  return std::atan2(axis.dot(from.cross(to)), from.dot(to));
}

Isometry3d frame(const Vector3d& x, const Vector3d& z, const Vector3d& origin) {
  Isometry3d f = Isometry3d::Identity();
  f.linear().col(0) = x;
  f.linear().col(1) = z.cross(x);
  f.linear().col(2) = z;
  f.translation() = origin;
  return f;
}

Matrix3d rot_y(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d m;
  m << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
  return m;
}
Matrix3d rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Matrix3d m;
  m << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
  return m;
}

bool parallel(const Vector3d& a, const Vector3d& b) { return a.cross(b).norm() < 1e-6; }
bool perpendicular(const Vector3d& a, const Vector3d& b) { return std::abs(a.dot(b)) < 1e-6; }

// std::round and std::ceil without a library call (x86-64 before SSE4.1 has no rounding
// instruction): through a conversion to integer, for |x| < 1e15; the library beyond.
inline double round_half_away(double x) {
  if (!(std::abs(x) < 1e15)) return std::round(x);
  return static_cast<double>(static_cast<long long>(x >= 0.0 ? x + 0.5 : x - 0.5));
}
inline double ceil_of(double x) {
  if (!(std::abs(x) < 1e15)) return std::ceil(x);
  const double t = static_cast<double>(static_cast<long long>(x));  // towards zero
  return t < x ? t + 1.0 : t;
}

// Wraps a revolute angle by 2 pi into [lo, hi], nearest to `near` (ik.cpp's rule, without its guards
// for absurd limits: those robots keep the numeric solver, see detect).
bool wrap_near(double& q, double lo, double hi, double near) {
  // Already inside and within half a turn of `near`: q is the nearest candidate (the rule below
  // gives q itself), the common case.
  if (q >= lo && q <= hi && std::abs(q - near) < M_PI) return true;
  constexpr double kTurns = 1.0 / kTwoPi;
  double c = q + kTwoPi * round_half_away((near - q) * kTurns);  // the candidate nearest `near`
  if (c > hi) c -= kTwoPi * ceil_of((c - hi) * kTurns - 1e-15);
  if (c < lo) c += kTwoPi * ceil_of((lo - c) * kTurns - 1e-15);
  if (c < lo - 1e-12 || c > hi + 1e-12) return false;
  // c is inside; the neighbour one period away on the seed's side may be nearer.
  const double other = c + (near > c ? kTwoPi : -kTwoPi);
  if (other >= lo - 1e-12 && other <= hi + 1e-12 && std::abs(other - near) < std::abs(c - near)) c = other;
  q = std::clamp(c, lo, hi);
  return true;
}

// The angle difference a - b wrapped into [-pi, pi] (std::remainder only beyond one and a half turns).
inline double angle_step(double a, double b) {
  double d = a - b;
  if (d > M_PI) {
    d -= kTwoPi;
    if (d > M_PI) d = std::remainder(d, kTwoPi);
  } else if (d < -M_PI) {
    d += kTwoPi;
    if (d < -M_PI) d = std::remainder(d, kTwoPi);
  }
  return d;
}

// Each family's stages as one tree of three binary levels (slot = 4 a + 2 b + c): the joints each
// level reveals (bit j for joint j), and the calls that compute them.
template <class Stages>
struct StageTree;
template <>
struct StageTree<OpwStages> {  // shoulder (theta1), elbow (theta2, theta3), wrist (theta4-6)
  static constexpr unsigned kJoints[3] = {0x1u, 0x6u, 0x38u};
  static bool level1(OpwStages& s, int a) { return s.shoulder(a); }
  static bool level2(OpwStages& s, int a, int b) {
    s.elbow(a, b);
    return true;
  }
  static unsigned level3(OpwStages& s, int a, int b) { return s.wrist(a, b); }
};
template <>
struct StageTree<UrStages> {  // shoulder (theta1), wrist (theta5, theta6), elbow (theta2-4)
  static constexpr unsigned kJoints[3] = {0x1u, 0x30u, 0xeu};
  static bool level1(UrStages& s, int a) {
    s.shoulder(a);
    return true;
  }
  static bool level2(UrStages& s, int a, int b) { return s.wrist(a, b); }
  static unsigned level3(UrStages& s, int a, int b) { return s.elbow(a, b); }
};

// Branch and bound over the tree: visits the leaves whose key may be below bound(), the most
// promising first, and hands each to leaf(slot). cost(slot, j) is joint j's share of slot's key (a
// lower bound's term: the key is at least the sum over any of its joints; +inf rejects the slot).
// A subtree is cut when its partial sum exceeds bound() by more than rounding (1e-12 relative), so
// no leaf whose key is at or below bound() is missed.
template <class Stages, class Cost, class Bound, class Leaf>
void branch_and_bound(Stages& stages, Cost&& cost, Bound&& bound, Leaf&& leaf) {
  using Tree = StageTree<Stages>;
  const auto partial = [&](int slot, unsigned joints, double p) {
    for (int j = 0; j < 6; ++j) {
      if (joints & (1u << j)) p += cost(slot, j);
    }
    return p;
  };
  const auto cut = [&](double p) { return !(p < INFINITY) || p > bound() * (1.0 + 1e-12); };
  double p1[2];
  for (int a = 0; a < 2; ++a) p1[a] = Tree::level1(stages, a) ? partial(4 * a, Tree::kJoints[0], 0.0) : INFINITY;
  const int first_a = p1[1] < p1[0] ? 1 : 0;
  for (int ia = 0; ia < 2; ++ia) {
    const int a = ia == 0 ? first_a : 1 - first_a;
    if (cut(p1[a])) continue;
    double p2[2];
    for (int b = 0; b < 2; ++b) {
      p2[b] = Tree::level2(stages, a, b) ? partial(4 * a + 2 * b, Tree::kJoints[1], p1[a]) : INFINITY;
    }
    const int first_b = p2[1] < p2[0] ? 1 : 0;
    for (int ib = 0; ib < 2; ++ib) {
      const int b = ib == 0 ? first_b : 1 - first_b;
      if (cut(p2[b])) continue;
      const unsigned mask = Tree::level3(stages, a, b);
      for (int c = 0; c < 2; ++c) {
        const int slot = 4 * a + 2 * b + c;
        if ((mask & (1u << slot)) && !cut(partial(slot, Tree::kJoints[2], p2[b]))) leaf(slot);
      }
    }
  }
}

// opw_solve's and ur_solve's margin for the pose (computing the stages it takes).
double roll_margin(OpwStages& stages) {
  if (!stages.reachable()) return std::min(0.0, stages.shoulder_margin());
  double m = -INFINITY;
  for (int a = 0; a < 2; ++a) {
    stages.shoulder(a);
    m = std::max(m, stages.elbow_margin(a));
  }
  return m;
}
double roll_margin(UrStages& stages) {
  double m = stages.has_shoulder_margin() ? stages.shoulder_margin() : -INFINITY;
  if (!stages.reachable()) return m;
  double best = -INFINITY;
  for (int a = 0; a < 2; ++a) {
    stages.shoulder(a);
    for (int b = 0; b < 2; ++b) {
      stages.wrist(a, b);
      best = std::max(best, stages.wrist_margin(a, b));
    }
  }
  return best > -INFINITY ? best : m;
}

// Whether any branch is valid (the full solve's mask is not 0): the last level always gives at
// least one slot (OPW's wrist, UR's elbows), so the first two decide.
template <class Stages>
bool any_branch(Stages& stages) {
  using Tree = StageTree<Stages>;
  for (int a = 0; a < 2; ++a) {
    if (!Tree::level1(stages, a)) continue;
    for (int b = 0; b < 2; ++b) {
      if (Tree::level2(stages, a, b)) return true;
    }
  }
  return false;
}

}  // namespace

std::shared_ptr<const ClosedFormIk> ClosedFormIk::detect(const KDL::Chain& chain) {
  const auto axes = axes_of(chain);
  if (!axes) return nullptr;
  const auto& A = axes->axis;
  const auto& P = axes->point;
  std::vector<ClosedFormIk> fits;

  // OPW: 1 _|_ 2, 2 || 3, 3 _|_ 4, and 4, 5, 6 meet at the wrist centre.
  if (perpendicular(A[0], A[1]) && parallel(A[1], A[2]) && perpendicular(A[2], A[3])) {
    double s = 0.0;
    const auto shoulder = meet(P[0], A[0], P[1], A[1], &s);
    const auto wrist = meet(P[3], A[3], P[4], A[4]);
    if (shoulder && wrist) {
      ClosedFormIk f;
      f.family_ = Family::Opw;
      const Vector3d z = A[0], y = (A[1] - A[1].dot(z) * z).normalized();
      f.base_ = frame(y.cross(z), z, P[0] + s * A[0]);
      f.base_inv_ = f.base_.inverse(Eigen::Isometry);
      const Matrix3d Ri = f.base_inv_.linear();
      const Vector3d p2 = f.base_inv_ * P[1], p3 = f.base_inv_ * P[2], w = f.base_inv_ * wrist->first;
      const Vector3d a3 = Ri * A[2], a4 = Ri * A[3], a5 = Ri * A[4], a6 = Ri * A[5];
      OpwGeometry& g = f.opw_;
      g.a1 = p2.x();
      const double vx = p3.x() - g.a1, vz = p3.z();
      g.c2 = std::hypot(vx, vz);
      const double o2 = std::atan2(vx, vz), t23 = std::atan2(a4.x(), a4.z());
      const double ux = w.x() - p3.x(), uz = w.z() - p3.z();
      g.b = w.y();
      g.a2 = ux * std::cos(t23) - uz * std::sin(t23);
      g.c3 = ux * std::sin(t23) + uz * std::cos(t23);
      const Vector3d a5f = rot_y(t23).transpose() * a5;
      const double o4 = std::atan2(-a5f.x(), a5f.y());
      const Vector3d a6w = (rot_y(t23) * rot_z(o4)).transpose() * a6;
      const double o5 = std::atan2(a6w.x(), a6w.z());
      f.sign_ = {1.0, 1.0, a3.y() >= 0.0 ? 1.0 : -1.0, 1.0, 1.0, 1.0};
      f.offset_ = {0.0, o2, t23 - o2, o4, o5, 0.0};
      if (g.c2 > 1e-6 && std::hypot(g.a2, g.c3) > 1e-6) {
        f.tool_ = opw_fk(g, f.offset_).inverse(Eigen::Isometry) * f.base_inv_ * axes->tip;
        fits.push_back(f);
      }
    }
  }

  // UR: 1 _|_ 2 meeting, 2 || 3 || 4, 4 _|_ 5 meeting, 5 _|_ 6 meeting.
  if (perpendicular(A[0], A[1]) && parallel(A[1], A[2]) && parallel(A[1], A[3]) && perpendicular(A[3], A[4]) &&
      perpendicular(A[4], A[5])) {
    const auto o1 = meet(P[0], A[0], P[1], A[1]);
    const auto o4 = meet(P[3], A[3], P[4], A[4]);
    const auto o5 = meet(P[4], A[4], P[5], A[5]);
    if (o1 && o4 && o5) {
      ClosedFormIk f;
      f.family_ = Family::Ur;
      const Vector3d z0 = A[0], z1 = A[1], z4 = A[4], z5 = A[5];
      const Vector3d x1 = z0.cross(z1).normalized();
      const Vector3d O1 = o1->first;
      const auto in_plane = [&](const Vector3d& p) { return p + (O1 - p).dot(z1) * z1; };
      const Vector3d O2 = in_plane(P[2]), O3 = in_plane(P[3]);
      UrGeometry& g = f.ur_;
      g.a2 = (O2 - O1).norm();
      g.a3 = (O3 - O2).norm();
      if (g.a2 > 1e-6 && g.a3 > 1e-6) {
        const Vector3d x2 = (O2 - O1) / g.a2, x3 = (O3 - O2) / g.a3;
        const Vector3d x4 = z1.cross(z4).normalized(), x5 = z5.cross(z4).normalized();
        g.d4 = (o4->first - O3).dot(z1);
        g.d5 = (o5->first - o4->first).dot(z4);
        f.base_ = frame(x1, z0, O1);
        f.base_inv_ = f.base_.inverse(Eigen::Isometry);
        f.sign_ = {1.0, 1.0, A[2].dot(z1) >= 0.0 ? 1.0 : -1.0, A[3].dot(z1) >= 0.0 ? 1.0 : -1.0, 1.0, 1.0};
        f.offset_ = {
            0.0, angle_about(x1, x2, z1), angle_about(x2, x3, z1), angle_about(x3, x4, z1), angle_about(x4, x5, z4),
            0.0};
        // In the model's base frame, frame 6 at q = 0 is ur_fk at the offsets.
        f.tool_ = ur_fk(g, f.offset_).inverse(Eigen::Isometry) * f.base_inv_ * axes->tip;
        fits.push_back(f);
      }
    }
  }

  // Accept a fit only if it reproduces the chain's FK (q = 0 and fixed pseudo-random configurations).
  double scale = 1.0;
  for (int i = 0; i < 6; ++i) scale = std::max(scale, P[i].norm());
  scale = std::max(scale, axes->tip.translation().norm());
  for (ClosedFormIk& f : fits) {
    f.tool_inv_ = f.tool_.inverse(Eigen::Isometry);
    bool same = true;
    std::uint64_t state = 0x9e3779b97f4a7c15ULL;
    for (int trial = 0; same && trial < 8; ++trial) {
      Joints6 q{};
      for (double& v : q) {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        v = trial == 0 ? 0.0 : (static_cast<double>(state >> 11) * 0x1.0p-53 * 2.0 - 1.0) * M_PI;
      }
      const Isometry3d a = chain_fk(chain, q), b = f.fk(q);
      same = (a.translation() - b.translation()).norm() <= kFitTolerance * scale &&
             (a.linear() - b.linear()).norm() <= kFitTolerance;
    }
    if (!same) continue;
    const Vector3d tz = f.tool_.linear().col(2), tp = f.tool_.translation();
    f.roll_is_joint6_ = std::abs(std::abs(tz.z()) - 1.0) < 1e-12 && std::hypot(tp.x(), tp.y()) < 1e-12 * scale;
    return std::make_shared<const ClosedFormIk>(f);
  }
  return nullptr;
}

Isometry3d ClosedFormIk::fk(const Joints6& q) const {
  Joints6 t;
  for (int i = 0; i < 6; ++i) t[i] = sign_[i] * q[i] + offset_[i];
  return base_ * (family_ == Family::Opw ? opw_fk(opw_, t) : ur_fk(ur_, t)) * tool_;
}

Eigen::Vector3d ClosedFormIk::tip_x_axis(const Joints6& q) const {
  Joints6 t;
  for (int i = 0; i < 6; ++i) t[i] = sign_[i] * q[i] + offset_[i];
  // fk's (base flange) tool, its rotation's first column: ((base R) tool)(:, 0) = (base R) tool(:, 0).
  // Eigen sums each entry of a 3x3 times 3x3 and a 3x3 times 3x1 product in the same order, so these
  // are fk's bits (tests/cpp/test_closed_form_ik.cpp compares them).
  const Matrix3d flange = family_ == Family::Opw ? opw_fk_rotation(t) : ur_fk_rotation(t);
  const Matrix3d based = base_.linear() * flange;
  return based * tool_.linear().col(0);
}

unsigned ClosedFormIk::solve_pose(const Isometry3d& tip, const Eigen::VectorXd& seed, std::array<Joints6, 8>& out,
                                  unsigned wanted, double* margin) const {
  Joints6 s;
  for (int i = 0; i < 6; ++i) s[i] = sign_[i] * seed[i] + offset_[i];
  return solve_flange(base_inv_ * tip * tool_inv_, s, out, wanted, margin);
}

unsigned ClosedFormIk::solve_flange(const Isometry3d& flange, const Joints6& canonical_seed,
                                    std::array<Joints6, 8>& out, unsigned wanted, double* margin) const {
  // (OPW's stages fill both slots of a pair, wanted or not: only the wanted are converted.)
  const unsigned found = wanted & (family_ == Family::Opw ? opw_solve(opw_, flange, canonical_seed, out, wanted, margin)
                                                          : ur_solve(ur_, flange, canonical_seed, out, wanted, margin));
  for (unsigned rest = found; rest != 0; rest &= rest - 1) {
    const int b = __builtin_ctz(rest);
    for (int i = 0; i < 6; ++i) out[b][i] = (out[b][i] - offset_[i]) * sign_[i];
  }
  return found;
}

bool ClosedFormIk::to_limits(const Joints6& q, const Vector6& seed, const Limits& limits, Vector6& out) const {
  const double* lo = limits.lower.data();
  const double* hi = limits.upper.data();
  for (int i = 0; i < 6; ++i) {
    double v = q[i];
    if (!std::isfinite(v) || !wrap_near(v, lo[i], hi[i], seed[i])) return false;
    out[i] = v;
  }
  return true;
}

int ClosedFormIk::solve(const Isometry3d& goal, const Eigen::VectorXd& seed_in, const Limits& limits, bool free_roll,
                        std::array<Vector6, 8>& candidates, bool& exhaustive, bool nearest_only,
                        bool* every_seed) const {
  exhaustive = true;
  if (every_seed) *every_seed = false;
  const Vector6 seed = seed_in.head<6>();
  std::array<Joints6, 8> sol;
  std::array<std::pair<double, int>, 8> ranked;
  std::array<Vector6, 8> wrapped;
  // Runs f on the family's stages for a flange pose (canonical angles into out), if it is in reach.
  const auto with_stages = [&](const Isometry3d& flange, const Joints6& canonical_seed, std::array<Joints6, 8>& out,
                               bool joint6, auto&& f) {
    if (family_ == Family::Opw) {
      OpwStages stages(opw_, flange, canonical_seed, out, joint6);
      if (stages.reachable()) f(stages);
    } else {
      UrStages stages(ur_, flange, canonical_seed, out, joint6);
      if (stages.reachable()) f(stages);
    }
  };
  if ((!free_roll || roll_is_joint6_) && nearest_only) {
    // The first of the ranking below alone, by branch and bound over the stages: a branch is left as
    // soon as the joints it has so far are farther from the seed than the best complete one.
    Joints6 s;
    for (int i = 0; i < 6; ++i) s[i] = sign_[i] * seed_in[i] + offset_[i];
    const Isometry3d flange = base_inv_ * goal * tool_inv_;
    const double* lo = limits.lower.data();
    const double* hi = limits.upper.data();
    const double seed5 = std::clamp(seed[5], limits.lower[5], limits.upper[5]);
    std::array<Joints6, 8> canonical;
    double best_key = INFINITY;
    int best_slot = -1;
    const auto cost = [&](int slot, int j) {
      if (free_roll && j == 5) return 0.0;  // joint 6 keeps the seed's angle: the same in every branch
      double v = (canonical[slot][j] - offset_[j]) * sign_[j];
      if (!std::isfinite(v) || !wrap_near(v, lo[j], hi[j], seed[j])) return kInf;
      return (v - seed[j]) * (v - seed[j]);
    };
    const auto leaf = [&](int slot) {
      Joints6 q;
      for (int i = 0; i < 6; ++i) q[i] = (canonical[slot][i] - offset_[i]) * sign_[i];
      if (free_roll) q[5] = seed5;
      Vector6 w;
      if (!to_limits(q, seed, limits, w)) return;
      const double key = (w - seed).squaredNorm();
      if (key < best_key || (key == best_key && slot < best_slot)) {
        best_key = key;
        best_slot = slot;
        candidates[0] = w;
      }
    };
    with_stages(flange, s, canonical, !free_roll,
                [&](auto& stages) { branch_and_bound(stages, cost, [&] { return best_key; }, leaf); });
    return best_slot >= 0 ? 1 : 0;
  }
  if (!free_roll || roll_is_joint6_) {
    // One pose solve; with the roll free on joint 6's axis, joint 6 keeps the seed's angle.
    const unsigned found = solve_pose(goal, seed_in, sol);
    int n = 0;
    for (int b = 0; b < 8; ++b) {
      if (!(found & (1u << b))) continue;
      if (free_roll) sol[b][5] = std::clamp(seed[5], limits.lower[5], limits.upper[5]);
      if (!to_limits(sol[b], seed, limits, wrapped[b])) continue;
      ranked[n++] = {(wrapped[b] - seed).squaredNorm(), b};
    }
    for (int i = 1; i < n; ++i) {  // insertion sort of at most 8
      for (int j = i; j > 0 && ranked[j] < ranked[j - 1]; --j) std::swap(ranked[j], ranked[j - 1]);
    }
    for (int i = 0; i < n; ++i) candidates[i] = wrapped[ranked[i].second];
    return n;
  }

  // Off-axis tip: the roll phi about the goal's z axis is searched, from the seed's own roll (where
  // the seed's camera x axis lies): a pose solve there, then along the promising branches the roll
  // nearest the seed, by Newton steps on d^2(phi) = |q(phi) - seed|^2, each a solve of that branch
  // alone: the joints' slope in phi measured once (a step of h), their curvature from the secants of
  // the steps taken (the parabola through the last points), Gauss-Newton where d^2 is not convex.
  Joints6 seed6;
  for (int i = 0; i < 6; ++i) seed6[i] = seed[i];
  const Eigen::Vector3d seed_x = tip_x_axis(seed6);
  const double phi_seed = detail::atan2(seed_x.dot(goal.linear().col(1)), seed_x.dot(goal.linear().col(0)));
  // The flange for the goal rolled by phi: base_inv (goal Rz(phi)) tool_inv, with (base_inv goal) once.
  Joints6 canonical_seed;
  for (int i = 0; i < 6; ++i) canonical_seed[i] = sign_[i] * seed[i] + offset_[i];
  const Isometry3d base_goal = base_inv_ * goal;
  const auto flange_at = [&](double phi) {
    double s, c;
    detail::sincos(phi, s, c);
    Isometry3d t = tool_inv_;  // Rz(phi) tool_inv: rows 0 and 1 turn
    const Eigen::Matrix<double, 1, 4> r0 = tool_inv_.matrix().row(0), r1 = tool_inv_.matrix().row(1);
    t.matrix().row(0) = c * r0 - s * r1;
    t.matrix().row(1) = s * r0 + c * r1;
    return base_goal * t;
  };
  // Joints of `branch` at phi, wrapped near the seed; false if unreachable or outside the limits.
  const auto branch_at = [&](double phi, int branch, Vector6& q) {
    const unsigned found = solve_flange(flange_at(phi), canonical_seed, sol, 1u << branch);
    return (found & (1u << branch)) && to_limits(sol[branch], seed, limits, q);
  };
  const auto slope = [](const Vector6& to, const Vector6& from, double dphi) {
    Vector6 d;
    for (int i = 0; i < 6; ++i) d[i] = angle_step(to[i], from[i]) / dphi;
    return d;
  };
  constexpr double h = 1e-6;
  // From phi along `branch` (q at phi given, within limits): returns the best distance^2, its joints
  // in best_q. The roll needs no more than ~1e-5 rad: the distance^2 is then within ~1e-10 of its
  // minimum (the stopping rule), and every roll gives an exact solution anyway.
  const auto follow = [&](double phi, int branch, Vector6 q, Vector6& best_q) {
    double best = (q - seed).squaredNorm();
    best_q = q;
    Vector6 q_new;
    if (!branch_at(phi + h, branch, q_new)) return best;
    Vector6 v = slope(q_new, q, h), curvature = Vector6::Zero();  // dq/dphi and d2q/dphi2 at phi
    Vector6 last_secant = v;
    double last_middle = phi;  // where last_secant is the slope
    bool have_curvature = false;
    for (int it = 0; it < 5; ++it) {
      const Vector6 r = q - seed;
      const double vv = v.squaredNorm();
      if (!(vv > 0.0)) break;
      const double g = r.dot(v);  // half of d(d^2)/dphi
      double H = vv + (have_curvature ? r.dot(curvature) : 0.0);
      if (!(H > 0.25 * vv)) H = vv;
      // Stop when the model promises next to nothing (d^2 would drop by < 1e-10).
      if (g * g / H < 1e-10) break;
      double step = std::clamp(-g / H, it == 0 ? -M_PI : -0.5, it == 0 ? M_PI : 0.5);
      bool improved = false;
      for (int halve = 0; halve < 3; ++halve, step *= 0.5) {
        if (branch_at(phi + step, branch, q_new) && (q_new - seed).squaredNorm() < best) {
          improved = true;
          break;
        }
      }
      if (!improved) break;
      const Vector6 secant = slope(q_new, q, step);
      const double middle = phi + 0.5 * step;
      if (std::abs(middle - last_middle) > 1e-9) {
        curvature = (secant - last_secant) / (middle - last_middle);
        have_curvature = true;
      }
      v = secant + (0.5 * step) * curvature;  // the parabola's slope at the new point
      last_secant = secant;
      last_middle = middle;
      phi += step;
      q = q_new;
      const double d = (q - seed).squaredNorm();
      if (d < best) {
        best = d;
        best_q = q;
      }
    }
    return best;
  };

  double best = std::numeric_limits<double>::infinity();
  Vector6 best_q = seed;
  int count = 0;
  // Branches ranked by their distance over joints 1-5 at the seed's roll (the roll moves joint 6
  // most); each is followed while that can still beat the best found.
  // (The ranking takes each angle's difference to the seed modulo 2 pi; the limits are applied to
  // the branches followed.) By branch and bound over the stages at the seed's roll: first the
  // nearest branch within the limits, followed; then the others nearer than what that gave, in order.
  std::array<Joints6, 8> canonical, sol0;  // at the seed's roll: canonical angles, the chain's
  const auto cost = [&](int slot, int j) {
    if (j == 5) return 0.0;
    const double d = angle_step((canonical[slot][j] - offset_[j]) * sign_[j], seed[j]);
    return std::isfinite(d) ? d * d : kInf;
  };
  const auto key_of = [&](int slot) {
    for (int i = 0; i < 6; ++i) sol0[slot][i] = (canonical[slot][i] - offset_[i]) * sign_[i];
    double key = 0.0;
    for (int k = 0; k < 5; ++k) key += angle_step(sol0[slot][k], seed[k]) * angle_step(sol0[slot][k], seed[k]);
    return key;
  };
  bool reachable0 = false;  // some branch at the seed's roll, asked for only when none is followed
  with_stages(flange_at(phi_seed), canonical_seed, canonical, true, [&](auto& stages) {
    double first_key = INFINITY;
    int first = -1;
    branch_and_bound(
        stages, cost, [&] { return first_key; },
        [&](int slot) {
          const double key = key_of(slot);
          if (!std::isfinite(key) || !(key < first_key || (key == first_key && slot < first))) return;
          if (!to_limits(sol0[slot], seed, limits, wrapped[slot])) return;
          first_key = key;
          first = slot;
        });
    if (first < 0) {
      reachable0 = any_branch(stages);
      return;
    }
    Vector6 refined;
    const double d = follow(phi_seed, first, wrapped[first], refined);
    if (d < best) {
      best = d;
      best_q = refined;
      candidates[count++ % 8] = refined;
    }
    const double bound = best;
    int n = 0;
    branch_and_bound(
        stages, cost, [&] { return bound; },
        [&](int slot) {
          if (slot == first) return;
          const double key = key_of(slot);
          if (std::isfinite(key) && key < bound) ranked[n++] = {key, slot};
        });
    for (int i = 1; i < n; ++i) {
      for (int j = i; j > 0 && ranked[j] < ranked[j - 1]; --j) std::swap(ranked[j], ranked[j - 1]);
    }
    for (int i = 0; i < n && ranked[i].first < best; ++i) {
      const int b = ranked[i].second;
      if (!to_limits(sol0[b], seed, limits, wrapped[b])) continue;
      const double e = follow(phi_seed, b, wrapped[b], refined);
      if (e < best) {
        best = e;
        best_q = refined;
        candidates[count++ % 8] = refined;
      }
    }
  });
  if (count > 0) {
    // The best first, then the others found on the way (a fallback should rounding fail the check).
    std::swap(candidates[0], candidates[(count - 1) % 8]);
    return std::min(count, 8);
  }

  // No branch valid at the seed's roll. First the certificates that no roll has one (proofs: then
  // neither the samples nor the numeric solver can find a solution), for OPW: joint 3 out of its
  // limits over the whole roll circle; else, roll interval by interval, every branch with joint 1, 3
  // or 5 out of its limits. (1e-6 m: what the numeric solver's tolerances may move the wrist centre.)
  if (family_ == Family::Opw) {
    const detail::OpwRollFrame roll_frame{
        &opw_,        base_goal,      tool_inv_.translation(), tool_inv_.linear().col(2),
        sign_.data(), offset_.data(), limits.lower.data(),     limits.upper.data(),
        1e-6};
    if (detail::opw_elbow_excludes_every_roll(opw_, base_goal, tool_inv_.translation(), sign_[2], offset_[2],
                                              limits.lower[2], limits.upper[2], 1e-6) ||
        detail::opw_every_roll_excluded(roll_frame)) {
      if (every_seed) *every_seed = true;  // the certificates read the goal and the limits, not the seed
      return 0;                            // exhaustive
    }
  }
  // Then samples around the circle, 8 then (unless clearly out of
  // reach) 64; with nothing valid but a sample near the reachable set, the roll of greatest margin is
  // searched (golden section) for the narrow window of a stretched arm.
  bool reachable = reachable0;
  double margin = -INFINITY, margin_phi = phi_seed;
  int best_branch = -1;
  double best_phi = 0.0;
  // A sampled roll: its reach margin, whether any branch reaches, and the nearest branch within the
  // limits if it beats the best so far (ties: the lowest slot), by branch and bound over the stages
  // with the limits applied joint by joint (a branch is left at its first joint outside them).
  const auto try_roll = [&](double phi) {
    double m = -INFINITY;
    const Isometry3d flange = flange_at(phi);
    std::array<Joints6, 8> canonical_roll;
    const double* lo = limits.lower.data();
    const double* hi = limits.upper.data();
    const auto roll_cost = [&](int slot, int j) {
      double v = (canonical_roll[slot][j] - offset_[j]) * sign_[j];
      if (!std::isfinite(v) || !wrap_near(v, lo[j], hi[j], seed[j])) return kInf;
      return (v - seed[j]) * (v - seed[j]);
    };
    double roll_best = best;
    int roll_slot = -1;
    Vector6 roll_q;
    const auto roll_leaf = [&](int slot) {
      Joints6 q;
      for (int i = 0; i < 6; ++i) q[i] = (canonical_roll[slot][i] - offset_[i]) * sign_[i];
      Vector6 w;
      if (!to_limits(q, seed, limits, w)) return;
      const double d = (w - seed).squaredNorm();
      if (!(d < best) || !(d < roll_best || (d == roll_best && slot < roll_slot))) return;
      roll_best = d;
      roll_slot = slot;
      roll_q = w;
    };
    const auto search = [&](auto& stages) {
      m = roll_margin(stages);
      if (!stages.reachable()) return;
      reachable = reachable || any_branch(stages);
      branch_and_bound(stages, roll_cost, [&] { return roll_best; }, roll_leaf);
    };
    if (family_ == Family::Opw) {
      OpwStages stages(opw_, flange, canonical_seed, canonical_roll);
      search(stages);
    } else {
      UrStages stages(ur_, flange, canonical_seed, canonical_roll);
      search(stages);
    }
    if (m > margin) {
      margin = m;
      margin_phi = phi;
    }
    if (roll_slot >= 0) {
      best = roll_best;
      best_q = roll_q;
      best_phi = phi;
      best_branch = roll_slot;
    }
    return m;
  };
  for (int k = 1; k < 8; ++k) try_roll(phi_seed + kTwoPi * k / 8);
  if (best_branch < 0 && (reachable || margin > -0.5)) {
    for (int k = 1; k < 64; ++k) {
      if (k % 8 != 0) try_roll(phi_seed + kTwoPi * k / 64);
    }
  }
  if (best_branch < 0 && !reachable && margin > -kGrazingMargin) {
    double lo = margin_phi - kTwoPi / 64, hi = margin_phi + kTwoPi / 64;
    constexpr double kGolden = 0.6180339887498949;
    double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
    double fa = try_roll(a), fb = try_roll(b);
    for (int it = 0; it < 40 && best_branch < 0 && !reachable; ++it) {
      if (fa > fb) {
        hi = b;
        b = a;
        fb = fa;
        a = hi - kGolden * (hi - lo);
        fa = try_roll(a);
      } else {
        lo = a;
        a = b;
        fa = fb;
        b = lo + kGolden * (hi - lo);
        fb = try_roll(b);
      }
    }
  }
  if (best_branch < 0) {
    // Nothing valid: certain when every roll tried is clearly out of reach. Otherwise (within the
    // limits' reach only between samples, or the window narrower than the search) the caller tries
    // the numeric solver.
    exhaustive = !reachable && margin < -kGrazingMargin;
    return 0;
  }
  Vector6 refined;
  follow(best_phi, best_branch, best_q, refined);
  candidates[0] = refined;
  candidates[1] = best_q;
  return 2;
}

}  // namespace sensorplan
