// The scene of the local restrictions (paper §4.2): the object mesh (mesh.hpp), its target features
// (features.hpp) and the environment (environment.hpp), and which features a camera sees
// (self-occlusion included). Whether the robot collides with them is robot_collision.hpp.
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
#include <cstddef>
#include <cstdint>
#include <utility>
#include <vector>

#include "sensorplan/camera.hpp"
#include "sensorplan/environment.hpp"
#include "sensorplan/features.hpp"
#include "sensorplan/mesh.hpp"

namespace sensorplan {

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
  // The features `sight` finds clear, as increasing indices, with the cosines of their incidence
  // angles; with cos_cone > -1 only those inside the cone about the unit `axis` whose half-angle has
  // that cosine (a camera looking along the axis sees nothing outside it whatever its roll, so their
  // lines of sight are not walked).
  void clear_features(const Eigen::Vector3d& eye, std::vector<int>& indices, std::vector<double>& cosines,
                      const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ(), double cos_cone = -1.0) const;
  // Whether a camera at `eye` (its pose `camera`, its optical axis within the cone of clear_features)
  // sees any feature: some feature clear_features would list is in the image. The same tests,
  // feature by feature, stopping at the first seen (one line of sight walked when that is the first).
  bool sees_any(const Eigen::Vector3d& eye, const Camera& camera,
                const Eigen::Vector3d& axis = Eigen::Vector3d::UnitZ(), double cos_cone = -1.0) const;
  // Every feature's incidence angle (degrees) from `eye`: features().size() entries, as sight's.
  void incidences(const Eigen::Vector3d& eye, double* incidence) const;
  // The incidence angle in degrees from its cosine, as sight and visibility compute it.
  static double incidence_from_cosine(double c);
  bool in_view(const Camera& camera, int feature) const {
    const Eigen::Vector3d& p = features_.points[static_cast<std::size_t>(feature)];
    const Eigen::Vector3d pc = camera.to_camera(p);  // once for the depth and the pixel
    return pc.z() > 0.0 && camera.in_image(camera.project_at(pc), options_.image_margin);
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
  std::vector<int> walk_order_;  // the features along a Morton curve: the order of clear_features' batch
  // Per feature, the cosine of the half-angle about its normal within which every line of sight is
  // clear (2: none), and the farthest eye that holds for (m).
  std::vector<double> clear_cone_cos_;
  double clear_cone_reach_ = 0.0;
  // Lines of sight the environment cannot block, settled without its test: with no table plane and
  // every box axis-aligned, each box's top (centre and half height with the margin, z) and the
  // features' largest |z|; a segment with both ends above every top (by Environment's own slack,
  // taken at that |z|) is beyond a face of every box. Empty and false: the test for every feature.
  std::vector<std::pair<double, double>> box_tops_;
  double feature_abs_z_max_ = 0.0;
  bool tops_settle_ = false;
  double environment_clear_above(const Eigen::Vector3d& eye) const;
};

}  // namespace sensorplan
