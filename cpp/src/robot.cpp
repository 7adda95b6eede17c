#include "sensorplan/robot.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <sstream>
#include <utility>

#include "detail/kdl_eigen.hpp"
#include "sensorplan/closed_form_ik.hpp"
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
      collision_shapes_(other.collision_shapes_),
      closed_form_(other.closed_form_),
      numeric_ik_(other.numeric_ik_) {}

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

Robot Robot::from_urdf_file(const std::string& path, const std::string& base_link, const std::string& tip_link,
                            const std::vector<std::string>& package_dirs) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) SENSORPLAN_THROW(FileNotFound, path, ": URDF file not found");
  std::ifstream in(path, std::ios::binary);
  if (!in) SENSORPLAN_THROW(FileNotFound, path, ": URDF file cannot be read");
  std::stringstream buffer;
  buffer << in.rdbuf();
  const std::string dir = fs::absolute(fs::path(path)).parent_path().string();
  Robot robot = from_urdf_string(buffer.str(), base_link, tip_link, path, dir, package_dirs);
  robot.urdf_path_ = fs::absolute(fs::path(path)).string();
  return robot;
}
Robot Robot::from_urdf_string(const std::string& xml, const std::string& base_link, const std::string& tip_link,
                              const std::string& source, const std::string& mesh_dir,
                              const std::vector<std::string>& package_dirs) {
  PackageSearch search;
  search.package_dirs = package_dirs;
  search.urdf_dir = mesh_dir;
  UrdfChain urdf = urdf_chain(xml, base_link, tip_link, source, search);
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
  robot.detect_closed_form();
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
  robot.detect_closed_form();
  return robot;
}

Robot Robot::with_camera_mount(const std::string& parent, const Eigen::Isometry3d& mount,
                               const Eigen::Vector3d& body_size, const Eigen::Vector3d& body_offset) const {
  const std::string link = parent.empty() ? tip_link_ : parent;
  if (!mount.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "camera mount: the transform must be finite");
  if (!body_size.allFinite() || !body_offset.allFinite() || body_size.minCoeff() < 0.0) {
    SENSORPLAN_THROW(InvalidArgument, "camera body: size must be >= 0 and offset finite");
  }
  const auto it = std::find(link_names_.begin(), link_names_.end(), link);
  if (it == link_names_.end()) {
    std::ostringstream names;
    for (std::size_t i = 0; i < link_names_.size(); ++i) names << (i ? ", " : "") << link_names_[i];
    SENSORPLAN_THROW(InvalidArgument, "camera mount: parent '", link, "' is not a link of the chain ", base_link_,
                     " -> ", tip_link_, " (its links: ", names.str(), ")");
  }
  if (std::find(link_names_.begin(), link_names_.end(), kMountedCameraLink) != link_names_.end()) {
    SENSORPLAN_THROW(InvalidArgument, "camera mount: the chain already has a link '", kMountedCameraLink, "'");
  }
  // Segment s ends at link_names_[s + 1]: the segments after the parent are those from index p on.
  const std::size_t p = static_cast<std::size_t>(it - link_names_.begin());
  KDL::Frame parent_to_tip = KDL::Frame::Identity();
  for (std::size_t s = p; s < chain_.segments.size(); ++s) {
    const KDL::Segment& seg = chain_.segments[s];
    if (seg.getJoint().getType() != KDL::Joint::None) {
      SENSORPLAN_THROW(InvalidArgument, "camera mount: joint '", seg.getJoint().getName(), "' between parent '", link,
                       "' and the tip '", tip_link_,
                       "' moves; mount the camera on a link after the last movable joint");
    }
    parent_to_tip = parent_to_tip * seg.pose(0.0);
  }
  Robot out(*this);
  const KDL::Frame tip_to_camera = parent_to_tip.Inverse() * to_kdl(mount);
  out.chain_.addSegment(KDL::Segment(kMountedCameraLink, KDL::Joint("camera_mount", KDL::Joint::None), tip_to_camera));
  out.link_names_.push_back(kMountedCameraLink);
  out.tip_link_ = kMountedCameraLink;
  if (body_size.minCoeff() > 0.0) {
    CollisionShape body;
    body.kind = CollisionShape::Kind::Box;
    body.size = body_size;
    body.origin = Eigen::Isometry3d::Identity();
    body.origin.translation() = body_offset;
    body.link = static_cast<int>(out.link_names_.size()) - 1;
    body.link_name = kMountedCameraLink;
    out.collision_shapes_.push_back(body);
  }
  out.detect_closed_form();
  return out;
}

void Robot::detect_closed_form() {
  closed_form_.reset();
  for (JointType t : joint_types_) {
    if (t == JointType::Prismatic) return;
  }
  // Limits beyond a few turns (a fuzzed URDF's 1e19) keep the numeric solver and its guarded wrapping.
  for (int i = 0; i < dof(); ++i) {
    if (!(std::abs(lower_[i]) < 1e3 && std::abs(upper_[i]) < 1e3)) return;
  }
  closed_form_ = ClosedFormIk::detect(chain_);
}

std::string Robot::ik_solver() const {
  const ClosedFormIk* c = closed_form();
  return c ? c->name() : "numeric";
}

Robot Robot::with_ik_solver(const std::string& choice) const {
  if (choice != "auto" && choice != "numeric") {
    SENSORPLAN_THROW(InvalidArgument, "ik solver must be \"auto\" or \"numeric\", got \"", choice, "\"");
  }
  Robot out(*this);
  out.numeric_ik_ = choice == "numeric";
  return out;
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
