// The closed form's certificates that no roll of an off-axis camera goal has a solution within the
// joint limits (detail/roll_certificate.hpp), which spare KinematicsSolver::ik its numeric fallback,
// against a brute force: dense roll sampling of every branch and the numeric solver alone with restarts.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "../../cpp/src/detail/roll_certificate.hpp"
#include "kinematics_fixtures.hpp"
#include "sensorplan/closed_form_ik.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

namespace {

// Goals like the planner's: half reachable (the tip at a random configuration, rolled), a quarter on
// the paper's viewing sphere looking at its centre, a quarter a random position within 1.1 m of the
// base looking along a random axis (often out of reach or blocked by the limits, the fallback's cases).
Eigen::Isometry3d random_goal(const Robot& robot, std::mt19937_64& rng, int k) {
  std::uniform_real_distribution<double> u(-1.0, 1.0), roll(-M_PI, M_PI);
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  if (k % 2 == 0) {
    goal = robot.fk(random_configuration(robot, rng));
    goal.linear() = goal.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
    return goal;
  }
  if (k % 4 == 1) {  // the paper's: on a sphere of 0.45 m about a point in front of the robot, looking at it
    const Eigen::Vector3d centre(0.6, 0.0, 0.4);
    Eigen::Vector3d d(u(rng), u(rng), std::abs(u(rng)));
    while (d.norm() < 0.1) d = Eigen::Vector3d(u(rng), u(rng), std::abs(u(rng)));
    goal.translation() = centre + 0.45 * d.normalized();
    goal.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), -d.normalized()).toRotationMatrix();
    return goal;
  }
  Eigen::Vector3d z(u(rng), u(rng), u(rng));
  while (z.norm() < 0.1) z = Eigen::Vector3d(u(rng), u(rng), u(rng));
  goal.linear() = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z.normalized()).toRotationMatrix();
  goal.translation() = 1.1 * Eigen::Vector3d(u(rng), u(rng), 0.5 * (u(rng) + 1.0));
  return goal;
}

// The PUMA 560 of python/sensorplan/data/robots/puma560.json as a DH table with an off-axis camera;
// joint 3's limits (degrees) as given.
Robot puma_dh(double lo3, double hi3) {
  const double d = M_PI / 180.0;
  std::vector<DhRow> rows(6);
  const double a[6] = {0, 0.4318, 0.0203, 0, 0, 0}, alpha[6] = {M_PI / 2, 0, -M_PI / 2, M_PI / 2, -M_PI / 2, 0};
  const double dd[6] = {0, 0, 0.15005, 0.4318, 0, 0};
  const double lo[6] = {-160, -45, lo3, -110, -100, -266}, hi[6] = {160, 225, hi3, 170, 100, 266};
  for (int i = 0; i < 6; ++i) rows[i] = {a[i], alpha[i], dd[i], 0.0, lo[i] * d, hi[i] * d, 2.0};
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() << 0.0, 0.06, 0.09;
  tool.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return Robot::from_dh(rows, tool);
}

}  // namespace

TEST(RollCertificate, WhereItRulesEveryRollOutNoneHasASolution) {
  // Off-axis cameras with joint limits: the bundled PUMA 560 (joint 3 from -225 to 45 degrees) and
  // a DH PUMA with joint 3 narrowed to [-150, -30] degrees (the certificate fires far more often);
  // the UR5 (limits of +-2 pi: no certificate can hold, and none may claim one).
  struct Arm {
    std::string label;
    Robot robot;
    int at_least;  // certified goals with some roll in reach, of 1,500 (50 and 76 when written)
  };
  std::vector<Arm> arms;
  arms.push_back({"puma560", bundled("puma560"), 30});
  arms.push_back({"puma dh, joint 3 narrowed", puma_dh(-150.0, -30.0), 50});
  arms.push_back({"ur5", bundled("ur5"), 0});
  for (const Arm& arm : arms) {
    const ClosedFormIk* cf = arm.robot.closed_form();
    ASSERT_NE(cf, nullptr) << arm.label;
    ASSERT_FALSE(cf->roll_is_last_joint()) << arm.label;
    const ClosedFormIk::Limits limits{arm.robot.lower(), arm.robot.upper()};
    IkOptions numeric_options;
    numeric_options.restarts = 16;
    const Robot numeric_robot = arm.robot.with_ik_solver("numeric");
    KinematicsSolver numeric(numeric_robot, numeric_options);
    std::mt19937_64 rng(17);
    int certified = 0, refused_far = 0;
    for (int k = 0; k < 1500; ++k) {
      const Eigen::Isometry3d goal = random_goal(arm.robot, rng, k);
      const Eigen::VectorXd seed = random_configuration(arm.robot, rng);
      std::array<ClosedFormIk::Vector6, 8> candidates;
      bool exhaustive = false;
      if (cf->solve(goal, seed, limits, true, candidates, exhaustive) > 0 || !exhaustive) continue;
      // Certain that no roll has a solution. The brute force: 1,440 rolls, every branch within the limits.
      int rolls_reachable = 0;
      for (int i = 0; i < 1440; ++i) {
        Eigen::Isometry3d rolled = goal;
        rolled.linear() = goal.linear() * Eigen::AngleAxisd(2.0 * M_PI * i / 1440, Eigen::Vector3d::UnitZ());
        std::array<Joints6, 8> branches;
        rolls_reachable += cf->solve_pose(rolled, seed, branches) != 0;
        bool inside = false;
        ASSERT_EQ(cf->solve(rolled, seed, limits, false, candidates, inside), 0)
            << arm.label << " goal " << k << " roll " << i;
      }
      EXPECT_FALSE(numeric.ik(goal, seed).has_value()) << arm.label << " goal " << k;
      if (rolls_reachable > 0) {
        ++certified;
      } else {
        ++refused_far;  // out of reach at every roll (the certificate or the reach margin)
      }
    }
    std::printf("%s: %d certified with some roll in reach, %d out of reach\n", arm.label.c_str(), certified,
                refused_far);
    EXPECT_GE(certified, arm.at_least) << arm.label;
  }
}

TEST(RollCertificate, TheRefinedIntervalsTileTheWholeCircle) {
  // A certificate that holds only on the finest intervals: every_roll_excluded must then have asked
  // it about intervals that together cover every roll once, with no gap and no overlap (a roll left
  // out would let a goal whose only solutions lie there be refused).
  const double leaf = M_PI / 16 / 16;  // the half-width after two splits in four
  std::vector<std::pair<double, double>> leaves;
  const bool all = detail::every_roll_excluded([&](double phi0, double h) {
    if (h > 1.5 * leaf) return false;
    leaves.emplace_back(phi0 - h, phi0 + h);
    return true;
  });
  ASSERT_TRUE(all);
  ASSERT_EQ(leaves.size(), 256u);
  std::sort(leaves.begin(), leaves.end());
  EXPECT_NEAR(leaves.front().first, -M_PI / 16, 1e-12);
  EXPECT_NEAR(leaves.back().second, 2.0 * M_PI - M_PI / 16, 1e-12);
  for (std::size_t i = 1; i < leaves.size(); ++i) EXPECT_NEAR(leaves[i].first, leaves[i - 1].second, 1e-12) << i;

  // A roll window anywhere on the circle, however narrow, fails the interval holding it and every
  // refinement of it that holds it: the answer is false.
  for (double window : {0.0, M_PI / 16, 0.3, 1.0, 3.0, 5.9}) {
    const bool refused = detail::every_roll_excluded([&](double phi0, double h) {
      const double d = std::remainder(window - phi0, 2.0 * M_PI);
      return std::abs(d) > h + 1e-4;  // ruled out only where the interval is clear of the window
    });
    EXPECT_FALSE(refused) << "a solution at roll " << window << " was ruled out";
  }
}
