#include "sensorplan/motion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

// Differences of two configurations, continuous joints through their shortest angle.
Eigen::VectorXd joint_travel(const MotionModel& model, const Eigen::VectorXd& qa, const Eigen::VectorXd& qb) {
  Eigen::VectorXd dq = qb - qa;
  for (std::size_t j = 0; j < model.wraps.size(); ++j) {
    if (model.wraps[j]) dq[j] = std::remainder(dq[j], 2.0 * M_PI);
  }
  return dq;
}

double camera_path_length(const MotionModel& model, const Eigen::VectorXd& qa, const Eigen::VectorXd& dq,
                          KinematicsSolver& solver) {
  double length = 0.0;
  Eigen::Vector3d prev = solver.fk(qa).translation();
  for (int k = 1; k <= model.path_samples; ++k) {
    const Eigen::Vector3d p = solver.fk(qa + dq * (double(k) / model.path_samples)).translation();
    length += (p - prev).norm();
    prev = p;
  }
  return length;
}

constexpr int kExactLimit = 8;

std::vector<int> held_karp(const Eigen::MatrixXd& d) {
  const int n = static_cast<int>(d.rows());
  const int full = 1 << n;
  const double inf = std::numeric_limits<double>::infinity();
  // cost[S][j]: cheapest path visiting the set S and ending at j (j in S); any start.
  std::vector<double> cost(static_cast<std::size_t>(full) * n, inf);
  std::vector<int> parent(static_cast<std::size_t>(full) * n, -1);
  for (int j = 0; j < n; ++j) cost[(std::size_t(1) << j) * n + j] = 0.0;
  for (int S = 1; S < full; ++S) {
    for (int j = 0; j < n; ++j) {
      const double c = cost[std::size_t(S) * n + j];
      if (!(S & (1 << j)) || c == inf) continue;
      for (int k = 0; k < n; ++k) {
        if (S & (1 << k)) continue;
        const int T = S | (1 << k);
        const double candidate = c + d(j, k);
        if (candidate < cost[std::size_t(T) * n + k]) {
          cost[std::size_t(T) * n + k] = candidate;
          parent[std::size_t(T) * n + k] = j;
        }
      }
    }
  }
  int end = 0;
  for (int j = 1; j < n; ++j) {
    if (cost[std::size_t(full - 1) * n + j] < cost[std::size_t(full - 1) * n + end]) end = j;
  }
  std::vector<int> order;
  for (int S = full - 1, j = end; j >= 0;) {
    order.push_back(j);
    const int p = parent[std::size_t(S) * n + j];
    S &= ~(1 << j);
    j = p;
  }
  std::reverse(order.begin(), order.end());
  return order;
}

std::vector<int> nearest_neighbour(const Eigen::MatrixXd& d, int start) {
  const int n = static_cast<int>(d.rows());
  std::vector<int> order{start};
  std::vector<bool> used(n, false);
  used[start] = true;
  for (int step = 1; step < n; ++step) {
    int best = -1;
    for (int k = 0; k < n; ++k) {
      if (!used[k] && (best < 0 || d(order.back(), k) < d(order.back(), best))) best = k;
    }
    used[best] = true;
    order.push_back(best);
  }
  return order;
}

// 2-opt for an open path: reverse order[i..j] while that shortens it.
void two_opt(const Eigen::MatrixXd& d, std::vector<int>& order) {
  const int n = static_cast<int>(order.size());
  for (bool improved = true; improved;) {
    improved = false;
    for (int i = 0; i < n - 1; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const double before = (i > 0 ? d(order[i - 1], order[i]) : 0.0) + (j < n - 1 ? d(order[j], order[j + 1]) : 0.0);
        const double after = (i > 0 ? d(order[i - 1], order[j]) : 0.0) + (j < n - 1 ? d(order[i], order[j + 1]) : 0.0);
        if (after < before - 1e-12) {
          std::reverse(order.begin() + i, order.begin() + j + 1);
          improved = true;
        }
      }
    }
  }
}

}  // namespace

MotionMetric parse_motion_metric(const std::string& name) {
  if (name == "joint") return MotionMetric::Joint;
  if (name == "weighted") return MotionMetric::Weighted;
  if (name == "time") return MotionMetric::Time;
  if (name == "cartesian") return MotionMetric::Cartesian;
  SENSORPLAN_THROW(InvalidArgument, "motion metric must be one of joint, weighted, time, cartesian; got '", name, "'");
}

VisitingOrder parse_visiting_order(const std::string& name) {
  if (name == "genome") return VisitingOrder::Genome;
  if (name == "shortest") return VisitingOrder::Shortest;
  SENSORPLAN_THROW(InvalidArgument, "visiting order must be genome or shortest; got '", name, "'");
}

MotionModel MotionModel::for_robot(const Robot& robot, MotionMetric metric, const Eigen::VectorXd& weights) {
  MotionModel model;
  model.metric = metric;
  for (JointType t : robot.joint_types()) model.wraps.push_back(t == JointType::Continuous);
  if (metric == MotionMetric::Weighted) {
    if (weights.size() != robot.dof()) {
      SENSORPLAN_THROW(InvalidArgument, "weighted motion metric: ", robot.dof(), " joint weights needed, got ",
                       weights.size());
    }
    if (!weights.allFinite() || (weights.array() <= 0.0).any()) {
      SENSORPLAN_THROW(InvalidArgument, "weighted motion metric: joint weights must be finite and > 0");
    }
    model.weights = weights;
  }
  if (metric == MotionMetric::Time) {
    for (int j = 0; j < robot.dof(); ++j) {
      if (!std::isfinite(robot.max_velocity()[j])) {
        SENSORPLAN_THROW(InvalidArgument, "time motion metric: joint '", robot.joint_names()[j],
                         "' has no velocity limit in the robot description");
      }
    }
    model.max_velocity = robot.max_velocity();
  }
  return model;
}

double motion_step(const MotionModel& model, const Eigen::VectorXd& qa, const Eigen::VectorXd& qb,
                   KinematicsSolver* solver) {
  if (qa.size() != qb.size()) SENSORPLAN_THROW(InvalidArgument, "configurations of different sizes");
  const Eigen::VectorXd dq = joint_travel(model, qa, qb);
  switch (model.metric) {
    case MotionMetric::Joint:
      return dq.norm();
    case MotionMetric::Weighted:
      return std::sqrt((model.weights.array() * dq.array().square()).sum());
    case MotionMetric::Time:
      return (dq.array().abs() / model.max_velocity.array()).maxCoeff();
    case MotionMetric::Cartesian:
      if (!solver) SENSORPLAN_THROW(InvalidArgument, "cartesian motion metric needs the robot's kinematics");
      return camera_path_length(model, qa, dq, *solver);
  }
  return 0.0;
}

Eigen::MatrixXd motion_matrix(const MotionModel& model, const std::vector<Eigen::VectorXd>& configurations,
                              KinematicsSolver* solver) {
  const int n = static_cast<int>(configurations.size());
  Eigen::MatrixXd psi = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j)
      psi(i, j) = psi(j, i) = motion_step(model, configurations[i], configurations[j], solver);
  }
  return psi;
}

double path_cost(const Eigen::MatrixXd& psi, const std::vector<int>& order) {
  double f2 = 0.0;  // Eq. 5
  for (std::size_t t = 1; t < order.size(); ++t) f2 += psi(order[t - 1], order[t]);
  return f2;
}

std::vector<int> shortest_order(const Eigen::MatrixXd& psi) {
  const int n = static_cast<int>(psi.rows());
  if (psi.cols() != n) SENSORPLAN_THROW(InvalidArgument, "motion matrix must be square");
  if (n <= 2) {
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    return order;
  }
  if (n <= kExactLimit) return held_karp(psi);
  std::vector<int> best;
  double best_cost = std::numeric_limits<double>::infinity();
  for (int start = 0; start < n; ++start) {
    std::vector<int> order = nearest_neighbour(psi, start);
    two_opt(psi, order);
    const double c = path_cost(psi, order);
    if (c < best_cost - 1e-12) {
      best_cost = c;
      best = order;
    }
  }
  return best;
}

}  // namespace sensorplan
