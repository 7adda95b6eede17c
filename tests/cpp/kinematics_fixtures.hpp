// Fixtures of the kinematics tests (test_urdf.cpp, test_robot.cpp, test_ik.cpp): random URDF chains
// with their FK written directly, the DH formula, random configurations, the bundled robots.
#pragma once

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sensorplan/robot.hpp"

namespace kinematics_fixtures {

using namespace sensorplan;

inline const std::string kData = SENSORPLAN_DATA_DIR;

struct RandomJoint {
  std::string type;  // revolute, continuous, prismatic, fixed
  Eigen::Vector3d xyz, rpy, axis;
};

inline Eigen::Matrix3d rpy_matrix(const Eigen::Vector3d& rpy) {
  return (Eigen::AngleAxisd(rpy.z(), Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(rpy.y(), Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(rpy.x(), Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

inline std::string urdf_of(const std::vector<RandomJoint>& joints) {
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
inline Eigen::Isometry3d reference_fk(const std::vector<RandomJoint>& joints, const Eigen::VectorXd& q) {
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
inline Eigen::Isometry3d dh_fk(const std::vector<DhRow>& rows, const Eigen::Isometry3d& tool,
                               const Eigen::VectorXd& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    T = T * Eigen::AngleAxisd(q[i] + r.theta_offset, Eigen::Vector3d::UnitZ()) * Eigen::Translation3d(r.a, 0, r.d) *
        Eigen::AngleAxisd(r.alpha, Eigen::Vector3d::UnitX());
  }
  return T * tool;
}

inline Eigen::VectorXd random_configuration(const Robot& robot, std::mt19937_64& rng) {
  Eigen::VectorXd q(robot.dof());
  for (int j = 0; j < robot.dof(); ++j)
    q[j] = std::uniform_real_distribution<double>(robot.lower()[j], robot.upper()[j])(rng);
  return q;
}

inline double axis_angle(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

inline Robot bundled(const std::string& name) {
  return Robot::from_urdf_file(kData + "/robots/" + name + ".urdf", "base_link", "camera_optical_frame");
}

}  // namespace kinematics_fixtures
