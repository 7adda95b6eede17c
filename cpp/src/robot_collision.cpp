#include "sensorplan/robot_collision.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "detail/fcl_shape.hpp"
#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

using detail::make_shape;

using Geometry = fcl::CollisionGeometry<double>;
using GeometryPtr = std::shared_ptr<const Geometry>;

// A lower bound on the distance between two convex shapes (0 when they touch), from FCL's distance
// made certain: libccd's GJK stops within a tolerance of the distance, from above, so its value may
// exceed the distance (by 1.5 mm, once seen); the gap between the shapes' extents along its nearest
// points' offset, by their support functions (sa, sb: the same shapes, posed as tf_a and tf_b), is
// a lower bound whatever that offset (a plane normal to it separates them by as much), and the
// distance itself where GJK converged.
double distance(const Geometry& a, const Eigen::Isometry3d& tf_a, const PosedSupport& sa, const Geometry& b,
                const Eigen::Isometry3d& tf_b, const PosedSupport& sb) {
  fcl::DistanceRequestd request;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  request.enable_nearest_points = true;
  fcl::DistanceResultd result;
  const double d = fcl::distance(&a, tf_a, &b, tf_b, request, result);
  if (!(d > 0.0)) return 0.0;
  const Eigen::Vector3d offset = result.nearest_points[1] - result.nearest_points[0];
  const double n = offset.norm();
  if (!(n > 0.0)) return 0.0;
  const Eigen::Vector3d u = offset / n;
  const double gap = std::abs(u.dot(sb.centre - sa.centre)) - support(sa, u) - support(sb, u);
  return std::clamp(gap, 0.0, d);
}

PosedSupport posed(const SupportShape& shape, const Eigen::Isometry3d& pose) {
  return {&shape, pose.translation(), pose.linear()};
}

bool collide(const Geometry& a, const Eigen::Isometry3d& tf_a, const Geometry& b, const Eigen::Isometry3d& tf_b) {
  // The libccd solver: FCL's own GJK (GST_INDEP) misses contacts of thin shapes (DESIGN §3).
  fcl::CollisionRequestd request(1, false);
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::CollisionResultd result;
  return fcl::collide(&a, tf_a, &b, tf_b, request, result) > 0;
}

GeometryPtr shape_geometry(const CollisionShape& s, std::map<std::string, GeometryPtr>& mesh_cache) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto bad = [&](const char* what) {
    SENSORPLAN_THROW(InvalidArgument, "collision shape of link '", s.link_name, "': ", what, ", got (",
                     s.size.transpose(), ")");
  };
  switch (s.kind) {
    case CollisionShape::Kind::Box:
      if (!(positive(s.size.x()) && positive(s.size.y()) && positive(s.size.z()))) bad("box sizes must be > 0");
      return make_shape(fcl::Boxd(s.size));
    case CollisionShape::Kind::Cylinder:
      if (!(positive(s.size.x()) && positive(s.size.y()))) bad("cylinder radius and length must be > 0");
      return make_shape(fcl::Cylinderd(s.size.x(), s.size.y()));
    case CollisionShape::Kind::Sphere:
      if (!positive(s.size.x())) bad("sphere radius must be > 0");
      return make_shape(fcl::Sphered(s.size.x()));
    case CollisionShape::Kind::Mesh: {
      std::ostringstream key;
      key.precision(17);
      key << s.mesh_path << '|' << s.size.transpose();
      auto& cached = mesh_cache[key.str()];
      if (!cached) cached = Mesh::load(s.mesh_path, s.size).collision_geometry();
      return cached;
    }
  }
  bad("unknown kind");
  return nullptr;
}
Eigen::AlignedBox3d mesh_bounds(const std::string& path, const Eigen::Vector3d& scale,
                                std::map<std::string, Eigen::AlignedBox3d>& cache) {
  std::ostringstream key;
  key.precision(17);
  key << path << '|' << scale.transpose();
  const auto it = cache.find(key.str());
  if (it != cache.end()) return it->second;
  return cache[key.str()] = Mesh::load(path, scale).bounds();
}

// Distance between segments [p1, q1] and [p2, q2] (Ericson, Real-Time Collision Detection, 5.1.9);
// the closest points' offset (from the first segment's to the second's) in `offset` when given.
double segment_distance(const Eigen::Vector3d& p1, const Eigen::Vector3d& q1, const Eigen::Vector3d& p2,
                        const Eigen::Vector3d& q2, Eigen::Vector3d* offset = nullptr) {
  const Eigen::Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  double s = 0.0, t = 0.0;
  if (a <= 1e-18 && e <= 1e-18) {
    if (offset) *offset = -r;
    return r.norm();
  }
  if (a <= 1e-18) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= 1e-18) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 1e-18 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  const Eigen::Vector3d between = (p2 + t * d2) - (p1 + s * d1);
  if (offset) *offset = between;
  return between.norm();
}

}  // namespace

RobotCollision::RobotCollision(const std::vector<CollisionShape>& shapes, int num_links, const Scene& scene,
                               const Eigen::Isometry3d& base_pose, const RobotCollisionOptions& options)
    : num_links_(num_links), base_pose_(base_pose), object_(scene.object()), environment_(scene.environment()) {
  if (num_links <= 0) SENSORPLAN_THROW(InvalidArgument, "robot collision: num_links must be > 0, got ", num_links);
  if (!base_pose.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "robot base pose must be finite");
  std::map<std::string, GeometryPtr> mesh_cache;
  std::map<std::string, Eigen::AlignedBox3d> bounds_cache;
  const Eigen::AlignedBox3d object_bounds = object_.bounds();
  object_box_bounds_ = object_bounds;
  object_box_ = make_shape(fcl::Boxd(object_bounds.sizes().cwiseMax(1e-9)));
  object_box_pose_ = Eigen::Isometry3d(Eigen::Translation3d(object_bounds.center()));
  object_box_support_.kind = SupportShape::Kind::Box;
  object_box_support_.half = 0.5 * object_bounds.sizes().cwiseMax(1e-9);
  for (const auto& solid : environment_.solids()) {
    SupportShape box;  // (a box solid's; the table plane is not asked for)
    box.kind = SupportShape::Kind::Box;
    if (const auto* b = dynamic_cast<const fcl::Boxd*>(solid.geometry.get())) box.half = 0.5 * b->side;
    solid_supports_.push_back(box);
  }
  for (const auto& s : shapes) {
    if (s.link < 0 || s.link >= num_links) {
      SENSORPLAN_THROW(InvalidArgument, "collision shape of link '", s.link_name, "': link index ", s.link,
                       " out of range [0, ", num_links, ")");
    }
    if (!s.origin.matrix().allFinite()) {
      SENSORPLAN_THROW(InvalidArgument, "collision shape of link '", s.link_name, "': origin must be finite");
    }
    const bool may_touch = std::find(options.table_contact_links.begin(), options.table_contact_links.end(), s.link) !=
                           options.table_contact_links.end();
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    double radius = 0.0;
    switch (s.kind) {
      case CollisionShape::Kind::Box:
        radius = 0.5 * s.size.norm();
        break;
      case CollisionShape::Kind::Cylinder:
        radius = std::hypot(s.size.x(), 0.5 * s.size.y());
        break;
      case CollisionShape::Kind::Sphere:
        radius = s.size.x();
        break;
      case CollisionShape::Kind::Mesh:
        break;
    }
    auto geometry = shape_geometry(s, mesh_cache);
    GeometryPtr proxy = geometry;
    Eigen::Isometry3d proxy_origin = s.origin;
    if (s.kind == CollisionShape::Kind::Mesh) {
      const Eigen::AlignedBox3d box = mesh_bounds(s.mesh_path, s.size, bounds_cache);
      centre = box.center();
      radius = 0.5 * box.diagonal().norm();
      proxy = make_shape(fcl::Boxd(box.sizes().cwiseMax(1e-9)));
      proxy_origin = s.origin * Eigen::Translation3d(centre);
    }
    // The capsule: along a cylinder's axis, or a box's (or a mesh's bounding box's) longest side.
    Eigen::Vector3d half = Eigen::Vector3d::Zero();
    double capsule_radius = radius;
    if (s.kind == CollisionShape::Kind::Cylinder) {
      half = Eigen::Vector3d(0, 0, 0.5 * s.size.y());
      capsule_radius = s.size.x();
    } else if (s.kind == CollisionShape::Kind::Box || s.kind == CollisionShape::Kind::Mesh) {
      const Eigen::Vector3d sides =
          s.kind == CollisionShape::Kind::Box ? s.size : mesh_bounds(s.mesh_path, s.size, bounds_cache).sizes();
      Eigen::Index axis = 0;
      sides.maxCoeff(&axis);
      half[axis] = 0.5 * sides[axis];
      Eigen::Vector3d rest = 0.5 * sides;
      rest[axis] = 0.0;
      capsule_radius = rest.norm();
    }
    const Eigen::Isometry3d capsule_frame =
        s.kind == CollisionShape::Kind::Mesh ? proxy_origin : s.origin;  // a mesh's box is centred off its origin
    SupportShape support;  // the proxy's: the primitive, or the mesh's bounding box
    switch (s.kind) {
      case CollisionShape::Kind::Sphere:
        support.half = Eigen::Vector3d(s.size.x(), 0.0, 0.0);
        break;
      case CollisionShape::Kind::Cylinder:
        support.kind = SupportShape::Kind::Cylinder;
        support.half = Eigen::Vector3d(s.size.x(), 0.5 * s.size.y(), 0.0);
        break;
      case CollisionShape::Kind::Box:
        support.kind = SupportShape::Kind::Box;
        support.half = 0.5 * s.size;
        break;
      case CollisionShape::Kind::Mesh:
        support.kind = SupportShape::Kind::Box;
        support.half = 0.5 * mesh_bounds(s.mesh_path, s.size, bounds_cache).sizes().cwiseMax(1e-9);
        break;
    }
    shapes_.push_back({geometry, s.origin, s.link, may_touch, s.link_name, s.origin * centre, radius, proxy,
                       proxy_origin, capsule_frame * half, capsule_frame * (-half), capsule_radius, support});
  }
}

RobotCollision::RobotCollision(const Robot& robot, const Scene& scene, const Eigen::Isometry3d& base_pose,
                               const RobotCollisionOptions& options)
    : RobotCollision(robot.collision_shapes(), static_cast<int>(robot.link_names().size()), scene, base_pose, options) {
}

std::optional<RobotContact> RobotCollision::first_contact(const std::vector<Eigen::Isometry3d>& link_frames) const {
  return contact(link_frames, false);
}

void RobotCollision::set_pairs_apart(std::vector<char> apart, Eigen::VectorXd lower, Eigen::VectorXd upper) {
  if (apart.size() != self_pairs_.size() || lower.size() != upper.size()) {
    SENSORPLAN_THROW(InvalidArgument, "robot collision: ", apart.size(), " pairs apart for ", self_pairs_.size(),
                     " self pairs, or limits of different sizes");
  }
  pairs_apart_ = std::move(apart);
  apart_lower_ = std::move(lower);
  apart_upper_ = std::move(upper);
}

bool RobotCollision::in_collision(const std::vector<Eigen::Isometry3d>& link_frames, const Eigen::VectorXd& q) const {
  bool within = !pairs_apart_.empty() && q.size() == apart_lower_.size();
  for (Eigen::Index j = 0; within && j < q.size(); ++j) within = q[j] >= apart_lower_[j] && q[j] <= apart_upper_[j];
  return collides(link_frames, within);
}

bool RobotCollision::pair_touches(std::size_t p, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const auto [a, b] = self_pairs_[p];
  // The bounding spheres alone, then with the capsules (pair_bound), then the support bound
  // (pair_support_bound; the parts computed once): apart by more than the margin they cannot touch
  // (FCL only where they might).
  const Shape& sa = shapes_[static_cast<std::size_t>(a)];
  const Shape& sb = shapes_[static_cast<std::size_t>(b)];
  const Eigen::Isometry3d& fa = link_frames[static_cast<std::size_t>(sa.link)];
  const Eigen::Isometry3d& fb = link_frames[static_cast<std::size_t>(sb.link)];
  const Eigen::Vector3d ca = fa * sa.sphere_center;
  const Eigen::Vector3d cb = fb * sb.sphere_center;
  const double reach = sa.sphere_radius + sb.sphere_radius + kClearanceMargin;
  if ((ca - cb).squaredNorm() > reach * reach) return false;
  Eigen::Vector3d offset;
  const double capsules =
      segment_distance(fa * sa.capsule_a, fa * sa.capsule_b, fb * sb.capsule_a, fb * sb.capsule_b, &offset) -
      sa.capsule_radius - sb.capsule_radius;
  const double spheres = (ca - cb).norm() - sa.sphere_radius - sb.sphere_radius;
  if (std::max(spheres, capsules) > kClearanceMargin) return false;
  const Eigen::Isometry3d pa = fa * sa.proxy_origin, pb = fb * sb.proxy_origin;
  const PosedSupport ya{&sa.support, pa.translation(), pa.linear()}, yb{&sb.support, pb.translation(), pb.linear()};
  if (std::max({spheres, capsules, support_distance_bound(ya, yb, offset)}) > kClearanceMargin) return false;
  return shapes_touch(a, b, link_frames);
}

int RobotCollision::environment_contact(std::size_t k, const Eigen::Isometry3d& pose, const Geometry& object) const {
  const Shape& s = shapes_[k];
  if (collide(*s.geometry, pose, object, Eigen::Isometry3d::Identity())) return 0;
  const auto& solids = environment_.solids();
  for (std::size_t i = 0; i < solids.size(); ++i) {
    if (solids[i].is_table && s.may_touch_table) continue;
    if (collide(*s.geometry, pose, *solids[i].geometry, solids[i].pose)) return static_cast<int>(i) + 1;
  }
  return -1;
}

std::optional<RobotContact> RobotCollision::contact(const std::vector<Eigen::Isometry3d>& link_frames,
                                                    bool skip_apart) const {
  if (static_cast<int>(link_frames.size()) != num_links_) {
    SENSORPLAN_THROW(InvalidArgument, "robot collision: expected ", num_links_, " link frames, got ",
                     link_frames.size());
  }
  const Geometry& object = *object_.collision_geometry();
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const Shape& s = shapes_[k];
    const int hit =
        environment_contact(k, base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin, object);
    if (hit == 0) return RobotContact{static_cast<int>(k), s.link_name, "object"};
    if (hit > 0)
      return RobotContact{static_cast<int>(k), s.link_name,
                          environment_.solids()[static_cast<std::size_t>(hit - 1)].name};
  }
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    if (skip_apart && pairs_apart_[p]) continue;
    if (pair_touches(p, link_frames)) {
      const auto [a, b] = self_pairs_[p];
      return RobotContact{a, shapes_[static_cast<std::size_t>(a)].link_name,
                          "link " + shapes_[static_cast<std::size_t>(b)].link_name};
    }
  }
  // FCL reports surface crossings only: a shape wholly inside the object touches none of its
  // triangles. Its origin inside the object's box is rare, so the parity test costs little overall.
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const Shape& s = shapes_[k];
    const Eigen::Vector3d centre = base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin.translation();
    if (object_.contains(centre)) return RobotContact{static_cast<int>(k), s.link_name, "object"};
  }
  return std::nullopt;
}

bool RobotCollision::collides(const std::vector<Eigen::Isometry3d>& link_frames, bool skip_apart) const {
  if (static_cast<int>(link_frames.size()) != num_links_) {
    SENSORPLAN_THROW(InvalidArgument, "robot collision: expected ", num_links_, " link frames, got ",
                     link_frames.size());
  }
  // contact's tests in another order, for the answer alone: the self pairs first, whose bounds are
  // cheap and settle most of them, so that a view the arm itself blocks is refused before the
  // object's and the environment's FCL tests.
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    if (skip_apart && pairs_apart_[p]) continue;
    if (pair_touches(p, link_frames)) return true;
  }
  const Geometry& object = *object_.collision_geometry();
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const Shape& s = shapes_[k];
    if (environment_contact(k, base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin, object) >= 0)
      return true;
  }
  for (const Shape& s : shapes_) {
    if (object_.contains(base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin.translation()))
      return true;
  }
  return false;
}

void RobotCollision::set_self_pairs(std::vector<std::pair<int, int>> shape_pairs) {
  for (const auto& [a, b] : shape_pairs) {
    if (a < 0 || b < 0 || a >= num_shapes() || b >= num_shapes() || a == b) {
      SENSORPLAN_THROW(InvalidArgument, "robot collision: self pair (", a, ", ", b, ") is not two of the ",
                       num_shapes(), " shapes");
    }
  }
  self_pairs_ = std::move(shape_pairs);
  pairs_apart_.clear();
}

bool RobotCollision::built_from(int shape, const CollisionShape& c) const {
  const Shape& s = shapes_.at(static_cast<std::size_t>(shape));
  if (s.link != c.link || !(s.origin.matrix() == c.origin.matrix())) return false;
  const bool mesh = s.proxy != s.geometry;  // a mesh's proxy is its bounding box, a primitive's itself
  switch (c.kind) {
    case CollisionShape::Kind::Mesh:
      return mesh;
    case CollisionShape::Kind::Sphere:
      return !mesh && s.support.kind == SupportShape::Kind::Sphere && s.support.half.x() == c.size.x();
    case CollisionShape::Kind::Cylinder:
      return !mesh && s.support.kind == SupportShape::Kind::Cylinder && s.support.half.x() == c.size.x() &&
             s.support.half.y() == 0.5 * c.size.y();
    case CollisionShape::Kind::Box:
      return !mesh && s.support.kind == SupportShape::Kind::Box && s.support.half == 0.5 * c.size;
  }
  return false;
}

bool RobotCollision::shapes_touch(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& sa = shapes_.at(static_cast<std::size_t>(a));
  const Shape& sb = shapes_.at(static_cast<std::size_t>(b));
  return collide(*sa.geometry, link_frames.at(static_cast<std::size_t>(sa.link)) * sa.origin, *sb.geometry,
                 link_frames.at(static_cast<std::size_t>(sb.link)) * sb.origin);
}

bool RobotCollision::shape_collides(int shape, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& s = shapes_.at(static_cast<std::size_t>(shape));
  const Eigen::Isometry3d& frame = link_frames.at(static_cast<std::size_t>(s.link));
  const Eigen::Isometry3d pose = base_pose_ * frame * s.origin;
  if (collide(*s.geometry, pose, *object_.collision_geometry(), Eigen::Isometry3d::Identity())) return true;
  for (const auto& solid : environment_.solids()) {
    if (solid.is_table && s.may_touch_table) continue;
    if (collide(*s.geometry, pose, *solid.geometry, solid.pose)) return true;
  }
  return object_.contains(base_pose_ * frame * s.origin.translation());
}

void RobotCollision::clearance_bounds(const std::vector<Eigen::Isometry3d>& link_frames,
                                      std::vector<double>& shape_clearance, std::vector<double>& pair_clearance) const {
  if (static_cast<int>(link_frames.size()) != num_links_) {
    SENSORPLAN_THROW(InvalidArgument, "robot collision: expected ", num_links_, " link frames, got ",
                     link_frames.size());
  }
  shape_clearance.resize(shapes_.size());
  for (std::size_t k = 0; k < shapes_.size(); ++k) shape_clearance[k] = shape_bound(static_cast<int>(k), link_frames);
  pair_clearance.resize(self_pairs_.size());
  for (std::size_t p = 0; p < self_pairs_.size(); ++p) {
    pair_clearance[p] = pair_bound(self_pairs_[p].first, self_pairs_[p].second, link_frames);
  }
}

double RobotCollision::shape_bound(int shape, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& s = shapes_.at(static_cast<std::size_t>(shape));
  const Eigen::AlignedBox3d& object_box = object_box_bounds_;
  const Eigen::Isometry3d& frame = link_frames.at(static_cast<std::size_t>(s.link));
  const Eigen::Vector3d c = base_pose_ * (frame * s.sphere_center);
  const Eigen::Vector3d pa = base_pose_ * (frame * s.capsule_a), pb = base_pose_ * (frame * s.capsule_b);
  // To a box: the better of the bounding sphere's distance and the capsule's gap along the box's axes.
  const auto to_box = [&](const Eigen::Vector3d& centre, const Eigen::Vector3d& size, const Eigen::Matrix3d& R) {
    const Eigen::Vector3d a = R.transpose() * (pa - centre), b = R.transpose() * (pb - centre);
    const Eigen::Vector3d h = 0.5 * size;
    const Eigen::Vector3d gap = (a.cwiseMin(b) - h).cwiseMax(-h - a.cwiseMax(b));
    const Eigen::Vector3d local_c = R.transpose() * (c - centre);
    const double sphere = (local_c.cwiseAbs() - h).cwiseMax(0.0).norm() - s.sphere_radius;
    return std::max(sphere, gap.maxCoeff() - s.capsule_radius);
  };
  double d = to_box(object_box.center(), object_box.sizes(), Eigen::Matrix3d::Identity());
  if (!s.may_touch_table) {
    if (environment_.table_height()) {
      d = std::min(d, std::min(pa.z(), pb.z()) - s.capsule_radius - *environment_.table_height());
    }
    if (environment_.table_box()) {
      const Box& t = *environment_.table_box();
      d = std::min(d, to_box(t.center, t.size, t.rotation));
    }
  }
  for (const Box& b : environment_.obstacles()) d = std::min(d, to_box(b.center, b.size, b.rotation));
  return d;
}

double RobotCollision::pair_bound(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames,
                                  Eigen::Vector3d* offset) const {
  const Shape& sa = shapes_.at(static_cast<std::size_t>(a));
  const Shape& sb = shapes_.at(static_cast<std::size_t>(b));
  const Eigen::Isometry3d& fa = link_frames.at(static_cast<std::size_t>(sa.link));
  const Eigen::Isometry3d& fb = link_frames.at(static_cast<std::size_t>(sb.link));
  const double spheres = (fa * sa.sphere_center - fb * sb.sphere_center).norm() - sa.sphere_radius - sb.sphere_radius;
  const double capsules =
      segment_distance(fa * sa.capsule_a, fa * sa.capsule_b, fb * sb.capsule_a, fb * sb.capsule_b, offset) -
      sa.capsule_radius - sb.capsule_radius;
  return std::max(spheres, capsules);  // both are lower bounds
}

double RobotCollision::pair_support_bound(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames, double bound,
                                          const Eigen::Vector3d& offset) const {
  const Shape& sa = shapes_.at(static_cast<std::size_t>(a));
  const Shape& sb = shapes_.at(static_cast<std::size_t>(b));
  const Eigen::Isometry3d pa = link_frames.at(static_cast<std::size_t>(sa.link)) * sa.proxy_origin;
  const Eigen::Isometry3d pb = link_frames.at(static_cast<std::size_t>(sb.link)) * sb.proxy_origin;
  const PosedSupport ya{&sa.support, pa.translation(), pa.linear()}, yb{&sb.support, pb.translation(), pb.linear()};
  return std::max(bound, support_distance_bound(ya, yb, offset));
}

double RobotCollision::pair_support_bound(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& sa = shapes_.at(static_cast<std::size_t>(a));
  const Shape& sb = shapes_.at(static_cast<std::size_t>(b));
  const Eigen::Isometry3d& fa = link_frames.at(static_cast<std::size_t>(sa.link));
  const Eigen::Isometry3d& fb = link_frames.at(static_cast<std::size_t>(sb.link));
  Eigen::Vector3d offset;
  const double capsules =
      segment_distance(fa * sa.capsule_a, fa * sa.capsule_b, fb * sb.capsule_a, fb * sb.capsule_b, &offset) -
      sa.capsule_radius - sb.capsule_radius;
  const double spheres = (fa * sa.sphere_center - fb * sb.sphere_center).norm() - sa.sphere_radius - sb.sphere_radius;
  const Eigen::Isometry3d pa = fa * sa.proxy_origin, pb = fb * sb.proxy_origin;
  const PosedSupport ya{&sa.support, pa.translation(), pa.linear()}, yb{&sb.support, pb.translation(), pb.linear()};
  return std::max({spheres, capsules, support_distance_bound(ya, yb, offset)});
}

std::string RobotCollision::shape_key(int shape) const {
  const Shape& s = shapes_.at(static_cast<std::size_t>(shape));
  std::ostringstream key;
  key.precision(17);
  key << s.link << ',' << s.sphere_center.transpose() << ',' << s.sphere_radius << ',' << s.capsule_a.transpose() << ','
      << s.capsule_b.transpose() << ',' << s.capsule_radius << ',' << static_cast<int>(s.support.kind) << ','
      << s.support.half.transpose();
  for (int i = 0; i < 16; ++i) key << ',' << s.proxy_origin.matrix().data()[i];
  return key.str();
}

double RobotCollision::shape_clearance(int shape, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& s = shapes_.at(static_cast<std::size_t>(shape));
  const Eigen::Isometry3d pose = base_pose_ * link_frames.at(static_cast<std::size_t>(s.link)) * s.proxy_origin;
  const PosedSupport support = posed(s.support, pose);
  double d =
      distance(*s.proxy, pose, support, *object_box_, object_box_pose_, posed(object_box_support_, object_box_pose_));
  const auto& solids = environment_.solids();
  for (std::size_t k = 0; k < solids.size(); ++k) {
    const auto& solid = solids[k];
    if (solid.is_table && s.may_touch_table) continue;
    if (solid.is_table && environment_.table_height()) {  // the plane: by the bounding sphere
      const Eigen::Vector3d c = base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.sphere_center;
      d = std::min(d, c.z() - *environment_.table_height() - s.sphere_radius);
      continue;
    }
    d = std::min(d,
                 distance(*s.proxy, pose, support, *solid.geometry, solid.pose, posed(solid_supports_[k], solid.pose)));
  }
  return d;
}

double RobotCollision::pair_clearance(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& sa = shapes_.at(static_cast<std::size_t>(a));
  const Shape& sb = shapes_.at(static_cast<std::size_t>(b));
  const Eigen::Isometry3d pa = link_frames.at(static_cast<std::size_t>(sa.link)) * sa.proxy_origin;
  const Eigen::Isometry3d pb = link_frames.at(static_cast<std::size_t>(sb.link)) * sb.proxy_origin;
  return distance(*sa.proxy, pa, posed(sa.support, pa), *sb.proxy, pb, posed(sb.support, pb));
}

bool RobotCollision::in_collision(const std::vector<Eigen::Isometry3d>& link_frames) const {
  return collides(link_frames, false);
}

}  // namespace sensorplan
