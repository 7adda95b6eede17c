#include "sensorplan/robot_collision.hpp"

#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>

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
}  // namespace

RobotCollision::RobotCollision(const std::vector<CollisionShape>& shapes, int num_links, const Scene& scene,
                               const Eigen::Isometry3d& base_pose, const RobotCollisionOptions& options)
    : num_links_(num_links), base_pose_(base_pose), object_(scene.object()), environment_(scene.environment()) {
  if (num_links <= 0) SENSORPLAN_THROW(InvalidArgument, "robot collision: num_links must be > 0, got ", num_links);
  if (!base_pose.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "robot base pose must be finite");
  std::map<std::string, GeometryPtr> mesh_cache;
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
    shapes_.push_back({shape_geometry(s, mesh_cache), s.origin, s.link, may_touch, s.link_name});
  }
}

RobotCollision::RobotCollision(const Robot& robot, const Scene& scene, const Eigen::Isometry3d& base_pose,
                               const RobotCollisionOptions& options)
    : RobotCollision(robot.collision_shapes(), static_cast<int>(robot.link_names().size()), scene, base_pose, options) {
}

std::optional<RobotContact> RobotCollision::first_contact(const std::vector<Eigen::Isometry3d>& link_frames) const {
  if (static_cast<int>(link_frames.size()) != num_links_) {
    SENSORPLAN_THROW(InvalidArgument, "robot collision: expected ", num_links_, " link frames, got ",
                     link_frames.size());
  }
  const Geometry& object = *object_.collision_geometry();
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const Shape& s = shapes_[k];
    const Eigen::Isometry3d pose = base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin;
    if (collide(*s.geometry, pose, object, Eigen::Isometry3d::Identity())) {
      return RobotContact{static_cast<int>(k), s.link_name, "object"};
    }
    for (const auto& solid : environment_.solids()) {
      if (solid.is_table && s.may_touch_table) continue;
      if (collide(*s.geometry, pose, *solid.geometry, solid.pose)) {
        return RobotContact{static_cast<int>(k), s.link_name, solid.name};
      }
    }
  }
  for (const auto& [a, b] : self_pairs_) {
    if (shapes_touch(a, b, link_frames)) {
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

void RobotCollision::set_self_pairs(std::vector<std::pair<int, int>> shape_pairs) {
  for (const auto& [a, b] : shape_pairs) {
    if (a < 0 || b < 0 || a >= num_shapes() || b >= num_shapes() || a == b) {
      SENSORPLAN_THROW(InvalidArgument, "robot collision: self pair (", a, ", ", b, ") is not two of the ",
                       num_shapes(), " shapes");
    }
  }
  self_pairs_ = std::move(shape_pairs);
}

bool RobotCollision::shapes_touch(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const {
  const Shape& sa = shapes_.at(static_cast<std::size_t>(a));
  const Shape& sb = shapes_.at(static_cast<std::size_t>(b));
  return collide(*sa.geometry, link_frames.at(static_cast<std::size_t>(sa.link)) * sa.origin, *sb.geometry,
                 link_frames.at(static_cast<std::size_t>(sb.link)) * sb.origin);
}

bool RobotCollision::in_collision(const std::vector<Eigen::Isometry3d>& link_frames) const {
  return first_contact(link_frames).has_value();
}

}  // namespace sensorplan
