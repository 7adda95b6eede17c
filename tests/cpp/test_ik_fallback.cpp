// The numeric fallback of KinematicsSolver::ik (ik.hpp): with numeric_fallback false a robot with a
// closed form gets the closed form's answer alone, bit for bit the answer of the full call wherever
// that came from the closed form, nothing where it came from the numeric solver or failed; a robot
// without a closed form is not affected.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "kinematics_fixtures.hpp"
#include "sensorplan/closed_form_ik.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

namespace {

const std::string kErd = std::string(SENSORPLAN_DATA_DIR) + "/../../../tests/data/example-robot-data/robots";

// Goals like the planner's: half reachable (the tip at a random configuration, rolled), half a random
// position within 1.1 m of the base looking along a random axis (often out of reach or blocked by
// the limits, the fallback's cases).
Eigen::Isometry3d random_goal(const Robot& robot, std::mt19937_64& rng, int k) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), roll(-M_PI, M_PI);
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  if (k % 2 == 0) {
    goal = robot.fk(random_configuration(robot, rng));
    goal.linear() = goal.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
    return goal;
  }
  Eigen::Vector3d z(u(rng), u(rng), u(rng));
  while (z.norm() < 0.1) z = Eigen::Vector3d(u(rng), u(rng), u(rng));
  goal.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z.normalized()).toRotationMatrix();
  goal.translation() = 1.1 * Eigen::Vector3d(u(rng), u(rng), 0.5 * (u(rng) + 1.0));
  return goal;
}

}  // namespace

TEST(IkFallback, WithoutItTheClosedFormsAnswerAlone) {
  for (const std::string name : {"puma560", "ur5"}) {
    const Robot robot = bundled(name);
    ASSERT_NE(robot.closed_form(), nullptr) << name;
    IkOptions options;
    options.restarts = 4;
    KinematicsSolver solver(robot, options);
    std::mt19937_64 rng(11);
    int closed = 0, numeric = 0, none = 0;
    for (int k = 0; k < 600; ++k) {
      const Eigen::Isometry3d goal = random_goal(robot, rng, k);
      const Eigen::VectorXd seed = random_configuration(robot, rng);
      const auto full = solver.ik(goal, seed);
      const bool from_closed_form = solver.last_closed_form();
      const auto alone = solver.ik(goal, seed, true, false);
      if (full && from_closed_form) {
        ++closed;
        ASSERT_TRUE(alone.has_value()) << name << " goal " << k;
        EXPECT_EQ(*alone, *full) << name << " goal " << k;  // bit for bit
        EXPECT_TRUE(solver.last_closed_form());
      } else {
        numeric += full.has_value();
        none += !full.has_value();
        EXPECT_FALSE(alone.has_value()) << name << " goal " << k;
      }
    }
    EXPECT_GE(closed, 300) << name;  // every reachable goal, and some of the random ones
    EXPECT_GE(none, 100) << name;
    std::printf("%s: %d closed form, %d numeric, %d none\n", name.c_str(), closed, numeric, none);
  }
}

TEST(IkFallback, ARobotWithoutAClosedFormKeepsTheNumericSolver) {
  const Robot robot =
      Robot::from_urdf_file(kErd + "/panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp");
  ASSERT_EQ(robot.closed_form(), nullptr);
  IkOptions options;
  options.restarts = 2;
  KinematicsSolver solver(robot, options);
  std::mt19937_64 rng(5);
  int solved = 0;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Isometry3d goal = random_goal(robot, rng, k);
    const Eigen::VectorXd seed = random_configuration(robot, rng);
    const auto full = solver.ik(goal, seed);
    const auto alone = solver.ik(goal, seed, true, false);
    ASSERT_EQ(full.has_value(), alone.has_value()) << "goal " << k;
    if (full) {
      ++solved;
      EXPECT_EQ(*alone, *full);
    }
  }
  EXPECT_GE(solved, 15);
}
