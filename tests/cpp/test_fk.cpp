// The forward-kinematics kernel (fk.hpp) against KDL's ChainFkSolverPos_recursive and
// ChainJntToJacSolver, the reference it is built from: tip poses, every link frame and the
// Jacobian's axes on random configurations of the bundled robots, the real UR5 and Panda
// descriptions, DH tables and random URDF chains (any axis, prismatic and fixed joints); and the
// same through KinematicsSolver::fk and link_frames.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "kinematics_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/fk.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

namespace {

const std::string kErd = std::string(SENSORPLAN_DATA_DIR) + "/../../../tests/data/example-robot-data/robots";

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()(r) = f.p(r);
  }
  return t;
}

double difference(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

struct Case {
  std::string label;
  Robot robot;
};

std::vector<Case> robots() {
  std::vector<Case> out;
  for (const char* name : {"puma560", "ur5"}) {
    const std::string path = kData + "/robots/" + name + ".urdf";
    out.push_back({std::string(name) + " camera", Robot::from_urdf_file(path, "base_link", "camera_optical_frame")});
    out.push_back({std::string(name) + " flange", Robot::from_urdf_file(path, "base_link", "flange")});
  }
  const Robot ur5 = Robot::from_urdf_file(kErd + "/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0");
  out.push_back({"real ur5", ur5});
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() << 0.03, -0.05, 0.04;
  mount.linear() = rpy_matrix({-0.3, 0.1, 0.7});
  out.push_back({"real ur5 mounted camera", ur5.with_camera_mount("tool0", mount)});
  out.push_back(
      {"panda", Robot::from_urdf_file(kErd + "/panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp")});
  const std::vector<DhRow> rows = {{0.1, 1.2, 0.3, 0.2, -3, 3, 1},
                                   {0.4, -0.7, 0.0, -0.4, -2, 2, 1},
                                   {0.0, 1.5707963267948966, 0.25, 0.0, -3, 3, 1},
                                   {-0.2, 0.0, 0.1, 1.0, -3, 3, 1}};
  Eigen::Isometry3d tool = Eigen::Isometry3d::Identity();
  tool.translation() << 0.01, 0.02, 0.1;
  tool.linear() = rpy_matrix({0.3, -0.2, 1.0});
  out.push_back({"dh", Robot::from_dh(rows, tool)});
  // Random URDF chains: axes along the link's own axes (the kernel's short form) and anywhere.
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const char* types[] = {"revolute", "continuous", "prismatic", "fixed"};
  for (int c = 0; c < 6; ++c) {
    std::vector<RandomJoint> joints;
    for (int j = 0; j < 7; ++j) {
      RandomJoint joint;
      joint.type = types[(c + 3 * j) % 4];
      joint.xyz = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 0.3;
      joint.rpy = Eigen::Vector3d(u(rng), u(rng), u(rng)) * 3.0;
      if (c % 2 == 0) {
        joint.axis = Eigen::Vector3d::Zero();
        joint.axis[j % 3] = j % 2 ? -1.0 : 1.0;
      } else {
        joint.axis = Eigen::Vector3d(u(rng), u(rng), u(rng));
      }
      joints.push_back(joint);
    }
    out.push_back({"random urdf " + std::to_string(c), Robot::from_urdf_string(urdf_of(joints))});
  }
  return out;
}

Eigen::VectorXd random_q(const Robot& robot, std::mt19937_64& rng) {
  // Beyond the limits too: the kernel is the chain's FK for any angle.
  Eigen::VectorXd q = random_configuration(robot, rng);
  std::uniform_real_distribution<double> far(-7.0, 7.0);
  if (rng() % 4 == 0) {
    for (int j = 0; j < q.size(); ++j) q[j] = far(rng);
  }
  return q;
}

}  // namespace

TEST(ChainFk, AgreesWithKdlOnEveryLinkFrameAndTheJacobian) {
  for (const Case& c : robots()) {
    const KDL::Chain chain = c.robot.chain();  // a private copy: KDL joints cache their last pose
    const ChainFk kernel(chain);
    ASSERT_EQ(kernel.dof(), c.robot.dof()) << c.label;
    ASSERT_EQ(kernel.segments(), static_cast<int>(chain.getNrOfSegments())) << c.label;
    KDL::ChainFkSolverPos_recursive fk(chain);
    KDL::ChainJntToJacSolver jac(chain);
    std::mt19937_64 rng(5);
    const int n = c.robot.dof();
    std::vector<Eigen::Isometry3d> frames(static_cast<std::size_t>(kernel.segments()) + 1);
    std::vector<Eigen::Vector3d> axes(static_cast<std::size_t>(n)), points(static_cast<std::size_t>(n));
    double worst = 0.0;
    for (int k = 0; k < 300; ++k) {
      const Eigen::VectorXd q = random_q(c.robot, rng);
      KDL::JntArray jq(static_cast<unsigned>(n));
      jq.data = q;
      KDL::Frame f;
      ASSERT_GE(fk.JntToCart(jq, f), 0);
      const Eigen::Isometry3d reference = to_eigen(f);
      worst = std::max(worst, difference(kernel.tip(q.data()), reference));
      kernel.link_frames(q.data(), frames.data());
      EXPECT_EQ(difference(frames[0], Eigen::Isometry3d::Identity()), 0.0);
      for (int s = 1; s <= kernel.segments(); ++s) {
        ASSERT_GE(fk.JntToCart(jq, f, s), 0);
        worst = std::max(worst, difference(frames[static_cast<std::size_t>(s)], to_eigen(f)));
        // An isometry: the last row is exactly (0 0 0 1).
        EXPECT_EQ(frames[static_cast<std::size_t>(s)].matrix().row(3), Eigen::RowVector4d(0, 0, 0, 1));
      }
      // The geometric Jacobian (reference point at the tip, base frame) from the axes and points.
      Eigen::Isometry3d tip;
      kernel.tip_and_axes(q.data(), tip, axes.data(), points.data());
      worst = std::max(worst, difference(tip, reference));
      KDL::Jacobian J(static_cast<unsigned>(n));
      ASSERT_GE(jac.JntToJac(jq, J), 0);
      for (int j = 0; j < n; ++j) {
        Eigen::Matrix<double, 6, 1> column;
        if (kernel.revolute(j)) {
          column << axes[j].cross(tip.translation() - points[j]), axes[j];
        } else {
          column << axes[j], Eigen::Vector3d::Zero();
        }
        worst = std::max(worst, (column - J.data.col(j)).cwiseAbs().maxCoeff());
      }
    }
    EXPECT_LE(worst, 1e-12) << c.label;
  }
}

TEST(ChainFk, KinematicsSolverUsesItForFkAndLinkFrames) {
  for (const Case& c : robots()) {
    KinematicsSolver solver(c.robot);
    const KDL::Chain chain = c.robot.chain();
    KDL::ChainFkSolverPos_recursive fk(chain);
    std::mt19937_64 rng(8);
    std::vector<Eigen::Isometry3d> frames;
    for (int k = 0; k < 50; ++k) {
      const Eigen::VectorXd q = random_q(c.robot, rng);
      EXPECT_LE(difference(solver.fk(q), c.robot.fk(q)), 1e-12) << c.label;
      solver.link_frames(q, frames);
      ASSERT_EQ(frames.size(), c.robot.link_names().size()) << c.label;
      KDL::JntArray jq(static_cast<unsigned>(c.robot.dof()));
      jq.data = q;
      for (std::size_t s = 1; s < frames.size(); ++s) {
        KDL::Frame f;
        fk.JntToCart(jq, f, static_cast<int>(s));
        EXPECT_LE(difference(frames[s], to_eigen(f)), 1e-12) << c.label << " link " << c.robot.link_names()[s];
      }
    }
    EXPECT_THROW(solver.fk(Eigen::VectorXd::Zero(c.robot.dof() + 1)), InvalidArgument);
  }
}
