// Kinematics against independent references: FK of random URDF chains against a direct Eigen
// composition of the same origins and axis rotations, DH robots against the DH formula, IK round trips.
#include <gtest/gtest.h>

#include <random>
#include <sstream>

#include "sensorplan/errors.hpp"
#include "sensorplan/kinematics.hpp"
#include "sensorplan/parallel.hpp"

using namespace sensorplan;

namespace {

const std::string kData = SENSORPLAN_DATA_DIR;

struct RandomJoint {
  std::string type;  // revolute, continuous, prismatic, fixed
  Eigen::Vector3d xyz, rpy, axis;
};

Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

std::string urdf_of(const std::vector<RandomJoint>& joints) {
  std::ostringstream x;
  x.precision(17);
  x << "<robot name='random'><link name='l0'/>";
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const auto& j = joints[i];
    x << "<link name='l" << i + 1 << "'/><joint name='j" << i + 1 << "' type='" << j.type << "'>"
      << "<parent link='l" << i << "'/><child link='l" << i + 1 << "'/>"
      << "<origin xyz='" << j.xyz.transpose() << "' rpy='" << j.rpy.transpose() << "'/>";
    if (j.type != "fixed") x << "<axis xyz='" << j.axis.transpose() << "'/>";
    if (j.type == "revolute" || j.type == "prismatic") x << "<limit lower='-3' upper='3' velocity='1' effort='1'/>";
    x << "</joint>";
  }
  x << "</robot>";
  return x.str();
}

// The URDF semantics, written directly: T = prod origin_i * motion_i(q_i).
Eigen::Isometry3d reference_fk(const std::vector<RandomJoint>& joints, const Eigen::VectorXd& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  int k = 0;
  for (const auto& j : joints) {
    Eigen::Isometry3d origin = Eigen::Isometry3d::Identity();
    origin.linear() = rpy_matrix(j.rpy);
    origin.translation() = j.xyz;
    T = T * origin;
    if (j.type == "fixed") continue;
    const Eigen::Vector3d axis = j.axis.normalized();
    Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
    if (j.type == "prismatic") {
      motion.translation() = q[k++] * axis;
    } else {
      motion.linear() = Eigen::AngleAxisd(q[k++], axis).toRotationMatrix();
    }
    T = T * motion;
  }
  return T;
}

// Standard DH: T_i = Rz(q + offset) Tz(d) Tx(a) Rx(alpha).
Eigen::Isometry3d dh_fk(const std::vector<DhRow>& rows, const Eigen::Isometry3d& tool, const Eigen::VectorXd& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    T = T * Eigen::AngleAxisd(q[i] + r.theta_offset, Eigen::Vector3d::UnitZ()) *
        Eigen::Translation3d(r.a, 0, r.d) * Eigen::AngleAxisd(r.alpha, Eigen::Vector3d::UnitX());
  }
  return T * tool;
}

Eigen::VectorXd random_configuration(const Robot& robot, std::mt19937_64& rng) {
  Eigen::VectorXd q(robot.dof());
  for (int j = 0; j < robot.dof(); ++j) q[j] = std::uniform_real_distribution<double>(robot.lower()[j], robot.upper()[j])(rng);
  return q;
}

double axis_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

Robot bundled(const std::string& name) {
  return Robot::from_urdf_file(kData + "/robots/" + name + ".urdf", "base_link", "camera_optical_frame");
}

}  // namespace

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

TEST(Kinematics, DhFkMatchesDhFormula) {
  const std::vector<DhRow> rows = {{0.1, 1.2, 0.3, 0.2, -3, 3, 1}, {0.4, -0.7, 0.0, -0.4, -2, 2, 1},
                                   {0.0, 1.5707963267948966, 0.25, 0.0, -3, 3, 1}};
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
