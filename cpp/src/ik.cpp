#include "sensorplan/ik.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>

#include "detail/kdl_eigen.hpp"
#include "sensorplan/closed_form_ik.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/fk.hpp"

namespace sensorplan {

namespace {

using detail::to_eigen;

// Wraps a revolute angle by multiples of 2 pi into [lo, hi], choosing the candidate nearest to `near`.
// Returns false when no multiple lands inside the limits.
bool wrap_into_limits(double& q, double lo, double hi, double near) {
  constexpr double two_pi = 2.0 * M_PI;
  double candidate = lo + std::fmod(std::fmod(q - lo, two_pi) + two_pi, two_pi);
  // The nearest candidate lies within a period of min(near, hi): start one period below it, look at
  // four. (Walking up from lo, limits of 1e19 rad in a URDF made this loop run for ever: found by
  // benchmarks/fuzz_campaign.py.)
  const double from = std::min(near, hi) - two_pi;
  if (from > candidate) candidate += two_pi * std::floor((from - candidate) / two_pi);
  bool found = false;
  double best = q;
  for (int k = 0; k < 4 && candidate <= hi + 1e-12; ++k, candidate += two_pi) {
    if (!found || std::abs(candidate - near) < std::abs(best - near)) best = candidate;
    found = true;
  }
  if (found) q = std::min(std::max(best, lo), hi);
  return found;
}

}  // namespace

// The joints' axes at q = 0, for the reach bound (bound_reach).
struct IkLink {
  int motion = 0;                                                                    // 0 fixed, 1 revolute, 2 prismatic
  Eigen::Vector3d axis = Eigen::Vector3d::Zero(), origin = Eigen::Vector3d::Zero();  // parent frame
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();                             // segment frame at q = 0
};

constexpr int kMaxIkDof = 16;
using IkJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxIkDof>;
using IkVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxIkDof, 1>;
using IkMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxIkDof, kMaxIkDof>;

// The chain's FK for the hot paths is the precomposed kernel of fk.hpp (fixed-size Eigen, no
// allocation, no KDL joint caches); KDL's own LMA solver costs ~8 us per iteration on this chain
// (dynamic-size SVD, KDL frames), this Levenberg-Marquardt on 6x6 normal equations well under 1 us.
// KDL stays the model the kernel is built from and checked against (tests/cpp/test_fk.cpp).
struct KinematicsSolver::Impl {
  KDL::Chain chain;  // private copy: KDL joints cache their last pose
  ChainFk kernel;
  std::vector<IkLink> links;
  std::mt19937_64 rng;

  // The reach bound (may_reach): points fixed in the base, on the last joint axis (in the tip frame),
  // and the most the distance between them can be. Unbounded with a prismatic joint.
  bool bounded = false;
  Eigen::Vector3d shoulder = Eigen::Vector3d::Zero(), wrist_in_tip = Eigen::Vector3d::Zero();
  double reach = std::numeric_limits<double>::infinity();

  // The closed form, when the robot has one (owned by the Robot), and its scratch space.
  const ClosedFormIk* closed_form = nullptr;
  ClosedFormIk::Limits limits;
  std::array<ClosedFormIk::Vector6, 8> candidates;
  double tan_axis_tolerance = -1.0;  // tan(IkOptions::axis_tolerance), for tolerances in [0, 1) rad

  explicit Impl(const Robot& robot)
      : chain(robot.chain_), kernel(chain), closed_form(robot.closed_form()), limits{robot.lower(), robot.upper()} {
    for (const auto& seg : chain.segments) {
      IkLink link;
      const KDL::Joint& j = seg.getJoint();
      const KDL::Frame tip = seg.getFrameToTip();  // the segment's frame at q = 0
      link.tip = to_eigen(tip);
      if (j.getType() != KDL::Joint::None) {
        const KDL::Vector a = j.JointAxis(), o = j.JointOrigin();
        link.axis = Eigen::Vector3d(a.x(), a.y(), a.z()).normalized();
        link.origin = Eigen::Vector3d(o.x(), o.y(), o.z());
        const bool prismatic = j.getType() == KDL::Joint::TransAxis || j.getType() == KDL::Joint::TransX ||
                               j.getType() == KDL::Joint::TransY || j.getType() == KDL::Joint::TransZ;
        link.motion = prismatic ? 2 : 1;
      }
      links.push_back(link);
    }
    bound_reach();
  }

  // For revolute joints k and k+1, a point on axis k and a point on axis k+1 are both fixed in the
  // link between them, so their distance never changes; along the chain the triangle inequality then
  // bounds the distance from a point on the first axis to one on the last by the sum of those
  // distances. The points are chosen along their axes to make the sum small (a convex function of
  // their positions on the axes, minimised coordinate-wise; any choice gives a valid bound).
  void bound_reach() {
    std::vector<Eigen::Vector3d> points, axes;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (const IkLink& link : links) {
      if (link.motion == 2) return;
      if (link.motion == 1) {
        points.push_back(T * link.origin);
        axes.push_back(T.linear() * link.axis);
      }
      T = T * link.tip;
    }
    const std::size_t n = points.size();
    if (n < 2) return;
    std::vector<double> t(n, 0.0);
    auto on_axis = [&](std::size_t k, double tk) -> Eigen::Vector3d { return points[k] + tk * axes[k]; };
    auto local = [&](std::size_t k, double tk) {  // the terms of the sum that involve point k
      double sum = 0.0;
      if (k > 0) sum += (on_axis(k, tk) - on_axis(k - 1, t[k - 1])).norm();
      if (k + 1 < n) sum += (on_axis(k + 1, t[k + 1]) - on_axis(k, tk)).norm();
      return sum;
    };
    double span = 1.0;
    for (std::size_t k = 1; k < n; ++k) span += (points[k] - points[k - 1]).norm();
    for (int sweep = 0; sweep < 50; ++sweep) {
      for (std::size_t k = 0; k < n; ++k) {
        double lo = t[k] - span, hi = t[k] + span;  // golden-section search of a convex function
        constexpr double kGolden = 0.6180339887498949;
        for (int it = 0; it < 100 && hi - lo > 1e-12; ++it) {
          const double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
          if (local(k, a) < local(k, b)) {
            hi = b;
          } else {
            lo = a;
          }
        }
        if (local(k, 0.5 * (lo + hi)) < local(k, t[k])) t[k] = 0.5 * (lo + hi);
      }
    }
    reach = 0.0;
    for (std::size_t k = 1; k < n; ++k) reach += (on_axis(k, t[k]) - on_axis(k - 1, t[k - 1])).norm();
    shoulder = on_axis(0, t[0]);
    wrist_in_tip = T.inverse(Eigen::Isometry) * on_axis(n - 1, t[n - 1]);
    bounded = true;
  }

  // Tip pose (no Jacobian): the check of every solution.
  template <typename Vector>
  Eigen::Isometry3d tip(const Vector& q) const {
    return kernel.tip(q.data());
  }

  // Tip pose and the geometric Jacobian (rows: linear velocity, angular velocity) in the base frame.
  void forward(const IkVector& q, Eigen::Isometry3d& T, IkJacobian& J) const {
    std::array<Eigen::Vector3d, kMaxIkDof> axes, points;
    kernel.tip_and_axes(q.data(), T, axes.data(), points.data());
    J.setZero(6, q.size());
    const Eigen::Vector3d p = T.translation();
    for (int i = 0; i < q.size(); ++i) {
      if (kernel.revolute(i)) {
        J.block<3, 1>(0, i) = axes[i].cross(p - points[i]);
        J.block<3, 1>(3, i) = axes[i];
      } else {
        J.block<3, 1>(0, i) = axes[i];
      }
    }
  }
};

namespace {

// Residual of the IK task and its Jacobian. Free roll: position and optical axis, r = (p - p_goal,
// z - z_goal), whose derivative in z is the angular velocity crossed with z: roll costs nothing.
// Full: position and the rotation vector of R_goal^T R.
double ik_residual(const Eigen::Isometry3d& T, const IkJacobian& J, const Eigen::Isometry3d& goal, bool free_roll,
                   Eigen::Matrix<double, 6, 1>& r, IkJacobian& Jr) {
  r.head<3>() = T.translation() - goal.translation();
  Jr = J;
  if (free_roll) {
    const Eigen::Vector3d z = T.linear().col(2);
    r.tail<3>() = z - goal.linear().col(2);
    for (int i = 0; i < J.cols(); ++i) Jr.block<3, 1>(3, i) = J.block<3, 1>(3, i).cross(z);
  } else {
    const Eigen::AngleAxisd err(T.linear() * goal.linear().transpose());
    r.tail<3>() = err.angle() * err.axis();
  }
  return r.squaredNorm();
}

}  // namespace

KinematicsSolver::KinematicsSolver(const Robot& robot, const IkOptions& options)
    : robot_(&robot), options_(options), impl_(std::make_unique<Impl>(robot)) {
  const double tol = options_.axis_tolerance;
  if (tol >= 0.0 && tol < 1.0) impl_->tan_axis_tolerance = std::tan(tol);
}

KinematicsSolver::~KinematicsSolver() = default;

Eigen::Isometry3d KinematicsSolver::fk(const Eigen::VectorXd& q) {
  robot_->check_configuration(q);
  return impl_->kernel.tip(q.data());
}

void KinematicsSolver::link_frames(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& frames) {
  robot_->check_configuration(q);
  frames.resize(static_cast<std::size_t>(impl_->kernel.segments()) + 1);
  impl_->kernel.link_frames(q.data(), frames.data());
}

bool KinematicsSolver::converge(const Eigen::Isometry3d& goal, bool free_roll, Eigen::VectorXd& q) {
  // Levenberg-Marquardt with Marquardt's diagonal scaling.
  const int n = static_cast<int>(q.size());
  IkVector x = q, x_new(n);
  Eigen::Isometry3d T;
  IkJacobian J(6, n), Jr(6, n), J_new(6, n), Jr_new(6, n);
  Eigen::Matrix<double, 6, 1> r, r_new;
  impl_->forward(x, T, J);
  double cost = ik_residual(T, J, goal, free_roll, r, Jr);
  double lambda = 1e-3;
  constexpr double kConverged = 1e-22;  // |r| < 1e-11: far below the acceptance tolerances
  constexpr double kStalledAbove = 1e-6;
  for (int it = 0; it < options_.max_iterations && cost > kConverged; ++it) {
    const IkMatrix A = Jr.transpose() * Jr;
    const IkVector g = Jr.transpose() * r;
    IkMatrix damped = A;
    damped.diagonal() += lambda * A.diagonal().cwiseMax(1e-9);
    const IkVector step = -damped.ldlt().solve(g);
    x_new = x + step;
    impl_->forward(x_new, T, J_new);
    const double cost_new = ik_residual(T, J_new, goal, free_roll, r_new, Jr_new);
    if (cost_new < cost) {
      // Stalled far from the goal (the residual no longer shrinks by even 1% per accepted step while
      // the position is still off by more than ~1 mm): a local minimum of an unreachable pose.
      const bool stalled = cost_new > kStalledAbove && cost_new > 0.99 * cost;
      x = x_new;
      cost = cost_new;
      r = r_new;
      Jr = Jr_new;
      lambda = std::max(lambda * 0.2, 1e-12);
      if (step.squaredNorm() < 1e-30 || stalled) break;
    } else {
      lambda *= 8.0;
      if (lambda > 1e10) break;  // a local minimum away from the goal: give up this attempt
    }
  }
  q = x;
  return cost <= kConverged * 1e6;
}

bool KinematicsSolver::may_reach(const Eigen::Isometry3d& goal, bool free_roll) const {
  const Impl& k = *impl_;
  if (!k.bounded) return true;
  const Eigen::Vector3d& c = k.wrist_in_tip;
  double distance;
  if (free_roll) {
    // The roll is free: the wrist point lies on a circle of radius |c_xy| about the optical axis;
    // the distance is to the circle's nearest point.
    const Eigen::Vector3d z = goal.linear().col(2).normalized();
    const Eigen::Vector3d v = k.shoulder - (goal.translation() + c.z() * z);
    const double along = v.dot(z);
    const double across = (v - along * z).norm() - std::sqrt(c.x() * c.x() + c.y() * c.y());
    distance = std::sqrt(along * along + across * across);  // lengths of a robot: no overflow
  } else {
    distance = (goal * c - k.shoulder).norm();
  }
  // Slack for what the IK accepts: the tolerances, and rounding.
  const double slack = 1e-6 + options_.position_tolerance + options_.axis_tolerance * c.norm() + 1e-12 * k.reach;
  return distance <= k.reach + slack;
}

bool KinematicsSolver::accepts(const Eigen::Isometry3d& reached, const Eigen::Isometry3d& goal, bool free_roll) const {
  const double position_error = (reached.translation() - goal.translation()).norm();
  const Eigen::Vector3d reached_z = reached.linear().col(2), goal_z = goal.linear().col(2).normalized();
  // The angle between the axes within the tolerance: atan2(|a x b|, a . b) <= tol, as a comparison
  // with tan(tol) (computed once) for tolerances below a radian.
  const double cross = reached_z.cross(goal_z).norm(), dot = reached_z.dot(goal_z);
  const bool axis_ok = impl_->tan_axis_tolerance > 0.0 ? dot > 0.0 && cross <= impl_->tan_axis_tolerance * dot
                                                       : std::atan2(cross, dot) <= options_.axis_tolerance;
  bool ok = position_error <= options_.position_tolerance && axis_ok;
  if (ok && !free_roll) {
    const Eigen::AngleAxisd err(reached.linear().transpose() * goal.linear());
    ok = std::abs(err.angle()) <= options_.axis_tolerance;
  }
  return ok;
}

std::optional<Eigen::VectorXd> KinematicsSolver::ik(const Eigen::Isometry3d& goal, const Eigen::VectorXd& seed,
                                                    bool free_roll) {
  last_attempts_ = 0;
  last_closed_form_ = false;
  last_refused_for_every_seed_ = false;
  robot_->check_configuration(seed);
  if (!goal.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "IK goal pose must be finite");
  Eigen::Isometry3d target = goal;
  target.linear().col(2).normalize();
  const Eigen::VectorXd& lo = robot_->lower();
  const Eigen::VectorXd& hi = robot_->upper();
  const auto& types = robot_->joint_types();
  const int n = robot_->dof();
  if (n > kMaxIkDof) SENSORPLAN_THROW(InvalidArgument, "IK supports up to ", kMaxIkDof, " joints, the robot has ", n);

  if (options_.reach_check && !may_reach(target, free_roll)) {
    last_refused_for_every_seed_ = true;
    return std::nullopt;
  }
  if (impl_->closed_form) {
    // Closed form: the branches within the limits, nearest the seed first; the first that the chain's
    // own FK confirms is the answer. The numeric solver below only when the roll search of an
    // off-axis camera may have missed a solution, or (rounding) no branch passes the check.
    // (For a full pose or a roll on joint 6, first the nearest branch alone; the others only if the
    // check refuses it.)
    bool exhaustive = true, every_seed = false;
    int n_candidates = impl_->closed_form->solve(target, seed, impl_->limits, free_roll, impl_->candidates, exhaustive,
                                                 true, &every_seed);
    last_attempts_ = 1;
    for (int pass = 0; pass < 2; ++pass) {
      for (int c = 0; c < n_candidates; ++c) {
        if (accepts(impl_->tip(impl_->candidates[c]), goal, free_roll)) {
          last_closed_form_ = true;
          return Eigen::VectorXd(impl_->candidates[c]);
        }
      }
      if (pass == 0 && n_candidates == 1 && (!free_roll || impl_->closed_form->roll_is_last_joint())) {
        n_candidates =
            impl_->closed_form->solve(target, seed, impl_->limits, free_roll, impl_->candidates, exhaustive, false);
      } else {
        break;
      }
    }
    if (exhaustive && n_candidates == 0) {
      last_refused_for_every_seed_ = every_seed;
      return std::nullopt;
    }
  }
  last_closed_form_ = false;
  impl_->rng.seed(options_.restart_seed);  // each call is a pure function of its arguments
  Eigen::VectorXd q = seed;
  for (int attempt = 0; attempt <= options_.restarts; ++attempt) {
    ++last_attempts_;
    if (attempt > 0) {
      for (int j = 0; j < n; ++j) q[j] = std::uniform_real_distribution<double>(lo[j], hi[j])(impl_->rng);
    } else {
      q = seed;
    }
    converge(target, free_roll, q);
    bool inside = q.allFinite();
    for (int j = 0; inside && j < n; ++j) {
      if (types[j] == JointType::Prismatic) {
        inside = q[j] >= lo[j] && q[j] <= hi[j];
      } else {
        inside = wrap_into_limits(q[j], lo[j], hi[j], seed[j]);
      }
    }
    if (!inside) continue;
    // Accept on the task's own terms, with the full forward kinematics (the kernel, checked against KDL).
    if (accepts(fk(q), goal, free_roll)) return q;
  }
  return std::nullopt;
}

}  // namespace sensorplan
