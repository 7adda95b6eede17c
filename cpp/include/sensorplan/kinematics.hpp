// Robot kinematics: a serial chain from a URDF (urdfdom) or a Denavit-Hartenberg table, converted to
// a KDL chain; forward kinematics; inverse kinematics for a camera pose whose roll about the optical
// axis is free (the viewpoint of paper §2 fixes position and viewing direction only).
//
// Thread safety: KDL 1.5.1's Joint::pose caches its last result in mutable members
// (orocos_kinematics_dynamics #373), so a KDL chain must never be shared between threads. A Robot is
// immutable; Robot::fk serialises on an internal lock. Hot paths use one KinematicsSolver per thread:
// it owns a private copy of the chain and its solvers.
#pragma once

#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace sensorplan {

enum class JointType { Revolute, Continuous, Prismatic };

// Collision geometry of one link, for the robot collision checks (scene.hpp).
struct CollisionShape {
  enum class Kind { Box, Cylinder, Sphere, Mesh };
  Kind kind = Kind::Box;
  // Box: full side lengths (x, y, z). Cylinder: (radius, length, 0), axis along z. Sphere: (radius, 0, 0).
  // Mesh: the scale.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  std::string mesh_path;           // Mesh only: absolute path of the file
  Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();  // in the link frame
  int link = 0;                    // index into Robot::link_frames(): 0 is the base link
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

struct IkOptions {
  int max_iterations = 100;        // Levenberg-Marquardt iterations per attempt
  int restarts = 64;               // deterministic random restarts after the warm attempt
  double position_tolerance = 1e-7;  // m, accepted solution
  double axis_tolerance = 1e-7;      // rad, accepted solution (angle between optical axes)
  unsigned long long restart_seed = 0x5eed5eedULL;
  bool reach_check = true;           // refuse goals beyond the chain's reach (may_reach) before iterating
};

class Robot {
 public:
  // Reads a URDF file and takes the chain from base_link to tip_link (empty: the root link, and the
  // single leaf below it). Throws FileNotFound, ParseError (naming the file and element) or
  // InvalidArgument.
  static Robot from_urdf_file(const std::string& path, const std::string& base_link = "",
                              const std::string& tip_link = "");
  static Robot from_urdf_string(const std::string& xml, const std::string& base_link = "",
                                const std::string& tip_link = "", const std::string& source = "<string>",
                                const std::string& mesh_dir = "");
  // A revolute chain from a DH table, with a fixed tool transform (e.g. the camera mount) at the tip.
  static Robot from_dh(const std::vector<DhRow>& rows,
                       const Eigen::Isometry3d& tool = Eigen::Isometry3d::Identity());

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

 private:
  Robot() = default;
  void finish();  // fills derived data after the chain and limits are set

  KDL::Chain chain_;
  std::vector<std::string> joint_names_;
  std::vector<JointType> joint_types_;
  Eigen::VectorXd lower_, upper_, max_velocity_;
  std::string base_link_, tip_link_, urdf_path_;
  std::vector<std::string> link_names_;
  std::vector<CollisionShape> collision_shapes_;
  std::unique_ptr<std::mutex> fk_mutex_ = std::make_unique<std::mutex>();

  friend class KinematicsSolver;
};

// Per-thread kinematics: FK, link frames and the free-roll IK, on a private copy of the chain.
class KinematicsSolver {
 public:
  explicit KinematicsSolver(const Robot& robot, const IkOptions& options = {});
  ~KinematicsSolver();
  KinematicsSolver(const KinematicsSolver&) = delete;
  KinematicsSolver& operator=(const KinematicsSolver&) = delete;

  const Robot& robot() const { return *robot_; }
  Eigen::Isometry3d fk(const Eigen::VectorXd& q);
  // Frames of Robot::link_names() in the base frame (size: segments + 1).
  void link_frames(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& frames);

  // Joint configuration, within the limits, that puts the tip at the goal's position with its z axis
  // along the goal's z axis; with free_roll false the full orientation is matched. Warm-started from
  // seed, then deterministic restarts. Same arguments -> same answer. nullopt when unreachable.
  std::optional<Eigen::VectorXd> ik(const Eigen::Isometry3d& goal, const Eigen::VectorXd& seed,
                                    bool free_roll = true);

  // False only when no configuration can reach the goal (base frame): the point where the last joint
  // axis meets the tip's optical axis lies farther from the first joint axis than the links reach.
  // A necessary condition, exact for revolute chains (always true with a prismatic joint); it saves
  // the IK's iterations on poses far out of reach, which are most of the planner's repair draws.
  bool may_reach(const Eigen::Isometry3d& goal, bool free_roll = true) const;

  // Attempts (warm + restarts) used by the last ik call; 0 if it failed its argument checks or the
  // goal was out of reach (may_reach).
  int last_attempts() const { return last_attempts_; }

 private:
  struct Impl;
  // Levenberg-Marquardt from q towards the goal; q is overwritten with where it ended.
  bool converge(const Eigen::Isometry3d& goal, bool free_roll, Eigen::VectorXd& q);
  const Robot* robot_;
  IkOptions options_;
  std::unique_ptr<Impl> impl_;
  int last_attempts_ = 0;
};

}  // namespace sensorplan
