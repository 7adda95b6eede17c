// Robot: DH robots against the DH formula, and the documented errors of its factories and FK.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "kinematics_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

TEST(Kinematics, DhFkMatchesDhFormula) {
  const std::vector<DhRow> rows = {
      {0.1, 1.2, 0.3, 0.2, -3, 3, 1}, {0.4, -0.7, 0.0, -0.4, -2, 2, 1}, {0.0, 1.5707963267948966, 0.25, 0.0, -3, 3, 1}};
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() << 0.01, 0.02, 0.1;
  tool.linear() = rpy_matrix({0.3, -0.2, 1.0});
  const Robot robot = Robot::from_dh(rows, tool);
  ASSERT_EQ(robot.dof(), 3);
  std::mt19937_64 rng(3);
  for (int k = 0; k < 200; ++k) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    EXPECT_LE((robot.fk(q).matrix() - dh_fk(rows, tool, q).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(Kinematics, BadInputsThrowTheDocumentedErrors) {
  EXPECT_THROW(Robot::from_urdf_file("/nonexistent/robot.urdf"), FileNotFound);
  EXPECT_THROW(Robot::from_urdf_string("<robot name='x'><link name='a'>"), ParseError);
  EXPECT_THROW(Robot::from_urdf_string("not xml at all"), ParseError);
  const std::string two_links =
      "<robot name='x'><link name='a'/><link name='b'/><joint name='j' type='TYPE'><parent link='a'/>"
      "<child link='b'/><axis xyz='AXIS'/>LIMIT</joint></robot>";
  auto make = [&](const std::string& type, const std::string& axis, const std::string& limit) {
    std::string s = two_links;
    s.replace(s.find("TYPE"), 4, type);
    s.replace(s.find("AXIS"), 4, axis);
    s.replace(s.find("LIMIT"), 5, limit);
    return s;
  };
  const std::string limit = "<limit lower='-1' upper='1' velocity='1' effort='1'/>";
  EXPECT_NO_THROW(Robot::from_urdf_string(make("revolute", "0 0 1", limit)));
  EXPECT_THROW(Robot::from_urdf_string(make("floating", "0 0 1", "")), InvalidArgument);
  EXPECT_THROW(Robot::from_urdf_string(make("planar", "0 0 1", "")), InvalidArgument);
  EXPECT_THROW(Robot::from_urdf_string(make("revolute", "0 0 0", limit)), InvalidArgument);
  EXPECT_THROW(Robot::from_urdf_string(make("revolute", "0 0 1", "")), Error);  // no limits
  EXPECT_THROW(Robot::from_urdf_string(make("revolute", "0 0 1", "<limit velocity='1' effort='1'/>")), InvalidArgument);
  EXPECT_THROW(Robot::from_urdf_string(make("revolute", "0 0 1", limit + "<mimic joint='j'/>")), InvalidArgument);
  EXPECT_THROW(Robot::from_urdf_string(make("revolute", "0 0 1", limit), "a", "nolink"), InvalidArgument);
  EXPECT_THROW(Robot::from_urdf_string(make("revolute", "0 0 1", limit), "b", "a"), InvalidArgument);
  try {
    Robot::from_urdf_string(make("floating", "0 0 1", ""), "", "", "robot.urdf");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("robot.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'j'"), std::string::npos);
  }
  const Robot robot = bundled("ur5");
  KinematicsSolver solver(robot);
  EXPECT_THROW(robot.fk(Eigen::VectorXd::Zero(5)), InvalidArgument);
  EXPECT_THROW(robot.fk(Eigen::VectorXd::Constant(6, std::nan(""))), InvalidArgument);
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() << std::nan(""), 0, 0;
  EXPECT_THROW(solver.ik(goal, Eigen::VectorXd::Zero(6)), InvalidArgument);
}

// The camera mount: the bundled UR5's built-in camera expressed as a mount on its flange gives the
// same camera pose; an off-axis mount's FK is the parent's FK times the mount, and the free-roll IK
// reaches poses of the mounted camera.
TEST(CameraMount, BundledCameraAsAMountAndOffAxisIk) {
  const Robot builtin = bundled("ur5");
  const Robot flange = Robot::from_urdf_file(kData + "/robots/ur5.urdf", "base_link", "flange");
  std::mt19937_64 rng(14);
  // The URDF's flange -> camera_optical_frame, from the chain at any configuration.
  const Eigen::VectorXd q0 = random_configuration(builtin, rng);
  const Eigen::Isometry3d mount = flange.fk(q0).inverse() * builtin.fk(q0);
  const Robot mounted = flange.with_camera_mount("", mount);
  EXPECT_EQ(mounted.tip_link(), Robot::kMountedCameraLink);
  EXPECT_EQ(mounted.link_names().size(), flange.link_names().size() + 1);
  for (int k = 0; k < 100; ++k) {
    const Eigen::VectorXd q = random_configuration(builtin, rng);
    EXPECT_LE((mounted.fk(q).matrix() - builtin.fk(q).matrix()).cwiseAbs().maxCoeff(), 1e-12);
  }

  // Off axis: 8 cm sideways, tilted 20 degrees, on link_6 (fixed joints up to the flange tip).
  Eigen::Isometry3d off = Eigen::Isometry3d::Identity();
  off.translation() << 0.08, -0.03, 0.05;
  off.linear() = rpy_matrix({0.35, -0.2, 0.7});
  const Robot cam =
      flange.with_camera_mount("link_6", off, Eigen::Vector3d(0.05, 0.04, 0.06), Eigen::Vector3d(0, 0, -0.03));
  EXPECT_EQ(cam.collision_shapes().size(), flange.collision_shapes().size() + 1);
  EXPECT_EQ(cam.collision_shapes().back().link, static_cast<int>(cam.link_names().size()) - 1);
  KinematicsSolver solver(cam);
  int solved = 0;
  for (int k = 0; k < 50; ++k) {
    const Eigen::VectorXd q = random_configuration(cam, rng);
    std::vector<Eigen::Isometry3d> frames;
    solver.link_frames(q, frames);
    const auto wrist3 = std::find(cam.link_names().begin(), cam.link_names().end(), "link_6");
    const Eigen::Isometry3d expected = frames[static_cast<std::size_t>(wrist3 - cam.link_names().begin())] * off;
    EXPECT_LE((cam.fk(q).matrix() - expected.matrix()).cwiseAbs().maxCoeff(), 1e-12);
    // A goal with another roll about the optical axis: the IK reaches its position and axis.
    Eigen::Isometry3d goal = expected;
    goal.linear() = goal.linear() * Eigen::AngleAxisd(1.1, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    const auto sol = solver.ik(goal, Eigen::VectorXd::Zero(cam.dof()));
    if (!sol) continue;
    ++solved;
    const Eigen::Isometry3d got = cam.fk(*sol);
    EXPECT_LE((got.translation() - goal.translation()).norm(), 1e-6);
    EXPECT_LE(axis_angle(got.linear().col(2), goal.linear().col(2)), 1e-6);
  }
  EXPECT_GE(solved, 40);  // reachable by construction; the restarts find nearly all

  EXPECT_THROW(flange.with_camera_mount("no_such_link", off), InvalidArgument);
  EXPECT_THROW(flange.with_camera_mount("link_3", off), InvalidArgument);  // movable joints after it
  EXPECT_THROW(mounted.with_camera_mount("", off), InvalidArgument);       // mounted twice
}
