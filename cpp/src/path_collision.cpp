#include "sensorplan/path_collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {
// Where the cheap bounds (spheres, capsules) prove less than this many grid strides free, the dearer
// FCL distance between convex proxies is asked for a longer stretch.
constexpr double kRefine = 4.0;
constexpr double kMargin = kClearanceMargin;
}  // namespace

PathCollision::PathCollision(const Robot& robot, const RobotCollision& collision, const PathCheckOptions& options)
    : collision_(&collision), options_(options) {
  if (!(std::isfinite(options.resolution) && options.resolution > 0.0)) {
    SENSORPLAN_THROW(InvalidArgument, "path check: resolution must be > 0 m, got ", options.resolution);
  }
  const auto& segments = robot.chain().segments;
  const int n_links = static_cast<int>(robot.link_names().size());
  if (collision.num_links() != n_links) {
    SENSORPLAN_THROW(InvalidArgument, "path check: the collision geometry has ", collision.num_links(),
                     " links, the robot ", n_links);
  }
  // reach[i]: a bound on the distance between the origins of link i and link i + 1 (segment i) at any
  // configuration: |o| + |p0 - o|, o the joint's axis point and p0 the segment's tip at q = 0.
  std::vector<double> reach(segments.size(), 0.0), axis_to_tip(segments.size(), 0.0);
  std::vector<int> joint_of(segments.size(), -1);
  int j = 0;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const KDL::Segment& seg = segments[i];
    const KDL::Vector p0 = seg.pose(0.0).p;
    if (seg.getJoint().getType() == KDL::Joint::None) {
      reach[i] = p0.Norm();
    } else {
      const KDL::Vector o = seg.getJoint().JointOrigin();
      axis_to_tip[i] = (p0 - o).Norm();
      reach[i] = o.Norm() + axis_to_tip[i];
      joint_of[i] = j++;
    }
  }
  motion_bounds_ = Eigen::MatrixXd::Zero(collision.num_shapes(), robot.dof());
  const auto& types = robot.joint_types();
  for (int s = 0; s < collision.num_shapes(); ++s) {
    const int link = collision.shape_link(s);
    const double extent = collision.shape_sphere_center(s).norm() + collision.shape_sphere_radius(s);
    // Segment i moves link i + 1 and every link after it.
    for (int i = link - 1; i >= 0; --i) {
      const int joint = joint_of[static_cast<std::size_t>(i)];
      if (joint < 0) continue;
      if (types[static_cast<std::size_t>(joint)] == JointType::Prismatic) {
        motion_bounds_(s, joint) = 1.0;
        continue;
      }
      double d = axis_to_tip[static_cast<std::size_t>(i)] + extent;
      for (int k = i + 1; k < link; ++k) d += reach[static_cast<std::size_t>(k)];
      motion_bounds_(s, joint) = d;
    }
  }
  const auto& shapes = robot.collision_shapes();
  const bool same_shapes = static_cast<int>(shapes.size()) == collision.num_shapes();
  const auto symmetric_about = [&](int shape, const KDL::Joint& j) {
    if (!same_shapes || j.getType() == KDL::Joint::None) return false;
    const CollisionShape& c = shapes[static_cast<std::size_t>(shape)];
    const KDL::Vector ka = j.JointAxis(), ko = j.JointOrigin();
    const Eigen::Vector3d axis = Eigen::Vector3d(ka.x(), ka.y(), ka.z()).normalized();
    const Eigen::Vector3d o(ko.x(), ko.y(), ko.z());
    const Eigen::Vector3d off = c.origin.translation() - o;
    const bool centred = (off - off.dot(axis) * axis).norm() < 1e-9;
    const bool revolute = j.getType() == KDL::Joint::RotAxis || j.getType() == KDL::Joint::RotX ||
                          j.getType() == KDL::Joint::RotY || j.getType() == KDL::Joint::RotZ;
    if (!centred || !revolute) return false;
    if (c.kind == CollisionShape::Kind::Sphere) return true;
    return c.kind == CollisionShape::Kind::Cylinder && c.origin.linear().col(2).cross(axis).norm() < 1e-9;
  };
  const auto& pairs = collision.self_pairs();
  pair_bounds_ = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(pairs.size()), robot.dof());
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    int a = pairs[p].first, b = pairs[p].second;
    if (collision.shape_link(a) > collision.shape_link(b)) std::swap(a, b);
    // In link(a)'s frame, b moves with the segments link(a) .. link(b) - 1 only; and not with the
    // first of them when a is symmetric about that joint's axis (a sphere centred on it, a cylinder
    // along it: the PUMA's pedestal about its waist joint), which turns b about a without moving it
    // nearer.
    const int first = collision.shape_link(a);
    for (int i = first; i < collision.shape_link(b); ++i) {
      const int joint = joint_of[static_cast<std::size_t>(i)];
      if (joint < 0) continue;
      if (i == first && symmetric_about(a, segments[static_cast<std::size_t>(i)].getJoint())) continue;
      pair_bounds_(static_cast<Eigen::Index>(p), joint) = motion_bounds_(b, joint);
    }
  }
  maps_.assign(pairs.size(), nullptr);
  for (std::size_t p = 0; p < pairs.size() && options_.pair_maps; ++p) {
    int a = pairs[p].first, b = pairs[p].second;
    if (collision.shape_link(a) > collision.shape_link(b)) std::swap(a, b);
    std::vector<int> joints;  // those that move b relative to a (the symmetric first one left out)
    for (int jj = 0; jj < robot.dof(); ++jj) {
      if (pair_bounds_(static_cast<Eigen::Index>(p), jj) > 0.0) joints.push_back(jj);
    }
    bool bounded = !joints.empty() && joints.size() <= 2;
    for (int jj : joints)
      bounded = bounded && std::isfinite(robot.upper()[jj] - robot.lower()[jj]) &&
                robot.upper()[jj] - robot.lower()[jj] < 1e3;
    if (bounded)
      maps_[p] = std::make_shared<const PairFreeMap>(robot, collision, a, b, joints, joints.size() == 1 ? 12 : 9);
  }
}

bool PathCollision::collides(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, KinematicsSolver& solver,
                             std::vector<Eigen::Isometry3d>& frames, PathCheckCounts* counts) const {
  const Eigen::VectorXd dq = qb - qa;
  const Eigen::VectorXd travel = motion_bounds_ * dq.cwiseAbs();  // per shape, m over the whole path
  const double fastest = travel.size() ? travel.maxCoeff() : 0.0;
  const auto& pairs = collision_->self_pairs();
  const Eigen::VectorXd pair_travel = pair_bounds_ * dq.cwiseAbs();
  // The grid t_k = k / n: no point of the arm moves more than `resolution` from one to the next.
  const double strides = std::ceil(fastest / options_.resolution);
  if (!(strides < 1e9)) SENSORPLAN_THROW(InvalidArgument, "path check: a leg of ", fastest, " m is too long");
  const long n = std::max(1L, static_cast<long>(strides));
  if (counts) counts->strides += n;
  const std::size_t n_shapes = static_cast<std::size_t>(travel.size());
  // Per item (each shape against the object and the environment, then each self pair): the first grid
  // point not yet proved free. An item is visited only there.
  thread_local std::vector<long> next;
  next.assign(n_shapes + pairs.size(), 0);
  long k = 0;
  while (k <= n) {
    const double t = static_cast<double>(k) / static_cast<double>(n);
    solver.link_frames(qa + t * dq, frames);
    if (counts) ++counts->samples;
    long after = n + 1;  // the next grid point where some item is due
    // An item proved free up to `due` is looked at again there, or a little earlier (in the second
    // half of its free stretch) at a grid point where another item is due anyway: fewer grid points
    // visited, each one forward kinematics.
    const auto snapped = [&](std::size_t item, long due) {
      long best = due;
      if (due <= k + 2) return due;
      long latest = -1;
      for (std::size_t o = 0; o < next.size(); ++o) {
        if (o != item && next[o] > k && next[o] < due) latest = std::max(latest, next[o]);
      }
      if (latest >= k + (due - k + 1) / 2) best = latest;
      return best;
    };
    for (std::size_t item = 0; item < next.size(); ++item) {
      if (next[item] != k) {
        after = std::min(after, next[item]);
        continue;
      }
      const bool is_shape = item < n_shapes;
      const std::size_t p = item - n_shapes;
      if (!is_shape && maps_[p]) {
        const double until = maps_[p]->free_until(qa, dq, t);
        if (until > t) {  // free on [t, until]: every grid point before until * n
          next[item] =
              until >= 1.0 ? n + 1 : std::max(k + 1, static_cast<long>(std::floor(until * static_cast<double>(n))));
          next[item] = snapped(item, next[item]);
          after = std::min(after, next[item]);
          if (counts) ++counts->map_crossings;
          continue;
        }
      }
      const double moving =
          is_shape ? travel[static_cast<Eigen::Index>(item)] : pair_travel[static_cast<Eigen::Index>(p)];
      // Strides proved free by a clearance c: no point moves c in fewer than c n / moving strides.
      const auto strides_free = [&](double c) {
        if (c <= kMargin) return 0.0;
        return moving > 0.0 ? (c - kMargin) * static_cast<double>(n) / moving : std::numeric_limits<double>::infinity();
      };
      double free = strides_free(is_shape ? collision_->shape_bound(static_cast<int>(item), frames)
                                          : collision_->pair_bound(pairs[p].first, pairs[p].second, frames));
      if (free < kRefine) {  // the convex proxies' distance (FCL), dearer and tighter
        if (counts) ++counts->distance_queries;
        free = std::max(free,
                        strides_free(is_shape ? collision_->shape_clearance(static_cast<int>(item), frames)
                                              : collision_->pair_clearance(pairs[p].first, pairs[p].second, frames)));
      }
      if (free <= 0.0) {  // the bounds cannot tell: the exact test, at this grid point
        if (counts) ++counts->exact_checks;
        const bool hit = is_shape ? collision_->shape_collides(static_cast<int>(item), frames)
                                  : collision_->shapes_touch(pairs[p].first, pairs[p].second, frames);
        if (hit) return true;
        if (moving == 0.0) free = std::numeric_limits<double>::infinity();  // it stays where it is, free
      }
      // Free on [t_k, t_k + free / n): every grid point before k + free is proved free.
      const double step = std::ceil(free * (1.0 - 1e-12));
      next[item] = step > static_cast<double>(n + 1 - k) ? n + 1 : k + std::max(1L, static_cast<long>(step));
      next[item] = snapped(item, next[item]);
      after = std::min(after, next[item]);
    }
    k = after;
  }
  return false;
}

}  // namespace sensorplan
