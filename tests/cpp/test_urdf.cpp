// URDF -> KDL against an independent reference: FK of random URDF chains against a direct Eigen
// composition of the same origins and axis rotations; the bundled robots.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "kinematics_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/urdf.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

TEST(Kinematics, UrdfFkMatchesDirectComposition) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const char* types[] = {"revolute", "continuous", "prismatic", "fixed"};
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<RandomJoint> joints;
    for (int i = 0; i < 8; ++i) {
      // unnormalised axes on purpose: URDF allows them
      joints.push_back({types[rng() % 4], Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3,
                        Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.0, Eigen::Vector3d(u(rng), u(rng), u(rng)) * 2.5});
    }
    joints[0].type = "revolute";
    const Robot robot = Robot::from_urdf_string(urdf_of(joints), "l0", "l8");
    KinematicsSolver solver(robot);
    for (int k = 0; k < 50; ++k) {
      Eigen::VectorXd q(robot.dof());
      for (int j = 0; j < q.size(); ++j) q[j] = 2.5 * u(rng);
      const Eigen::Matrix4d expected = reference_fk(joints, q).matrix();
      EXPECT_LE((solver.fk(q).matrix() - expected).cwiseAbs().maxCoeff(), 1e-12);
      EXPECT_LE((robot.fk(q).matrix() - expected).cwiseAbs().maxCoeff(), 1e-12);
      std::vector<Eigen::Isometry3d> frames;
      solver.link_frames(q, frames);
      ASSERT_EQ(frames.size(), robot.link_names().size());
      EXPECT_LE((frames.back().matrix() - expected).cwiseAbs().maxCoeff(), 1e-12);
    }
  }
}

TEST(Kinematics, BundledRobotsLoadWithLimitsAndCollisionGeometry) {
  for (const char* name : {"puma560", "ur5"}) {
    const Robot robot = bundled(name);
    EXPECT_EQ(robot.dof(), 6) << name;
    EXPECT_EQ(robot.tip_link(), "camera_optical_frame");
    EXPECT_TRUE((robot.lower().array() < robot.upper().array()).all());
    EXPECT_TRUE((robot.max_velocity().array() > 0).all() && robot.max_velocity().allFinite());
    EXPECT_GE(robot.collision_shapes().size(), 7u) << name;  // every moving link has a housing
  }
  const Robot puma = bundled("puma560");
  EXPECT_NEAR(puma.lower()[1], -M_PI / 4, 1e-12);  // Corke: q2 in [-45, 225] deg
  EXPECT_NEAR(puma.upper()[1], 5 * M_PI / 4, 1e-12);
}
