// The scene of the local restrictions (paper §4.2): the object mesh, its target features, the
// environment (table, obstacles), which features a camera sees (self-occlusion included) and whether
// the robot collides with the object or the environment. Collision and line of sight use FCL.
//
// Everything here is in the world frame, in metres; angles in degrees.
//
// Thread safety: Mesh, Features, Environment, Scene and RobotCollision are immutable after
// construction and every const member may be called from several threads at once. They share their
// FCL geometry (a BVHModel<OBB> built once per mesh) read-only, and each query builds its own small
// FCL state (the transforms) on the stack, through fcl::collide's geometry-and-transform form, so no
// FCL CollisionObject (which holds a mutable transform) is shared. Lines of sight only read the tree.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sensorplan/camera.hpp"
#include "sensorplan/kinematics.hpp"

namespace fcl {
template <typename S>
class CollisionGeometry;
}

namespace sensorplan {

// A triangle mesh with its FCL bounding-volume hierarchy. Cheap to copy (shared, immutable data).
class Mesh {
 public:
  // Validates the arrays: non-empty, finite coordinates, indices in [0, vertices). Degenerate
  // triangles (repeated indices, zero area) are dropped and counted; a mesh with none left is an
  // error. `source` names the data in error messages.
  Mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> faces,
       const std::string& source = "<arrays>");
  // STL, OBJ, PLY, DAE, ... through assimp, in the file's units (metres expected); `scale` multiplies
  // the coordinates (URDF mesh scale). Throws FileNotFound or ParseError naming the file.
  static Mesh load(const std::string& path, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

  const std::vector<Eigen::Vector3d>& vertices() const;
  const std::vector<Eigen::Vector3i>& faces() const;
  int num_triangles() const { return static_cast<int>(faces().size()); }
  int dropped_degenerate() const;  // degenerate triangles removed while building
  const std::string& source() const;
  Eigen::AlignedBox3d bounds() const;
  Eigen::Vector3d face_normal(int face) const;  // unit, by the right-hand rule on the vertex order
  double face_area(int face) const;
  double surface_area() const;
  // The same mesh with every vertex mapped by `pose` (e.g. the object placed in the world).
  Mesh transformed(const Eigen::Isometry3d& pose) const;

  // True when the segment origin -> target crosses the mesh, the last `end_epsilon` metres at the
  // target end excluded (so a target on the surface does not block itself). An exact segment test
  // down FCL's bounding-volume tree: segments passing within 1e-6 m of the surface are blocked too.
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double end_epsilon = 1e-4) const;
  // Inside the closed surface (ray parity, majority of three rays; the mesh should be watertight).
  bool contains(const Eigen::Vector3d& point) const;

  std::shared_ptr<const fcl::CollisionGeometry<double>> collision_geometry() const;

 private:
  struct Data;
  std::shared_ptr<const Data> data_;
};

// Target features: points on the object with outward unit normals.
struct Features {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  // unit

  // Checks equal sizes, finite values, non-zero normals, and normalises the normals. `source` names
  // the data in error messages.
  Features(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector3d> normals,
           const std::string& source = "<arrays>");
  Features() = default;
  int size() const { return static_cast<int>(points.size()); }
  Features transformed(const Eigen::Isometry3d& pose) const;

  // CSV rows "x,y,z,nx,ny,nz"; an optional header line, blank lines and '#' comments are skipped.
  // Throws FileNotFound or ParseError naming the file and line.
  static Features load_csv(const std::string& path);
  // `count` points drawn area-weighted on the mesh surface, at least `min_spacing` apart (dart
  // throwing), each with its face's normal. Deterministic for a seed. Throws InvalidArgument if the
  // spacing cannot be met.
  static Features sample(const Mesh& mesh, int count, double min_spacing, std::uint64_t seed);
};

// An oriented box obstacle: centre, full side lengths, orientation (box frame to world).
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  bool contains(const Eigen::Vector3d& p) const;
};

// The working environment: a table, either a plane z = table_height (solid below) or a box, and box
// obstacles. Validates finite values and positive box sizes.
class Environment {
 public:
  Environment() = default;
  Environment(std::optional<double> table_height, std::optional<Box> table_box, std::vector<Box> obstacles);

  const std::optional<double>& table_height() const { return table_height_; }
  const std::optional<Box>& table_box() const { return table_box_; }
  const std::vector<Box>& obstacles() const { return obstacles_; }
  // Below the table plane or inside the table box or an obstacle.
  bool contains(const Eigen::Vector3d& p) const;
  // The segment crosses the table or an obstacle (the last end_epsilon metres at the target excluded).
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double end_epsilon) const;

  // FCL geometry with its world pose; the table (if any) first.
  struct Solid {
    std::shared_ptr<const fcl::CollisionGeometry<double>> geometry;
    Eigen::Isometry3d pose;
    bool is_table;
    std::string name;
  };
  const std::vector<Solid>& solids() const { return solids_; }

 private:
  std::optional<double> table_height_;
  std::optional<Box> table_box_;
  std::vector<Box> obstacles_;
  std::vector<Solid> solids_;
};

struct VisibilityOptions {
  double max_incidence = 80.0;  // degrees, < 90 (Eq. 2 diverges at 90)
  double image_margin = 0.0;    // pixels kept free on every side of the image
  double end_epsilon = 1e-4;    // metres of the line of sight left out at the feature (see README)
  void validate() const;
};

// n cameras x m features, row-major (camera i, feature j at i * features + j).
struct VisibilityMatrix {
  int cameras = 0;
  int features = 0;
  std::vector<std::uint8_t> visible;
  std::vector<double> incidence;  // degrees, between the feature->camera ray and the normal
};

class Scene {
 public:
  Scene(Mesh object, Features features, Environment environment = {}, VisibilityOptions options = {});

  const Mesh& object() const { return object_; }
  const Features& features() const { return features_; }
  const Environment& environment() const { return environment_; }
  const VisibilityOptions& options() const { return options_; }

  // The segment is blocked by the object or the environment (target end excluded).
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target) const;
  // Where a camera cannot be: inside the object or inside the environment (below the table).
  bool position_blocked(const Eigen::Vector3d& p) const;
  // Incidence angle (degrees) of feature j seen from `eye`: between the ray to the eye and the normal.
  double incidence_angle(const Eigen::Vector3d& eye, int feature) const;
  // Feature visibility from one camera (§4.2): in front, inside the image with the margin, incidence
  // <= max_incidence (which implies facing the camera), and an unblocked line of sight, checked in
  // that order (cheap first). Writes features().size() entries to each output.
  void visibility(const Camera& camera, std::uint8_t* visible, double* incidence) const;
  bool visible(const Camera& camera, int feature) const;
  // The two halves of visibility, for callers that see the same position under several camera
  // rolls: what depends on the camera position only (incidence <= max_incidence and a clear line
  // of sight; `clear` and `incidence` get features().size() entries), and what depends on the
  // camera's orientation too (in front, inside the image with the margin). visible = both.
  void sight(const Eigen::Vector3d& eye, std::uint8_t* clear, double* incidence) const;
  bool in_view(const Camera& camera, int feature) const {
    const Eigen::Vector3d& p = features_.points[static_cast<std::size_t>(feature)];
    return camera.depth(p) > 0.0 && camera.in_image(camera.project(p), options_.image_margin);
  }
  // All cameras at once, in parallel (threads <= 0: all available).
  VisibilityMatrix visibility(const std::vector<Camera>& cameras, int threads = 0) const;

 private:
  double cos_incidence(const Eigen::Vector3d& eye, std::size_t k) const;
  bool sees(const Camera& camera, std::size_t k, double cos_incidence) const;
  std::size_t feature_index(int feature) const;  // throws unless in range

  Mesh object_;
  Features features_;
  Environment environment_;
  VisibilityOptions options_;
  double cos_max_incidence_;
};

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
  std::optional<RobotContact> first_contact(const std::vector<Eigen::Isometry3d>& link_frames) const;

 private:
  struct Shape {
    std::shared_ptr<const fcl::CollisionGeometry<double>> geometry;
    Eigen::Isometry3d origin;
    int link;
    bool may_touch_table;
    std::string link_name;
  };
  std::vector<Shape> shapes_;
  int num_links_;
  Eigen::Isometry3d base_pose_;
  Mesh object_;
  Environment environment_;
};

}  // namespace sensorplan
