#include "sensorplan/path_collision.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>
#include <utility>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {
// Where the cheap bounds (spheres, capsules) prove less than this many grid strides free, the dearer
// FCL distance between convex proxies is asked for a longer stretch.
constexpr double kRefine = 4.0;
constexpr double kMargin = kClearanceMargin;
std::atomic<std::uint64_t> path_collision_count{0};
}  // namespace

PathCollision::PathCollision(const Robot& robot, const RobotCollision& collision, const PathCheckOptions& options)
    : collision_(&collision), options_(options), id_(++path_collision_count) {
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
  // The robot's shapes tell which are symmetric about a joint's axis: only where the collision
  // geometry's shape was built from the robot's (the same kind, size and pose).
  const auto& shapes = robot.collision_shapes();
  std::vector<char> same_shape(static_cast<std::size_t>(collision.num_shapes()), 0);
  for (int s = 0; s < collision.num_shapes() && static_cast<std::size_t>(s) < shapes.size(); ++s)
    same_shape[static_cast<std::size_t>(s)] = collision.built_from(s, shapes[static_cast<std::size_t>(s)]);
  const auto symmetric_about = [&](int shape, const KDL::Joint& kdl_joint) {
    if (!same_shape[static_cast<std::size_t>(shape)] || kdl_joint.getType() == KDL::Joint::None) return false;
    const CollisionShape& c = shapes[static_cast<std::size_t>(shape)];
    const KDL::Vector ka = kdl_joint.JointAxis(), ko = kdl_joint.JointOrigin();
    const Eigen::Vector3d axis = Eigen::Vector3d(ka.x(), ka.y(), ka.z()).normalized();
    const Eigen::Vector3d o(ko.x(), ko.y(), ko.z());
    const Eigen::Vector3d off = c.origin.translation() - o;
    const bool centred = (off - off.dot(axis) * axis).norm() < 1e-9;
    const bool revolute = kdl_joint.getType() == KDL::Joint::RotAxis || kdl_joint.getType() == KDL::Joint::RotX ||
                          kdl_joint.getType() == KDL::Joint::RotY || kdl_joint.getType() == KDL::Joint::RotZ;
    if (!centred || !revolute) return false;
    if (c.kind == CollisionShape::Kind::Sphere) return true;
    return c.kind == CollisionShape::Kind::Cylinder && c.origin.linear().col(2).cross(axis).norm() < 1e-9;
  };
  // Whether a shape is symmetric about the axis of the joint that moves its own link (the segment just
  // before it): turning that joint leaves the shape where it is as a set (a sphere centred on the axis,
  // a cylinder along it: the PUMA's forearm and wrist cylinders about their roll axes), so its distance
  // to a shape before it does not depend on that joint. The axis in the link's frame is the same at
  // any joint value (the joint turns about it): the segment's tip frame at q = 0 maps it there.
  const auto symmetric_about_own = [&](int shape) {
    const int link = collision.shape_link(shape);
    if (link < 1) return false;
    const KDL::Segment& seg = segments[static_cast<std::size_t>(link - 1)];
    if (!same_shape[static_cast<std::size_t>(shape)] || joint_of[static_cast<std::size_t>(link - 1)] < 0) return false;
    const KDL::Joint& kdl_joint = seg.getJoint();
    const bool revolute = kdl_joint.getType() == KDL::Joint::RotAxis || kdl_joint.getType() == KDL::Joint::RotX ||
                          kdl_joint.getType() == KDL::Joint::RotY || kdl_joint.getType() == KDL::Joint::RotZ;
    if (!revolute) return false;
    const KDL::Frame tip = seg.pose(0.0).Inverse();
    const KDL::Vector ko = tip * kdl_joint.JointOrigin(), ka = tip.M * kdl_joint.JointAxis();
    const Eigen::Vector3d axis = Eigen::Vector3d(ka.x(), ka.y(), ka.z()).normalized();
    const Eigen::Vector3d o(ko.x(), ko.y(), ko.z());
    const CollisionShape& c = shapes[static_cast<std::size_t>(shape)];
    const Eigen::Vector3d off = c.origin.translation() - o;
    if ((off - off.dot(axis) * axis).norm() >= 1e-9) return false;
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
    // nearer; nor with the last when b is symmetric about that joint's axis (symmetric_about_own).
    const int first = collision.shape_link(a), last = collision.shape_link(b) - 1;
    const bool b_symmetric = symmetric_about_own(b);
    for (int i = first; i <= last; ++i) {
      const int joint = joint_of[static_cast<std::size_t>(i)];
      if (joint < 0) continue;
      if (i == first && symmetric_about(a, segments[static_cast<std::size_t>(i)].getJoint())) continue;
      if (i == last && b_symmetric) continue;
      pair_bounds_(static_cast<Eigen::Index>(p), joint) = motion_bounds_(b, joint);
    }
  }
  // The per-configuration motion bound's joints: a shape moves with every joint before its link; a
  // pair's later shape relative to the earlier one with those pair_bounds_ counts.
  for (std::size_t i = 0; i < segments.size(); ++i) {
    const KDL::Joint& jt = segments[i].getJoint();
    if (jt.getType() == KDL::Joint::None) continue;
    const KDL::Vector ko = jt.JointOrigin(), ka = jt.JointAxis();
    joints_.push_back({static_cast<int>(i), Eigen::Vector3d(ko.x(), ko.y(), ko.z()),
                       Eigen::Vector3d(ka.x(), ka.y(), ka.z()).normalized(),
                       types[static_cast<std::size_t>(joint_of[i])] == JointType::Prismatic});
  }
  for (int s = 0; s < collision.num_shapes(); ++s) {
    Item item{s,
              collision.shape_link(s),
              collision.shape_sphere_center(s),
              collision.shape_sphere_radius(s),
              collision.shape_capsule_a(s),
              collision.shape_capsule_b(s),
              collision.shape_capsule_radius(s),
              {}};
    for (int i = 0; i < collision.shape_link(s); ++i)
      if (joint_of[static_cast<std::size_t>(i)] >= 0) item.joints.push_back(joint_of[static_cast<std::size_t>(i)]);
    items_.push_back(std::move(item));
  }
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const int b =
        collision.shape_link(pairs[p].first) > collision.shape_link(pairs[p].second) ? pairs[p].first : pairs[p].second;
    Item item{b,
              collision.shape_link(b),
              collision.shape_sphere_center(b),
              collision.shape_sphere_radius(b),
              collision.shape_capsule_a(b),
              collision.shape_capsule_b(b),
              collision.shape_capsule_radius(b),
              {}};
    for (int jj = 0; jj < robot.dof(); ++jj)
      if (pair_bounds_(static_cast<Eigen::Index>(p), jj) > 0.0) item.joints.push_back(jj);
    items_.push_back(std::move(item));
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
    if (bounded) maps_[p] = cached_pair_map(robot, collision, a, b, joints, joints.size() == 1 ? 12 : 9);
  }
  apart_.assign(pairs.size(), 0);
  for (std::size_t p = 0; p < pairs.size(); ++p) apart_[p] = maps_[p] && maps_[p]->free_fraction() == 1.0;
}

void PathCollision::pose_axes(const std::vector<Eigen::Isometry3d>& frames, std::vector<Eigen::Vector3d>& origins,
                              std::vector<Eigen::Vector3d>& axes) const {
  origins.resize(joints_.size());
  axes.resize(joints_.size());
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const Eigen::Isometry3d& parent = frames[static_cast<std::size_t>(joints_[j].segment)];
    origins[j] = parent * joints_[j].origin;
    axes[j] = parent.linear() * joints_[j].axis;
  }
}

double PathCollision::reach(const Item& item, std::size_t j, const Eigen::Vector3d* ends,
                            const std::vector<Eigen::Vector3d>& origins,
                            const std::vector<Eigen::Vector3d>& axes) const {
  if (joints_[j].prismatic) return 0.0;
  const Eigen::Vector3d& o = origins[j];
  const double sphere = (ends[0] - o).cross(axes[j]).norm() + item.radius;
  const double capsule =
      std::sqrt(std::max((ends[1] - o).cross(axes[j]).squaredNorm(), (ends[2] - o).cross(axes[j]).squaredNorm())) +
      item.capsule_radius;
  return std::min(sphere, capsule);
}

void PathCollision::reaches(int shape, const std::vector<Eigen::Isometry3d>& frames,
                            const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& axes,
                            double* out) const {
  const Item& item = items_[static_cast<std::size_t>(shape)];  // a shape's item: every joint before its link
  const Eigen::Isometry3d& frame = frames[static_cast<std::size_t>(item.link)];
  const Eigen::Vector3d ends[3] = {frame * item.centre, frame * item.end_a, frame * item.end_b};
  for (const int j : item.joints) out[j] = reach(item, static_cast<std::size_t>(j), ends, origins, axes);
}

void PathCollision::coefficients(const Item& item, const Eigen::VectorXd& speed, const double* reach,
                                 std::vector<double>& a, std::vector<double>& b) const {
  a.resize(item.joints.size());
  b.resize(item.joints.size());
  for (std::size_t i = 0; i < item.joints.size(); ++i) {
    const auto j = static_cast<std::size_t>(item.joints[i]);
    const double s = speed[static_cast<Eigen::Index>(j)];
    const bool prismatic = joints_[j].prismatic;
    a[i] = prismatic ? s : s * reach[j];
    b[i] = prismatic ? 0.0 : s;
  }
}

namespace {
// The bound of motion_bound at tau from its coefficients: per joint, the last first,
// D <- D (1 + tau b_m) + tau a_m (a_m = |dq_m| r_m, b_m = |dq_m|; a prismatic joint's a_m = |dq_m|, b_m = 0).
double fold(const std::vector<double>& a, const std::vector<double>& b, double tau) {
  double d = 0.0;
  for (std::size_t i = a.size(); i-- > 0;) d += tau * (a[i] + b[i] * d);
  return d;
}

// The largest tau with fold(a, b, tau) <= room (infinite when nothing moves).
double span(const std::vector<double>& a, const std::vector<double>& b, double room) {
  if (!(room > 0.0)) return 0.0;
  // The bound is a polynomial in tau with coefficients >= 0 and none constant, so m(s tau) <= s m(tau)
  // for s <= 1: from tau0 where its linear part reaches room, tau0 room / m(tau0) keeps it <= room.
  double slope = 0.0;
  for (const double x : a) slope += x;
  if (!(slope > 0.0)) return std::numeric_limits<double>::infinity();
  const double tau0 = room / slope;
  const double m0 = fold(a, b, tau0);
  return m0 <= room ? tau0 : tau0 * (room / m0);
}
}  // namespace

double PathCollision::motion_bound(int item, const std::vector<Eigen::Isometry3d>& frames, const Eigen::VectorXd& dq,
                                   double tau) const {
  if (item < 0 || item >= num_items()) SENSORPLAN_THROW(InvalidArgument, "path check: no item ", item);
  std::vector<Eigen::Vector3d> origins, axes;
  pose_axes(frames, origins, axes);
  const Item& it = items_[static_cast<std::size_t>(item)];
  std::vector<double> reach(joints_.size(), 0.0), a, b;
  reaches(it.shape, frames, origins, axes, reach.data());
  coefficients(it, dq.cwiseAbs(), reach.data(), a, b);
  return fold(a, b, tau);
}

namespace {
// What a leg's check needs of one of its ends, kept per thread for the next legs from the same
// configuration (a plan's views are each the end of several legs; the same views recur from plan to
// plan): the link frames, and per item and shape the bounds, computed when first wanted (NaN: not yet).
struct LegEnd {
  std::uint64_t owner = 0;         // the PathCollision's id_ (0: empty)
  std::vector<std::uint64_t> key;  // the configuration's bits
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Eigen::Vector3d> origins, axes;  // the joints' axes (pose_axes)
  std::vector<double> bound;                   // per item: shape_bound or pair_bound
  std::vector<Eigen::Vector3d> offset;         // per item (pairs): pair_bound's capsules' offset
  std::vector<double> refined;                 // per item: pair_support_bound or shape_clearance
  std::vector<double> reach;                   // per shape and joint (< 0: not yet)
  std::vector<Eigen::Vector3d> ends;           // per shape: its sphere's centre and capsule's ends
  std::vector<char> reached;                   // per shape: whether ends is set
};
constexpr std::size_t kLegEnds = 512;  // the cache's slots (direct-mapped)

// The scratch space of a path check, one per thread, looked up once per call: a thread_local of a
// shared library is found by a call (__tls_get_addr), which the compiler repeats at every use of it
// within a function, but not through a function it cannot see into.
struct Scratch {
  // Per item (each shape against the object and the environment, then each self pair): the first
  // grid point not yet proved free. An item is visited only there.
  std::vector<long> next;
  // Per item: the last grid point not proved free from the leg's far end (those after it are).
  std::vector<long> last;
  std::vector<Eigen::Vector3d> origins, axes;
  std::vector<double> ca, cb;                        // an item's motion_bound coefficients
  std::vector<double> reach_of;                      // per shape and joint, here (< 0: not yet)
  std::vector<Eigen::Vector3d> ends_of;              // per shape: its sphere's centre and capsule's ends, here
  std::vector<char> reached;                         // per shape: whether those are set here
  std::vector<long> pending;                         // the grid points (<= n) where items are due
  std::vector<std::pair<long, std::size_t>> proved;  // the items visited here: proved up to
  Eigen::VectorXd q;                                 // the grid point's configuration
  std::vector<LegEnd> leg_ends = std::vector<LegEnd>(kLegEnds);
};
[[gnu::noinline]] Scratch& path_scratch() {
  thread_local Scratch scratch;
  return scratch;
}

std::uint64_t bits(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}
}  // namespace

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
  const std::size_t n_items = n_shapes + pairs.size();
  const std::size_t n_joints = joints_.size();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  Scratch& sc = path_scratch();
  std::vector<long>&next = sc.next, &last = sc.last;
  std::vector<double>&ca = sc.ca, &cb = sc.cb;
  std::vector<char>& reached = sc.reached;
  std::vector<long>& pending = sc.pending;
  std::vector<std::pair<long, std::size_t>>& proved = sc.proved;
  next.assign(n_items, 0);
  last.assign(n_items, n);
  sc.reach_of.resize(n_shapes * n_joints);
  sc.ends_of.resize(3 * n_shapes);
  // A self pair that its free map proves apart wherever its joints are within their limits is free
  // along the whole leg when both ends are (the limits are a box): not visited at all.
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    if (apart_[p] && maps_[p]->free_at(qa) && maps_[p]->free_at(qb)) {
      next[n_shapes + p] = n + 1;
      if (counts) ++counts->map_crossings;
    }
  }
  const Eigen::VectorXd speed = dq.cwiseAbs();
  const auto moving_of = [&](std::size_t item) {
    return item < n_shapes ? travel[static_cast<Eigen::Index>(item)]
                           : pair_travel[static_cast<Eigen::Index>(item - n_shapes)];
  };
  // Strides proved free by a clearance c of an item at a configuration (its link frames f, where the
  // joints' axes o, ax and the shapes' reaches and ends are computed when first wanted), counted up
  // to `room`: no point moves c in fewer than c n / D strides, D the better of two bounds on how far
  // the item moves: the arm's worst case (over the whole path) and the one from this configuration
  // (motion_bound).
  const auto strides_free = [&](double c, std::size_t item, double room, const std::vector<Eigen::Isometry3d>& f,
                                std::vector<Eigen::Vector3d>& o, std::vector<Eigen::Vector3d>& ax, bool& posed,
                                double* reach_base, Eigen::Vector3d* ends_base, char* reached_base) {
    if (c <= kMargin) return 0.0;
    const double moving = moving_of(item);
    double free_strides = moving > 0.0 ? (c - kMargin) * static_cast<double>(n) / moving : kInf;
    if (free_strides < room) {
      if (!posed) pose_axes(f, o, ax);
      posed = true;
      const Item& it = items_[item];
      const auto shape = static_cast<std::size_t>(it.shape);  // the moving shape's reaches, each computed once
      double* row = reach_base + shape * n_joints;
      Eigen::Vector3d* ends = ends_base + 3 * shape;
      if (!reached_base[shape]) {
        const Eigen::Isometry3d& frame = f[static_cast<std::size_t>(it.link)];
        ends[0] = frame * it.centre;
        ends[1] = frame * it.end_a;
        ends[2] = frame * it.end_b;
        std::fill(row, row + n_joints, -1.0);
        reached_base[shape] = 1;
      }
      for (const int j : it.joints)
        if (row[j] < 0.0) row[j] = reach(items_[shape], static_cast<std::size_t>(j), ends, o, ax);
      coefficients(it, speed, row, ca, cb);
      free_strides = std::max(free_strides, span(ca, cb, c - kMargin) * static_cast<double>(n));
    }
    return free_strides;
  };
  // A leg's end: from the thread's cache when the last legs had it (the same check, configuration).
  const auto leg_end = [&](const Eigen::VectorXd& q) -> LegEnd& {
    std::uint64_t h = id_ * 0x9E3779B97F4A7C15ULL;
    for (Eigen::Index i = 0; i < q.size(); ++i) h = (h ^ bits(q[i])) * 0x100000001B3ULL;
    LegEnd& e = sc.leg_ends[static_cast<std::size_t>((h ^ (h >> 29)) % kLegEnds)];
    bool same = e.owner == id_ && static_cast<Eigen::Index>(e.key.size()) == q.size();
    for (Eigen::Index i = 0; same && i < q.size(); ++i) same = e.key[static_cast<std::size_t>(i)] == bits(q[i]);
    if (!same) {
      e.owner = 0;  // stamped only once the entry is whole (link_frames may throw)
      solver.link_frames(q, e.frames);
      e.key.resize(static_cast<std::size_t>(q.size()));
      for (Eigen::Index i = 0; i < q.size(); ++i) e.key[static_cast<std::size_t>(i)] = bits(q[i]);
      if (counts) ++counts->samples;
      pose_axes(e.frames, e.origins, e.axes);
      e.bound.assign(n_items, nan);
      e.offset.resize(n_items);
      e.refined.assign(n_items, nan);
      e.reach.resize(n_shapes * n_joints);
      e.ends.resize(3 * n_shapes);
      e.reached.assign(n_shapes, 0);
      e.owner = id_;
    }
    return e;
  };
  // Strides proved free from a leg's end by the item's bounds there (the cheap one, then the tighter
  // where that proves fewer than kRefine strides), the way from it.
  const auto end_free = [&](LegEnd& e, std::size_t item) {
    const bool is_shape = item < n_shapes;
    const std::size_t p = item - n_shapes;
    double& bound = e.bound[item];
    if (std::isnan(bound))
      bound = is_shape ? collision_->shape_bound(static_cast<int>(item), e.frames)
                       : collision_->pair_bound(pairs[p].first, pairs[p].second, e.frames, &e.offset[item]);
    bool posed = true;
    const double room = static_cast<double>(n + 1);
    double free = strides_free(bound, item, room, e.frames, e.origins, e.axes, posed, e.reach.data(), e.ends.data(),
                               e.reached.data());
    if (free < kRefine) {
      double& refined = e.refined[item];
      if (std::isnan(refined)) {
        if (is_shape && counts) ++counts->distance_queries;
        refined =
            is_shape ? collision_->shape_clearance(static_cast<int>(item), e.frames)
                     : collision_->pair_support_bound(pairs[p].first, pairs[p].second, e.frames, bound, e.offset[item]);
      }
      free = std::max(free, strides_free(refined, item, room, e.frames, e.origins, e.axes, posed, e.reach.data(),
                                         e.ends.data(), e.reached.data()));
    }
    return free;
  };
  // The first end (k = 0): each item proved free up to next[item], or tested exactly there.
  {
    LegEnd& ea = leg_end(qa);
    for (std::size_t item = 0; item < n_items; ++item) {
      if (next[item] != 0) continue;
      const bool is_shape = item < n_shapes;
      const std::size_t p = item - n_shapes;
      if (!is_shape && maps_[p]) {
        const double until = maps_[p]->free_until(qa, dq, 0.0);
        if (until > 0.0) {  // free on [0, until]: every grid point before until * n
          next[item] =
              until >= 1.0 ? n + 1 : std::max(1L, static_cast<long>(std::floor(until * static_cast<double>(n))));
          if (counts) ++counts->map_crossings;
          continue;
        }
      }
      double free = end_free(ea, item);
      if (free <= 0.0) {  // the bounds cannot tell: the exact test, at this end
        if (counts) ++counts->exact_checks;
        const bool hit = is_shape ? collision_->shape_collides(static_cast<int>(item), ea.frames)
                                  : collision_->shapes_touch(pairs[p].first, pairs[p].second, ea.frames);
        if (hit) return true;
        if (moving_of(item) == 0.0) free = kInf;  // it stays where it is, free
      }
      const double step = std::ceil(free * (1.0 - 1e-12));
      next[item] = step > static_cast<double>(n + 1) ? n + 1 : std::max(1L, static_cast<long>(step));
    }
  }
  // The other end (k = n), for the items not yet proved to it: the grid points after last[item] are
  // proved free by the item's bounds there (or its free map, the line taken backwards). No exact test
  // here: the walk comes to it if it must.
  {
    LegEnd& eb = leg_end(qb);
    const Eigen::VectorXd back = -dq;
    for (std::size_t item = 0; item < n_items; ++item) {
      if (next[item] > n) continue;
      const bool is_shape = item < n_shapes;
      const std::size_t p = item - n_shapes;
      bool mapped = false;
      if (!is_shape && maps_[p]) {
        const double until = maps_[p]->free_until(qb, back, 0.0);
        if (until > 0.0) {  // free on [1 - until, 1]: the grid points after (1 - until) n (that one kept)
          last[item] =
              until >= 1.0 ? -1L : std::min(n, static_cast<long>(std::ceil((1.0 - until) * static_cast<double>(n))));
          if (counts) ++counts->map_crossings;
          mapped = true;
        }
      }
      if (!mapped) {
        const double free = end_free(eb, item);
        if (free > 0.0) {  // free on (t_n - free / n, t_n]
          const double step = std::ceil(free * (1.0 - 1e-12));
          last[item] = step > static_cast<double>(n) ? -1L : n - std::max(1L, static_cast<long>(step));
        }
      }
      if (next[item] > last[item]) next[item] = n + 1;
    }
  }
  // An item proved free up to `due` is looked at again there, or a little earlier (in the second
  // half of its free stretch) at a grid point where another item is due anyway: fewer grid points
  // visited, each one forward kinematics. The items visited at k are placed the nearest first.
  const auto place = [&](long k) {
    std::sort(pending.begin(), pending.end());
    std::sort(proved.begin(), proved.end());
    for (const auto& [due, item] : proved) {
      long at = due;
      if (due > k + 2) {
        const auto it = std::lower_bound(pending.begin(), pending.end(), due);  // the first >= due
        if (it != pending.begin() && *(it - 1) >= k + (due - k + 1) / 2) at = *(it - 1);
      }
      next[item] = at;
      if (at <= n) pending.insert(std::upper_bound(pending.begin(), pending.end(), at), at);
    }
  };
  pending.clear();
  proved.clear();
  for (std::size_t item = 0; item < n_items; ++item)
    if (next[item] <= n) proved.emplace_back(next[item], item);
  place(0);
  long k = pending.empty() ? n + 1 : pending.front();
  while (k <= n) {
    const double t = static_cast<double>(k) / static_cast<double>(n);
    sc.q.noalias() = qa + t * dq;  // (the same values as the expression's, without a temporary)
    solver.link_frames(sc.q, frames);
    if (counts) ++counts->samples;
    bool posed = false;  // the joint axes at this grid point, posed once when first wanted
    reached.assign(n_shapes, 0);
    pending.clear();
    proved.clear();
    const double room = static_cast<double>(n + 1 - k);
    for (std::size_t item = 0; item < n_items; ++item) {
      if (next[item] != k) {
        if (next[item] <= n) pending.push_back(next[item]);  // (those proved to the end are not due again)
        continue;
      }
      const bool is_shape = item < n_shapes;
      const std::size_t p = item - n_shapes;
      // Due again at `due`, or never when the far end's proof covers the rest.
      const auto prove = [&](long due) { proved.emplace_back(due > last[item] ? n + 1 : due, item); };
      if (!is_shape && maps_[p]) {
        const double until = maps_[p]->free_until(qa, dq, t);
        if (until > t) {  // free on [t, until]: every grid point before until * n
          prove(until >= 1.0 ? n + 1 : std::max(k + 1, static_cast<long>(std::floor(until * static_cast<double>(n)))));
          if (counts) ++counts->map_crossings;
          continue;
        }
      }
      const auto here = [&](double c) {
        return strides_free(c, item, room, frames, sc.origins, sc.axes, posed, sc.reach_of.data(), sc.ends_of.data(),
                            reached.data());
      };
      Eigen::Vector3d offset;  // a pair's capsules' closest points' offset, for the support bound
      const double bound = is_shape ? collision_->shape_bound(static_cast<int>(item), frames)
                                    : collision_->pair_bound(pairs[p].first, pairs[p].second, frames, &offset);
      double free = here(bound);
      if (free < kRefine && !is_shape)  // the proxies' support functions, tighter and still cheap
        free = std::max(free,
                        here(collision_->pair_support_bound(pairs[p].first, pairs[p].second, frames, bound, offset)));
      if (free < kRefine && is_shape) {  // the convex proxies' distance (FCL), dearer and tighter
        if (counts) ++counts->distance_queries;
        free = std::max(free, here(collision_->shape_clearance(static_cast<int>(item), frames)));
      }
      if (free <= 0.0) {  // the bounds cannot tell: the exact test, at this grid point
        if (counts) ++counts->exact_checks;
        const bool hit = is_shape ? collision_->shape_collides(static_cast<int>(item), frames)
                                  : collision_->shapes_touch(pairs[p].first, pairs[p].second, frames);
        if (hit) return true;
        if (moving_of(item) == 0.0) free = kInf;  // it stays where it is, free
      }
      // Free on [t_k, t_k + free / n): every grid point before k + free is proved free.
      const double step = std::ceil(free * (1.0 - 1e-12));
      prove(step > static_cast<double>(n + 1 - k) ? n + 1 : k + std::max(1L, static_cast<long>(step)));
    }
    place(k);
    k = pending.empty() ? n + 1 : pending.front();
  }
  return false;
}

}  // namespace sensorplan
