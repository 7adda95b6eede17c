// Robot motion cost of a sensing plan (paper §3.2): f2 = sum over consecutive viewpoints of
// Psi(Q(t), Q(t+1)) (Eq. 5), with a choice of Psi and of the order in which viewpoints are visited.
//
// Psi (MotionMetric):
//   Joint      Euclidean distance in joint space, ||q_b - q_a|| (the paper's default) [rad or m]
//   Weighted   sqrt(sum_j w_j (q_b,j - q_a,j)^2), per-joint weights w_j > 0
//   Time       max_j |q_b,j - q_a,j| / vmax_j: synchronous joint motion at the URDF velocity limits,
//              accelerations neglected [s]
//   Cartesian  length of the camera's path while the joints move linearly from q_a to q_b,
//              measured on `path_samples` segments (a polyline: underestimates the arc by a relative
//              ~(step angle)^2 / 24) [m]
// Continuous joints are compared through their shortest angular difference; other joints move
// within their limits, so their plain difference is the travel.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

namespace sensorplan {

enum class MotionMetric { Joint, Weighted, Time, Cartesian };
enum class VisitingOrder { Genome, Shortest };

MotionMetric parse_motion_metric(const std::string& name);    // "joint", "weighted", "time", "cartesian"
VisitingOrder parse_visiting_order(const std::string& name);  // "genome", "shortest"

struct MotionModel {
  MotionMetric metric = MotionMetric::Joint;
  Eigen::VectorXd weights;       // Weighted only
  Eigen::VectorXd max_velocity;  // Time only
  std::vector<bool> wraps;       // per joint: continuous joint, compare modulo 2 pi
  int path_samples = 16;         // Cartesian only

  // The model for `robot`; checks the weights (Weighted) and that velocity limits are known (Time).
  static MotionModel for_robot(const Robot& robot, MotionMetric metric,
                               const Eigen::VectorXd& weights = Eigen::VectorXd());
};

// Psi(q_a, q_b). `solver` is needed by the Cartesian metric only (its FK samples the camera path).
double motion_step(const MotionModel& model, const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                   KinematicsSolver* solver = nullptr);

// The symmetric n x n matrix of Psi between all pairs of configurations.
Eigen::MatrixXd motion_matrix(const MotionModel& model, const std::vector<Eigen::VectorXd>& configurations,
                              KinematicsSolver* solver = nullptr);

// f2 (Eq. 5) of visiting the configurations in `order` (indices), from the pairwise matrix.
double path_cost(const Eigen::MatrixXd& psi, const std::vector<int>& order);

// The visiting order (an open path, any start and end) of least path_cost: exact by Held-Karp
// dynamic programming for n <= 8, nearest-neighbour from every start then 2-opt above. Ties go to the
// lowest index, so the result is deterministic.
std::vector<int> shortest_order(const Eigen::MatrixXd& psi);

}  // namespace sensorplan
