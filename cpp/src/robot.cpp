#include "sensorplan/robot.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <sstream>
#include <utility>

#include "detail/kdl_eigen.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/urdf.hpp"

namespace sensorplan {

namespace {

using detail::to_eigen;

KDL::Frame to_kdl(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d& R = t.linear();
  return {KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
          KDL::Vector(t.translation().x(), t.translation().y(), t.translation().z())};
}

}  // namespace

Robot::Robot(const Robot& other)
    : chain_(other.chain_),
      joint_names_(other.joint_names_),
      joint_types_(other.joint_types_),
      lower_(other.lower_),
      upper_(other.upper_),
      max_velocity_(other.max_velocity_),
      base_link_(other.base_link_),
      tip_link_(other.tip_link_),
      urdf_path_(other.urdf_path_),
      link_names_(other.link_names_),
      collision_shapes_(other.collision_shapes_) {}

Robot& Robot::operator=(const Robot& other) {
  if (this != &other) {
    Robot copy(other);
    *this = std::move(copy);
  }
  return *this;
}

Robot::Robot(Robot&&) noexcept = default;
Robot& Robot::operator=(Robot&&) noexcept = default;
Robot::~Robot() = default;

Robot Robot::from_urdf_file(const std::string& path, const std::string& base_link, const std::string& tip_link) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) SENSORPLAN_THROW(FileNotFound, path, ": URDF file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) SENSORPLAN_THROW(FileNotFound, path, ": URDF file cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string dir = fs::absolute(fs::path(path)).parent_path().string();
  Robot robot = from_urdf_string(buffer.str(), base_link, tip_link, path, dir);
  robot.urdf_path_ = fs::absolute(fs::path(path)).string();
  return robot;
}
Robot Robot::from_urdf_string(const std::string& xml, const std::string& base_link, const std::string& tip_link,
                              const std::string& source, const std::string& mesh_dir) {
  UrdfChain urdf = urdf_chain(xml, base_link, tip_link, source, mesh_dir);
  Robot robot;
  robot.chain_ = std::move(urdf.chain);
  robot.joint_names_ = std::move(urdf.joint_names);
  robot.joint_types_ = std::move(urdf.joint_types);
  robot.lower_ = Eigen::Map<Eigen::VectorXd>(urdf.lower.data(), urdf.lower.size());
  robot.upper_ = Eigen::Map<Eigen::VectorXd>(urdf.upper.data(), urdf.upper.size());
  robot.max_velocity_ = Eigen::Map<Eigen::VectorXd>(urdf.max_velocity.data(), urdf.max_velocity.size());
  robot.base_link_ = std::move(urdf.base_link);
  robot.tip_link_ = std::move(urdf.tip_link);
  robot.link_names_ = std::move(urdf.link_names);
  robot.collision_shapes_ = std::move(urdf.collision_shapes);
  return robot;
}

Robot Robot::from_dh(const std::vector<DhRow>& rows, const Eigen::Isometry3d& tool) {
  if (rows.empty()) SENSORPLAN_THROW(InvalidArgument, "DH table: at least one row is needed");
  if (!tool.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "DH table: the tool transform must be finite");
  Robot robot;
  robot.base_link_ = "base_link";
  robot.tip_link_ = "tool";
  robot.link_names_.push_back(robot.base_link_);
  const int n = static_cast<int>(rows.size());
  robot.lower_.resize(n);
  robot.upper_.resize(n);
  robot.max_velocity_.resize(n);
  for (int i = 0; i < n; ++i) {
    const DhRow& r = rows[i];
    const std::string where = "DH table row " + std::to_string(i + 1) + ": ";
    for (double v : {r.a, r.alpha, r.d, r.theta_offset}) {
      if (!std::isfinite(v)) SENSORPLAN_THROW(InvalidArgument, where, "a, alpha, d and theta_offset must be finite");
    }
    if (!(r.lower < r.upper)) SENSORPLAN_THROW(InvalidArgument, where, "lower limit must be below upper limit");
    if (!(r.max_velocity > 0.0)) SENSORPLAN_THROW(InvalidArgument, where, "max_velocity must be > 0");
    const std::string joint = "joint_" + std::to_string(i + 1);
    // Standard DH: T_i = Rz(q_i + offset) Tz(d) Tx(a) Rx(alpha); KDL's Frame::DH is exactly that.
    robot.chain_.addSegment(KDL::Segment("link_" + std::to_string(i + 1), KDL::Joint(joint, KDL::Joint::RotZ),
                                         KDL::Frame::DH(r.a, r.alpha, r.d, r.theta_offset)));
    robot.link_names_.push_back("link_" + std::to_string(i + 1));
    robot.joint_names_.push_back(joint);
    robot.joint_types_.push_back(JointType::Revolute);
    robot.lower_[i] = r.lower;
    robot.upper_[i] = r.upper;
    robot.max_velocity_[i] = r.max_velocity;
  }
  robot.chain_.addSegment(KDL::Segment(robot.tip_link_, KDL::Joint("tool_mount", KDL::Joint::None), to_kdl(tool)));
  robot.link_names_.push_back(robot.tip_link_);
  return robot;
}

void Robot::check_configuration(const Eigen::VectorXd& q) const {
  if (q.size() != dof()) {
    SENSORPLAN_THROW(InvalidArgument, "joint configuration has ", q.size(), " values, the robot has ", dof(),
                     " joints");
  }
  if (!q.allFinite()) SENSORPLAN_THROW(InvalidArgument, "joint configuration must be finite (got NaN or inf)");
}

bool Robot::within_limits(const Eigen::VectorXd& q, double tolerance) const {
  return q.size() == dof() &&
         ((q.array() >= lower_.array() - tolerance) && (q.array() <= upper_.array() + tolerance)).all();
}

Eigen::Isometry3d Robot::fk(const Eigen::VectorXd& q) const {
  check_configuration(q);
  std::lock_guard<std::mutex> lock(*fk_mutex_);
  KDL::ChainFkSolverPos_recursive solver(chain_);
  KDL::JntArray jq(dof());
  jq.data = q;
  KDL::Frame f;
  solver.JntToCart(jq, f);
  return to_eigen(f);
}

}  // namespace sensorplan
