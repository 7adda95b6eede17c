// Motion between views: whether the straight joint path between two configurations collides with
// the object, the environment or the arm itself, checked densely enough to be trusted. No point of
// the arm moves more than `resolution` (5 mm) between two exact checks, by a bound derived from the
// link geometry; where a lower bound on the clearance proves a stretch free, it is crossed at once.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"

namespace sensorplan {

struct PathCheckOptions {
  double resolution = 0.005;  // m: the most any point of the arm moves between two exact checks
};

// Counts of one path check, for benchmarks and reports.
struct PathCheckCounts {
  long samples = 0;       // configurations visited along the path
  long exact_checks = 0;  // of which checked with FCL (the others proved free by the clearance bound)
};

class PathCollision {
 public:
  // `collision` must be built from `robot` (and outlive this object).
  PathCollision(const Robot& robot, const RobotCollision& collision, const PathCheckOptions& options = {});

  // Per collision shape (rows) and joint (columns): the most any point of the shape moves per unit of
  // the joint (m/rad, or m/m for a prismatic joint), whatever the other joints: a point's distance
  // from a revolute axis, bounded along the chain by the triangle inequality.
  const Eigen::MatrixXd& motion_bounds() const { return motion_bounds_; }
  const PathCheckOptions& options() const { return options_; }

  // Whether the path q(t) = qa + t (qb - qa), t in [0, 1], touches anything RobotCollision checks.
  // Every visited configuration is either checked exactly or proved free: the clearance lower bound
  // (RobotCollision::clearance_bounds) divided by how far the shapes can move per unit of t gives a
  // free stretch; where that is under `resolution`, the configuration is checked with FCL and the
  // step is `resolution` of the fastest-moving point. Both ends are visited.
  bool collides(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, KinematicsSolver& solver,
                std::vector<Eigen::Isometry3d>& frames, PathCheckCounts* counts = nullptr) const;

 private:
  const RobotCollision* collision_;
  PathCheckOptions options_;
  Eigen::MatrixXd motion_bounds_;
  // Per self pair: how far the farther shape can move relative to the nearer one's link per unit of
  // each joint (only the joints between their links move them apart).
  Eigen::MatrixXd pair_bounds_;
};

}  // namespace sensorplan
