// Whether the robot collides with the object or the environment of a scene (paper §4.2), through
// FCL. In the world frame, in metres. Immutable after construction; const members may be called from
// several threads at once (each query builds its own FCL transforms on the stack).
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sensorplan/environment.hpp"
#include "sensorplan/mesh.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/scene.hpp"
#include "sensorplan/support_bound.hpp"

namespace fcl {
template <typename S>
class CollisionGeometry;
}

namespace sensorplan {

// A clearance lower bound proves two shapes apart only beyond this (m): room for the rounding of the
// bounds and of FCL's distances (the self-collision and path checks, and the viewpoint check's
// cheap bounds of the self pairs).
inline constexpr double kClearanceMargin = 1e-5;

struct RobotCollisionOptions {
  // Links allowed to touch the table: the base stands on it. Their contacts with the table are not
  // collisions; their contacts with the object and obstacles still are.
  std::vector<int> table_contact_links = {0};
};

// A contact found by RobotCollision::first_contact: which collision shape hit what.
struct RobotContact {
  int shape = -1;         // index into the collision shapes
  std::string link_name;  // the shape's link
  std::string obstacle;   // "object", "table" or "obstacle <k>"
};

// The robot's collision geometry against the object and the environment, posed by the link frames
// of a configuration (KinematicsSolver::link_frames, in the robot base frame) and the base's world
// pose. Built once; shapes of kind Mesh are loaded through assimp, each file once.
class RobotCollision {
 public:
  RobotCollision(const std::vector<CollisionShape>& shapes, int num_links, const Scene& scene,
                 const Eigen::Isometry3d& base_pose = Eigen::Isometry3d::Identity(),
                 const RobotCollisionOptions& options = {});
  RobotCollision(const Robot& robot, const Scene& scene,
                 const Eigen::Isometry3d& base_pose = Eigen::Isometry3d::Identity(),
                 const RobotCollisionOptions& options = {});

  int num_shapes() const { return static_cast<int>(shapes_.size()); }
  int num_links() const { return num_links_; }
  const Eigen::Isometry3d& base_pose() const { return base_pose_; }
  // Each shape against the object (its surface, then whether the shape's centre is inside it, since
  // FCL sees surface crossings only) and the environment's solids; the table is skipped for the
  // table_contact_links. Throws InvalidArgument unless there are num_links() frames.
  bool in_collision(const std::vector<Eigen::Isometry3d>& link_frames) const;
  // ... and, after those, the self-collision pairs (set_self_pairs): obstacle "link <name>".
  std::optional<RobotContact> first_contact(const std::vector<Eigen::Isometry3d>& link_frames) const;

  // Self-collision: the shape-index pairs checked against each other (self_collision.hpp). Set once,
  // before the object is used from several threads. Default: none.
  void set_self_pairs(std::vector<std::pair<int, int>> shape_pairs);
  const std::vector<std::pair<int, int>>& self_pairs() const { return self_pairs_; }
  // Self pairs proved apart at every configuration within some joint limits (a free map wholly
  // marked, pair_map.hpp), per self pair (self_pairs order), and those limits. Set once, after
  // set_self_pairs (which forgets them).
  void set_pairs_apart(std::vector<char> apart, Eigen::VectorXd lower, Eigen::VectorXd upper);
  // in_collision at the link frames of configuration q: the same answer, the pairs apart not looked
  // at when q is within their limits.
  bool in_collision(const std::vector<Eigen::Isometry3d>& link_frames, const Eigen::VectorXd& q) const;
  int shape_link(int shape) const { return shapes_.at(static_cast<std::size_t>(shape)).link; }
  // Whether the shape was built from c: the same link, origin, kind and size (of a mesh: the link,
  // the origin and that it is a mesh; its file is not kept).
  bool built_from(int shape, const CollisionShape& c) const;
  // Whether shapes a and b touch at these link frames (FCL, surfaces).
  bool shapes_touch(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const;
  // Whether one shape touches the object (its surface, or its origin inside it) or a solid of the
  // environment (the table skipped where the shape may touch it): in_collision's test for that shape
  // alone, so in_collision is the OR of this over the shapes and of shapes_touch over the self pairs.
  bool shape_collides(int shape, const std::vector<Eigen::Isometry3d>& link_frames) const;

  // A sphere holding the shape, in its link's frame (centre) and radius, m.
  const Eigen::Vector3d& shape_sphere_center(int shape) const { return shapes_.at(shape).sphere_center; }
  double shape_sphere_radius(int shape) const { return shapes_.at(shape).sphere_radius; }
  // A capsule holding the shape, in its link's frame: the segment's ends and the radius.
  const Eigen::Vector3d& shape_capsule_a(int shape) const { return shapes_.at(shape).capsule_a; }
  const Eigen::Vector3d& shape_capsule_b(int shape) const { return shapes_.at(shape).capsule_b; }
  double shape_capsule_radius(int shape) const { return shapes_.at(shape).capsule_radius; }
  // Lower bounds on distances at these frames, m (<= 0: the bound cannot tell them apart): per shape,
  // from its bounding sphere to the object's bounding box and the environment's solids (the table
  // skipped where the shape may touch it); per self pair (self_pairs order), between the two spheres.
  void clearance_bounds(const std::vector<Eigen::Isometry3d>& link_frames, std::vector<double>& shape_clearance,
                        std::vector<double>& pair_clearance) const;
  // Tighter (and dearer) lower bounds, by FCL's distance between convex proxies: the shape itself
  // (a primitive) or its mesh's bounding box, against the object's bounding box and the
  // environment's boxes (the table plane by the bounding sphere); and between two shapes' proxies.
  // Certain: FCL's GJK stops within a tolerance above the distance, so the value is the gap between
  // the two proxies' extents along its nearest points' offset (support functions), never above.
  double shape_clearance(int shape, const std::vector<Eigen::Isometry3d>& link_frames) const;
  double pair_clearance(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const;
  // The cheap lower bounds of clearance_bounds one at a time: of one shape against the object's box
  // and the environment; and for any two shapes: the better of their bounding
  // spheres' and their capsules' distances.
  double shape_bound(int shape, const std::vector<Eigen::Isometry3d>& link_frames) const;
  // (`offset`, when given: the capsules' closest points' offset, from a's to b's.)
  double pair_bound(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames,
                    Eigen::Vector3d* offset = nullptr) const;
  // Between pair_bound and pair_clearance in cost and tightness: the separation of the two shapes'
  // convex proxies along a few directions by their support functions (support_bound.hpp; the
  // capsules' closest points give the first direction), or pair_bound when that is better.
  double pair_support_bound(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames) const;
  // The same from pair_bound's value and offset at these frames (its parts not computed again).
  double pair_support_bound(int a, int b, const std::vector<Eigen::Isometry3d>& link_frames, double bound,
                            const Eigen::Vector3d& offset) const;
  // A text that identifies what the pair bounds see of a shape (its link, bounding sphere, capsule
  // and convex proxy), for caches of results that depend on it alone.
  std::string shape_key(int shape) const;

 private:
  // first_contact, the pairs apart skipped when skip_apart; and whether there is one (the same
  // tests, in an order for the answer alone: no contact built).
  std::optional<RobotContact> contact(const std::vector<Eigen::Isometry3d>& link_frames, bool skip_apart) const;
  bool collides(const std::vector<Eigen::Isometry3d>& link_frames, bool skip_apart) const;
  // Whether self pair p touches (its cheap bounds first, FCL where they cannot tell).
  bool pair_touches(std::size_t p, const std::vector<Eigen::Isometry3d>& link_frames) const;
  // Shape k, posed, against the object's surface (its geometry given: Mesh::collision_geometry
  // returns a shared pointer, counted at each call) and the environment's solids: 0 the object, 1 +
  // the solid's index (the table skipped where the shape may touch it), the first it touches; -1: none.
  int environment_contact(std::size_t k, const Eigen::Isometry3d& pose,
                          const fcl::CollisionGeometry<double>& object) const;
  struct Shape {
    std::shared_ptr<const fcl::CollisionGeometry<double>> geometry;
    Eigen::Isometry3d origin;
    int link;
    bool may_touch_table;
    std::string link_name;
    Eigen::Vector3d sphere_center;  // in the link frame
    double sphere_radius;
    std::shared_ptr<const fcl::CollisionGeometry<double>> proxy;  // convex: the primitive or the mesh's box
    Eigen::Isometry3d proxy_origin;                               // in the link frame
    // A capsule holding the shape, for self pairs: segment ends in the link frame, radius.
    Eigen::Vector3d capsule_a, capsule_b;
    double capsule_radius;
    SupportShape support;  // the proxy's, posed by the link frame times proxy_origin
  };
  std::shared_ptr<const fcl::CollisionGeometry<double>> object_box_;
  Eigen::Isometry3d object_box_pose_ = Eigen::Isometry3d::Identity();
  Eigen::AlignedBox3d object_box_bounds_;
  SupportShape object_box_support_;           // the object's box, about its centre
  std::vector<SupportShape> solid_supports_;  // per solid of the environment: a box's (the plane: unused)
  std::vector<Shape> shapes_;
  std::vector<std::pair<int, int>> self_pairs_;
  std::vector<char> pairs_apart_;  // set_pairs_apart's (empty: none)
  Eigen::VectorXd apart_lower_, apart_upper_;
  int num_links_;
  Eigen::Isometry3d base_pose_;
  Mesh object_;
  Environment environment_;
};

}  // namespace sensorplan
