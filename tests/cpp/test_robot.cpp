// Robot: DH robots against the DH formula, and the documented errors of its factories and FK.
#include <gtest/gtest.h>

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
