// IK round trips, the reach bound against reachable poses and the PUMA's geometry, determinism and
// thread safety with per-thread solvers.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "kinematics_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/parallel.hpp"
#include "sensorplan/robot.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

TEST(Kinematics, IkRoundTripsOnRandomReachablePoses) {
  for (const char* name : {"puma560", "ur5"}) {
    const Robot robot = bundled(name);
    KinematicsSolver solver(robot);
    std::mt19937_64 rng(11);
    std::uniform_real_distribution<double> roll(-M_PI, M_PI);
    const Eigen::VectorXd home = Eigen::VectorXd::Zero(robot.dof());
    const int n = 1000;
    int solved = 0, warm_solved = 0;
    for (int k = 0; k < n; ++k) {
      const Eigen::VectorXd q_true = random_configuration(robot, rng);
      // A camera pose: position and optical axis from a reachable configuration, any roll.
      Eigen::Isometry3d goal = robot.fk(q_true);
      goal.linear() = goal.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
      for (bool warm : {false, true}) {
        Eigen::VectorXd seed = home;
        if (warm) seed = q_true + 0.05 * Eigen::VectorXd::Random(robot.dof());
        const auto q = solver.ik(goal, seed);
        if (!q) continue;
        (warm ? warm_solved : solved) += 1;
        const Eigen::Isometry3d reached = robot.fk(*q);
        EXPECT_LE((reached.translation() - goal.translation()).norm(), 1e-6);
        EXPECT_LE(axis_angle(reached.linear().col(2), goal.linear().col(2)), 1e-6);
        EXPECT_TRUE(robot.within_limits(*q)) << q->transpose();
      }
    }
    EXPECT_GE(solved, 0.995 * n) << name << " cold";
    EXPECT_GE(warm_solved, 0.995 * n) << name << " warm";
  }
}

TEST(Kinematics, IkFullOrientationMatchesRoll) {
  const Robot robot = bundled("puma560");
  KinematicsSolver solver(robot);
  std::mt19937_64 rng(5);
  int solved = 0;
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q_true = random_configuration(robot, rng);
    const Eigen::Isometry3d goal = robot.fk(q_true);
    const auto q = solver.ik(goal, Eigen::VectorXd::Zero(6), /*free_roll=*/false);
    if (!q) continue;
    ++solved;
    EXPECT_LE((robot.fk(*q).matrix() - goal.matrix()).cwiseAbs().maxCoeff(), 1e-6);
  }
  EXPECT_GE(solved, 190);
}

TEST(Kinematics, UnreachablePosesReturnNothing) {
  const Robot robot = bundled("ur5");
  KinematicsSolver solver(robot);
  Eigen::Isometry3d far = Eigen::Isometry3d::Identity();
  far.translation() << 3.0, 0.0, 0.5;  // the UR5 reaches about 0.95 m
  EXPECT_FALSE(solver.ik(far, Eigen::VectorXd::Zero(6)).has_value());
}

// The reach bound is a necessary condition: a pose the robot reaches (its own FK) always passes it,
// for the bundled robots and for random revolute chains, with free roll and with full orientation.
TEST(Kinematics, ReachBoundPassesEveryReachablePose) {
  std::vector<Robot> robots = {bundled("puma560"), bundled("ur5")};
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<RandomJoint> joints;
    for (int i = 0; i < 7; ++i) {
      const bool fixed = i == 3;  // a fixed joint inside the chain too
      joints.push_back({fixed ? "fixed" : "revolute", Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3,
                        Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.0, Eigen::Vector3d(u(rng), u(rng), u(rng))});
    }
    robots.push_back(Robot::from_urdf_string(urdf_of(joints), "l0", "l7"));
  }
  for (const Robot& robot : robots) {
    KinematicsSolver solver(robot);
    std::uniform_real_distribution<double> roll(-M_PI, M_PI);
    for (int k = 0; k < 5000; ++k) {
      Eigen::Isometry3d pose = solver.fk(random_configuration(robot, rng));
      ASSERT_TRUE(solver.may_reach(pose, false));
      pose.linear() = pose.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
      ASSERT_TRUE(solver.may_reach(pose, true));
    }
  }
}

// Tight enough to matter, against the PUMA's published geometry (Corke's DH table, as in
// data/robots/puma560.json): the wrist centre stays within sqrt((a2 + sqrt(a3^2 + d4^2))^2 + d3^2)
// of the shoulder, and the camera's optical frame sits |flange + camera offset| from the wrist
// centre; every goal 1 cm beyond the sum of the two, whatever its optical axis, is refused.
TEST(Kinematics, ReachBoundRefusesWhatThePumaGeometryCannotReach) {
  const Robot robot = bundled("puma560");
  KinematicsSolver solver(robot);
  const double a2 = 0.4318, a3 = 0.0203, d3 = 0.15005, d4 = 0.4318;
  const double wrist = std::hypot(a2 + std::hypot(a3, d4), d3);
  const double camera = Eigen::Vector3d(0.0, 0.045, 0.0563 + 0.03).norm();
  const Eigen::Vector3d shoulder(0.0, 0.0, 0.6718);
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g;
  for (int k = 0; k < 20000; ++k) {
    const Eigen::Vector3d where = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    const Eigen::Vector3d z = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
    goal.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
    goal.translation() = shoulder + (wrist + camera + 0.01) * where;
    ASSERT_FALSE(solver.may_reach(goal, true)) << "goal at " << goal.translation().transpose();
    ASSERT_FALSE(solver.may_reach(goal, false));
  }
}

// What the bound refuses, the IK cannot reach either: with the check off and all its restarts, the
// IK fails on every refused goal among random goals around the PUMA.
TEST(Kinematics, IkFailsWhereTheReachBoundRefuses) {
  const Robot robot = bundled("puma560");
  IkOptions unchecked;
  unchecked.reach_check = false;
  KinematicsSolver checked_solver(robot), solver(robot, unchecked);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  std::normal_distribution<double> g;
  int refused = 0;
  while (refused < 150) {
    Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
    const Eigen::Vector3d z = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    goal.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
    goal.translation() = Eigen::Vector3d(u(rng), u(rng), 0.6718 + u(rng));
    if (checked_solver.may_reach(goal, true)) continue;
    ++refused;
    ASSERT_FALSE(solver.ik(goal, Eigen::VectorXd::Zero(6)).has_value()) << goal.translation().transpose();
    EXPECT_FALSE(checked_solver.ik(goal, Eigen::VectorXd::Zero(6)).has_value());
    EXPECT_EQ(checked_solver.last_attempts(), 0);
  }
}

TEST(Kinematics, IkIsDeterministicAndThreadSafeWithPerThreadSolvers) {
  const Robot robot = bundled("puma560");
  std::mt19937_64 rng(13);
  std::vector<Eigen::Isometry3d> goals;
  for (int k = 0; k < 200; ++k) goals.push_back(robot.fk(random_configuration(robot, rng)));
  auto solve_all = [&](int threads) {
    std::vector<std::unique_ptr<KinematicsSolver>> solvers;
    for (int t = 0; t < resolve_threads(threads); ++t) solvers.push_back(std::make_unique<KinematicsSolver>(robot));
    std::vector<Eigen::VectorXd> out(goals.size());
    parallel_for(static_cast<long>(goals.size()), threads, [&](long i, int t) {
      out[i] = solvers[t]->ik(goals[i], Eigen::VectorXd::Zero(6)).value_or(Eigen::VectorXd());
    });
    return out;
  };
  const auto serial = solve_all(1);
  const auto parallel = solve_all(2);
  for (std::size_t i = 0; i < goals.size(); ++i) EXPECT_EQ(serial[i], parallel[i]) << i;
}
