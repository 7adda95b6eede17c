// Motion cost against independent references: brute force over all visiting orders, analytic Psi
// values, the arc length of a one-link arm.
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "sensorplan/errors.hpp"
#include "sensorplan/motion.hpp"

using namespace sensorplan;

namespace {

Eigen::MatrixXd random_symmetric(int n, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.1, 3.0);
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) d(i, j) = d(j, i) = u(rng);
  return d;
}

double brute_force_best(const Eigen::MatrixXd& d) {
  std::vector<int> order(d.rows());
  std::iota(order.begin(), order.end(), 0);
  double best = std::numeric_limits<double>::infinity();
  do {
    double c = 0.0;
    for (std::size_t t = 1; t < order.size(); ++t) c += d(order[t - 1], order[t]);
    best = std::min(best, c);
  } while (std::next_permutation(order.begin(), order.end()));
  return best;
}

bool is_permutation_of_n(std::vector<int> order, int n) {
  std::sort(order.begin(), order.end());
  for (int i = 0; i < n; ++i)
    if (order[i] != i) return false;
  return static_cast<int>(order.size()) == n;
}

Robot two_joint_robot() {
  // Joint 1 turns a 0.5 m link; joint 2 at its end, a 0.3 m link.
  return Robot::from_dh({{0.5, 0.0, 0.0, 0.0, -3, 3, 2.0}, {0.3, 0.0, 0.0, 0.0, -3, 3, 0.5}});
}

}  // namespace

TEST(Motion, HeldKarpMatchesBruteForce) {
  std::mt19937_64 rng(1);
  for (int n = 1; n <= 8; ++n) {
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::MatrixXd d = random_symmetric(n, rng);
      const auto order = shortest_order(d);
      ASSERT_TRUE(is_permutation_of_n(order, n));
      EXPECT_NEAR(path_cost(d, order), brute_force_best(d), 1e-12) << "n=" << n;
    }
  }
}

TEST(Motion, TwoOptAboveEightIsAValidOrderNoWorseThanGenomeOrder) {
  std::mt19937_64 rng(2);
  for (int n : {9, 10}) {
    for (int trial = 0; trial < 5; ++trial) {
      const Eigen::MatrixXd d = random_symmetric(n, rng);
      const auto order = shortest_order(d);
      ASSERT_TRUE(is_permutation_of_n(order, n));
      std::vector<int> genome(n);
      std::iota(genome.begin(), genome.end(), 0);
      const double optimum = brute_force_best(d);
      EXPECT_LE(path_cost(d, order), path_cost(d, genome));
      EXPECT_GE(path_cost(d, order), optimum - 1e-12);
      EXPECT_LE(path_cost(d, order), 1.25 * optimum);  // 2-opt from every start is near-optimal here
    }
  }
}

TEST(Motion, PointsOnALineHaveTheirSortedOrderAsShortest) {
  std::vector<double> x = {0.3, -1.0, 2.5, 0.9, -0.2, 1.7, 3.1, -2.2, 0.0, 4.0, -3.3};
  const int n = static_cast<int>(x.size());
  Eigen::MatrixXd d(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) d(i, j) = std::abs(x[i] - x[j]);
  EXPECT_NEAR(path_cost(d, shortest_order(d)), 4.0 - (-3.3), 1e-12);  // the span, for n = 11 (2-opt)
}

TEST(Motion, MetricsMatchTheirDefinitions) {
  const Robot robot = two_joint_robot();
  Eigen::VectorXd qa(2), qb(2);
  qa << 0.1, -0.4;
  qb << 0.7, 0.2;
  EXPECT_NEAR(motion_step(MotionModel::for_robot(robot, MotionMetric::Joint), qa, qb), std::sqrt(0.36 + 0.36), 1e-15);
  Eigen::VectorXd w(2);
  w << 4.0, 1.0;
  EXPECT_NEAR(motion_step(MotionModel::for_robot(robot, MotionMetric::Weighted, w), qa, qb), std::sqrt(4 * 0.36 + 0.36),
              1e-15);
  // time: joint 1 needs 0.6 / 2.0 = 0.3 s, joint 2 needs 0.6 / 0.5 = 1.2 s
  EXPECT_NEAR(motion_step(MotionModel::for_robot(robot, MotionMetric::Time), qa, qb), 1.2, 1e-15);
}

TEST(Motion, CartesianIsTheCameraArcLength) {
  // One link of length L turning by dq: the camera travels an arc of length L dq.
  const double L = 0.8;
  const Robot robot = Robot::from_dh({{L, 0.0, 0.0, 0.0, -3, 3, 1.0}});
  KinematicsSolver solver(robot);
  const MotionModel model = MotionModel::for_robot(robot, MotionMetric::Cartesian);
  Eigen::VectorXd qa(1), qb(1);
  qa << -0.5;
  qb << 1.1;
  const double arc = L * 1.6;
  const double step = 1.6 / model.path_samples;
  const double polyline = model.path_samples * 2 * L * std::sin(step / 2);  // chords of the arc
  EXPECT_NEAR(motion_step(model, qa, qb, &solver), polyline, 1e-12);
  EXPECT_NEAR(motion_step(model, qa, qb, &solver), arc, arc * step * step / 24 * 1.01);
  EXPECT_THROW(motion_step(model, qa, qb, nullptr), InvalidArgument);
}

TEST(Motion, ContinuousJointsTakeTheShortWayRound) {
  const Robot robot = Robot::from_urdf_string(
      "<robot name='c'><link name='a'/><link name='b'/><joint name='spin' type='continuous'>"
      "<parent link='a'/><child link='b'/><axis xyz='0 0 1'/></joint></robot>");
  const MotionModel model = MotionModel::for_robot(robot, MotionMetric::Joint);
  Eigen::VectorXd qa(1), qb(1);
  qa << 3.0;
  qb << -3.0;
  EXPECT_NEAR(motion_step(model, qa, qb), 2 * M_PI - 6.0, 1e-12);
  EXPECT_THROW(MotionModel::for_robot(robot, MotionMetric::Time), InvalidArgument);  // no velocity limit
}

TEST(Motion, BadOptionsAreRejected) {
  const Robot robot = two_joint_robot();
  EXPECT_THROW(parse_motion_metric("distance"), InvalidArgument);
  EXPECT_THROW(parse_visiting_order("random"), InvalidArgument);
  EXPECT_THROW(MotionModel::for_robot(robot, MotionMetric::Weighted, Eigen::VectorXd::Ones(3)), InvalidArgument);
  EXPECT_THROW(MotionModel::for_robot(robot, MotionMetric::Weighted, -Eigen::VectorXd::Ones(2)), InvalidArgument);
}
