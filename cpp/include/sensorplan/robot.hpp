// The robot (paper §2): a serial chain from a URDF (urdf.hpp) or a Denavit-Hartenberg table, as a
// KDL chain with joint limits and the links' collision geometry; forward kinematics. Inverse
// kinematics is ik.hpp.
//
// Thread safety: KDL 1.5.1's Joint::pose caches its last result in mutable members
// (orocos_kinematics_dynamics #373), so a KDL chain must never be shared between threads. A Robot is
// immutable; Robot::fk serialises on an internal lock. Hot paths use one KinematicsSolver per thread
// (ik.hpp): it owns a private copy of the chain and its solvers.
#pragma once

#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace sensorplan {

class ClosedFormIk;

enum class JointType { Revolute, Continuous, Prismatic };

// Collision geometry of one link, for the robot collision checks (robot_collision.hpp).
struct CollisionShape {
  enum class Kind { Box, Cylinder, Sphere, Mesh };
  Kind kind = Kind::Box;
  // Box: full side lengths (x, y, z). Cylinder: (radius, length, 0), axis along z. Sphere: (radius, 0, 0).
  // Mesh: the scale.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::string mesh_path;                                     // Mesh only: absolute path of the file
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  int link = 0;                                              // index into Robot::link_frames(): 0 is the base link
  std::string link_name;
};

// One row of a standard (distal) Denavit-Hartenberg table:
// T_i = Rz(theta_i + theta_offset) Tz(d) Tx(a) Rx(alpha), theta_i the joint variable.
struct DhRow {
  double a = 0.0;             // m
  double alpha = 0.0;         // rad
  double d = 0.0;             // m
  double theta_offset = 0.0;  // rad
  double lower = -M_PI;       // rad
  double upper = M_PI;        // rad
  double max_velocity = 1.0;  // rad/s
};

class Robot {
 public:
  // Reads a URDF file and takes the chain from base_link to tip_link (empty: the root link, and the
  // single leaf below it). Mesh references are looked for in package_dirs first (package_path.hpp).
  // Throws FileNotFound, ParseError (naming the file and element) or InvalidArgument.
  static Robot from_urdf_file(const std::string& path, const std::string& base_link = "",
                              const std::string& tip_link = "", const std::vector<std::string>& package_dirs = {});
  // mesh_dir: the folder relative mesh paths (and the package:// fallback) start from.
  static Robot from_urdf_string(const std::string& xml, const std::string& base_link = "",
                                const std::string& tip_link = "", const std::string& source = "<string>",
                                const std::string& mesh_dir = "", const std::vector<std::string>& package_dirs = {});
  // A revolute chain from a DH table, with a fixed tool transform (e.g. the camera mount) at the tip.
  static Robot from_dh(const std::vector<DhRow>& rows, const Eigen::Isometry3d& tool = Eigen::Isometry3d::Identity());

  // The name of the link a camera mount adds at the tip (with_camera_mount).
  static constexpr const char* kMountedCameraLink = "mounted_camera";

  // A copy with the camera's optical frame (REP-103: z forward, x right, y down) fixed to `parent`, a
  // link of the chain (empty: the tip link), at `mount` (the optical frame in the parent's frame),
  // as a last fixed segment kMountedCameraLink: the tip (fk, the IK) is then the camera, and every
  // link of the chain is kept. Only fixed joints may lie between parent and the tip. With
  // body_size > 0 the camera body, a box of those side lengths centred at body_offset (optical
  // frame), is a collision shape of the new link. Throws InvalidArgument naming what is wrong.
  Robot with_camera_mount(const std::string& parent, const Eigen::Isometry3d& mount,
                          const Eigen::Vector3d& body_size = Eigen::Vector3d::Zero(),
                          const Eigen::Vector3d& body_offset = Eigen::Vector3d::Zero()) const;

  Robot(const Robot& other);
  Robot& operator=(const Robot& other);
  Robot(Robot&&) noexcept;
  Robot& operator=(Robot&&) noexcept;
  ~Robot();

  int dof() const { return static_cast<int>(joint_names_.size()); }
  const std::vector<std::string>& joint_names() const { return joint_names_; }
  const std::vector<JointType>& joint_types() const { return joint_types_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const Eigen::VectorXd& max_velocity() const { return max_velocity_; }
  const std::string& base_link() const { return base_link_; }
  const std::string& tip_link() const { return tip_link_; }
  const std::string& urdf_path() const { return urdf_path_; }  // empty for DH robots
  // Link names along the chain: the base link, then the child link of each segment.
  const std::vector<std::string>& link_names() const { return link_names_; }
  const std::vector<CollisionShape>& collision_shapes() const { return collision_shapes_; }
  const KDL::Chain& chain() const { return chain_; }  // not to be evaluated from several threads

  // Throws InvalidArgument unless q has dof() finite entries.
  void check_configuration(const Eigen::VectorXd& q) const;
  bool within_limits(const Eigen::VectorXd& q, double tolerance = 1e-9) const;

  // Pose of the tip link in the base frame. Thread-safe (serialised); use KinematicsSolver in loops.
  Eigen::Isometry3d fk(const Eigen::VectorXd& q) const;

  // The IK that KinematicsSolver uses: "opw" or "ur" (a closed form, detected from the chain's
  // geometry: closed_form_ik.hpp) or "numeric" (Levenberg-Marquardt, ik.hpp).
  std::string ik_solver() const;
  const ClosedFormIk* closed_form() const { return numeric_ik_ ? nullptr : closed_form_.get(); }
  // A copy whose IK is `choice`: "auto" (the closed form where one fits) or "numeric". Throws
  // InvalidArgument for anything else.
  Robot with_ik_solver(const std::string& choice) const;

 private:
  Robot() = default;

  KDL::Chain chain_;
  std::vector<std::string> joint_names_;
  std::vector<JointType> joint_types_;
  Eigen::VectorXd lower_, upper_, max_velocity_;
  std::string base_link_, tip_link_, urdf_path_;
  std::vector<std::string> link_names_;
  std::vector<CollisionShape> collision_shapes_;
  std::unique_ptr<std::mutex> fk_mutex_ = std::make_unique<std::mutex>();
  std::shared_ptr<const ClosedFormIk> closed_form_;  // immutable, shared by copies
  bool numeric_ik_ = false;

  void detect_closed_form();

  friend class KinematicsSolver;
};

}  // namespace sensorplan
