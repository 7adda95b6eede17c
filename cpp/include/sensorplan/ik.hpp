// Inverse kinematics for a camera pose whose roll about the optical axis is free (the viewpoint of
// paper §2 fixes position and viewing direction only), with the reach bound that refuses goals out
// of the chain's reach before iterating; per-thread FK and link frames.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <vector>

#include "sensorplan/robot.hpp"

namespace sensorplan {

struct IkOptions {
  int max_iterations = 100;          // Levenberg-Marquardt iterations per attempt
  int restarts = 64;                 // deterministic random restarts after the warm attempt
  double position_tolerance = 1e-7;  // m, accepted solution
  double axis_tolerance = 1e-7;      // rad, accepted solution (angle between optical axes)
  unsigned long long restart_seed = 0x5eed5eedULL;
  bool reach_check = true;  // refuse goals beyond the chain's reach (may_reach) before iterating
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
  std::optional<Eigen::VectorXd> ik(const Eigen::Isometry3d& goal, const Eigen::VectorXd& seed, bool free_roll = true);

  // False only when no configuration can reach the goal (base frame): the point where the last joint
  // axis meets the tip's optical axis lies farther from the first joint axis than the links reach.
  // A necessary condition, exact for revolute chains (always true with a prismatic joint); it saves
  // the IK's iterations on poses far out of reach, which are most of the planner's repair draws.
  bool may_reach(const Eigen::Isometry3d& goal, bool free_roll = true) const;

  // Attempts (warm + restarts) used by the last ik call; 0 if it failed its argument checks or the
  // goal was out of reach (may_reach).
  int last_attempts() const { return last_attempts_; }
  // The last ik call's answer came from the closed form (Robot::ik_solver "opw" or "ur").
  bool last_closed_form() const { return last_closed_form_; }
  // The last ik call refused its goal by a proof that holds for every seed (may_reach, or the closed
  // form's roll certificates), so the same goal is refused from any seed.
  bool last_refused_for_every_seed() const { return last_refused_for_every_seed_; }

 private:
  struct Impl;
  // Levenberg-Marquardt from q towards the goal; q is overwritten with where it ended.
  bool converge(const Eigen::Isometry3d& goal, bool free_roll, Eigen::VectorXd& q);
  // The task's acceptance test: position and optical axis (and, without free roll, the full
  // orientation) within the tolerances.
  bool accepts(const Eigen::Isometry3d& reached, const Eigen::Isometry3d& goal, bool free_roll) const;
  const Robot* robot_;
  IkOptions options_;
  std::unique_ptr<Impl> impl_;
  int last_attempts_ = 0;
  bool last_closed_form_ = false;
  bool last_refused_for_every_seed_ = false;
};

}  // namespace sensorplan
