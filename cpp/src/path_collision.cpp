#include "sensorplan/path_collision.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {
// Where the cheap bounds (spheres, capsules) prove less than this many exact-check strides free, the
// dearer FCL distance between convex proxies is asked for a longer stretch.
constexpr double kRefine = 4.0;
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
}

bool PathCollision::collides(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, KinematicsSolver& solver,
                             std::vector<Eigen::Isometry3d>& frames, PathCheckCounts* counts) const {
  const Eigen::VectorXd dq = qb - qa;
  const Eigen::VectorXd travel = motion_bounds_ * dq.cwiseAbs();  // per shape, m over the whole path
  const double fastest = travel.size() ? travel.maxCoeff() : 0.0;
  const auto& pairs = collision_->self_pairs();
  const Eigen::VectorXd pair_travel = pair_bounds_ * dq.cwiseAbs();
  thread_local std::vector<double> shape_clearance, pair_clearance;
  const double min_step = fastest > 0.0 ? options_.resolution / fastest : 1.0;
  double t = 0.0;
  while (true) {
    const Eigen::VectorXd q = qa + t * dq;
    solver.link_frames(q, frames);
    collision_->clearance_bounds(frames, shape_clearance, pair_clearance);
    double step = std::numeric_limits<double>::infinity();
    // The bounding spheres first; where they allow less than min_step, the convex proxies' distance.
    for (Eigen::Index s = 0; s < travel.size() && step >= min_step; ++s) {
      double c = shape_clearance[static_cast<std::size_t>(s)];
      if (travel[s] > 0.0 ? c < kRefine * min_step * travel[s] : c <= 0.0) {
        c = std::max(c, collision_->shape_clearance(static_cast<int>(s), frames));
      }
      step = std::min(step, travel[s] > 0.0 ? c / travel[s] : (c <= 0.0 ? 0.0 : step));
    }
    for (std::size_t p = 0; p < pairs.size() && step >= min_step; ++p) {
      const double moving = pair_travel[static_cast<Eigen::Index>(p)];
      double c = pair_clearance[p];
      if (moving > 0.0 ? c < kRefine * min_step * moving : c <= 0.0) {
        c = std::max(c, collision_->pair_clearance(pairs[p].first, pairs[p].second, frames));
      }
      step = std::min(step, moving > 0.0 ? c / moving : (c <= 0.0 ? 0.0 : step));
    }
    if (counts) ++counts->samples;
    if (step < min_step) {
      if (counts) ++counts->exact_checks;
      if (collision_->in_collision(frames)) return true;
      step = min_step;
    }
    if (t >= 1.0) return false;
    t = std::min(1.0, t + step);
  }
}

}  // namespace sensorplan
