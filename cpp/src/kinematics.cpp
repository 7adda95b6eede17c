#include "sensorplan/kinematics.hpp"

#include <console_bridge/console.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <limits>
#include <random>
#include <sstream>
#include <urdf_parser/urdf_parser.h>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

// ---------------------------------------------------------------------------------------------------
// Conversions

KDL::Vector to_kdl(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

KDL::Frame to_kdl(const urdf::Pose& p) {
  return {KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w), to_kdl(p.position)};
}

Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()(r) = f.p(r);
  }
  return t;
}

Eigen::Isometry3d to_eigen(const urdf::Pose& p) { return to_eigen(to_kdl(p)); }

KDL::Frame to_kdl(const Eigen::Isometry3d& t) {
  const Eigen::Matrix3d& R = t.linear();
  return {KDL::Rotation(R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2)),
          KDL::Vector(t.translation().x(), t.translation().y(), t.translation().z())};
}

// urdfdom reports parse errors through console_bridge and returns null. Collect them during one parse
// so the exception can say what was wrong. console_bridge's handler is global: serialise parses.
class CollectingHandler : public console_bridge::OutputHandler {
 public:
  void log(const std::string& text, console_bridge::LogLevel level, const char*, int) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) messages_ << (messages_.tellp() > 0 ? "; " : "") << text;
  }
  std::string text() const { return messages_.str(); }

 private:
  std::ostringstream messages_;
};

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& xml, const std::string& source) {
  static std::mutex parse_mutex;
  std::lock_guard<std::mutex> lock(parse_mutex);
  CollectingHandler handler;
  console_bridge::useOutputHandler(&handler);
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(xml);
  } catch (const std::exception& e) {
    console_bridge::restorePreviousOutputHandler();
    SENSORPLAN_THROW(ParseError, source, ": malformed URDF: ", e.what());
  }
  console_bridge::restorePreviousOutputHandler();
  if (!model) {
    const std::string why = handler.text();
    SENSORPLAN_THROW(ParseError, source, ": malformed URDF: ", why.empty() ? "urdfdom could not parse it" : why);
  }
  return model;
}

const char* joint_type_name(int type) {
  switch (type) {
    case urdf::Joint::FLOATING: return "floating";
    case urdf::Joint::PLANAR: return "planar";
    default: return "unknown";
  }
}

std::string resolve_mesh_path(const std::string& filename, const std::string& mesh_dir, const std::string& source,
                              const std::string& link) {
  namespace fs = std::filesystem;
  std::string name = filename;
  for (const char* scheme : {"file://", "package://"}) {
    if (name.rfind(scheme, 0) == 0) name = name.substr(std::string(scheme).size());
  }
  fs::path p(name);
  if (p.is_relative()) p = fs::path(mesh_dir) / p;
  if (!fs::exists(p)) {
    SENSORPLAN_THROW(FileNotFound, source, ": link '", link, "': collision mesh '", filename, "' not found (looked at ",
                     p.string(), ")");
  }
  return fs::absolute(p).string();
}

void append_collision_shapes(const urdf::Link& link, int link_index, const std::string& mesh_dir,
                             const std::string& source, std::vector<CollisionShape>& out) {
  for (const auto& collision : link.collision_array) {
    if (!collision || !collision->geometry) continue;
    CollisionShape shape;
    shape.link = link_index;
    shape.link_name = link.name;
    shape.origin = to_eigen(collision->origin);
    const auto& g = *collision->geometry;
    switch (g.type) {
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(g);
        shape.kind = CollisionShape::Kind::Box;
        shape.size = {box.dim.x, box.dim.y, box.dim.z};
        break;
      }
      case urdf::Geometry::CYLINDER: {
        const auto& cyl = static_cast<const urdf::Cylinder&>(g);
        shape.kind = CollisionShape::Kind::Cylinder;
        shape.size = {cyl.radius, cyl.length, 0.0};
        break;
      }
      case urdf::Geometry::SPHERE: {
        const auto& sphere = static_cast<const urdf::Sphere&>(g);
        shape.kind = CollisionShape::Kind::Sphere;
        shape.size = {sphere.radius, 0.0, 0.0};
        break;
      }
      case urdf::Geometry::MESH: {
        const auto& mesh = static_cast<const urdf::Mesh&>(g);
        shape.kind = CollisionShape::Kind::Mesh;
        shape.size = {mesh.scale.x, mesh.scale.y, mesh.scale.z};
        shape.mesh_path = resolve_mesh_path(mesh.filename, mesh_dir, source, link.name);
        break;
      }
    }
    if (!shape.size.allFinite() || (shape.kind != CollisionShape::Kind::Mesh && shape.size.maxCoeff() <= 0.0)) {
      SENSORPLAN_THROW(ParseError, source, ": link '", link.name, "': collision geometry has non-positive size");
    }
    out.push_back(std::move(shape));
  }
}

// Wraps a revolute angle by multiples of 2 pi into [lo, hi], choosing the candidate nearest to `near`.
// Returns false when no multiple lands inside the limits.
bool wrap_into_limits(double& q, double lo, double hi, double near) {
  constexpr double two_pi = 2.0 * M_PI;
  double candidate = lo + std::fmod(std::fmod(q - lo, two_pi) + two_pi, two_pi);
  bool found = false;
  double best = q;
  for (; candidate <= hi + 1e-12; candidate += two_pi) {
    if (!found || std::abs(candidate - near) < std::abs(best - near)) best = candidate;
    found = true;
  }
  if (found) q = std::min(std::max(best, lo), hi);
  return found;
}


}  // namespace

// -----------------------------------------------------------------------------------------------------
// Robot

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
  const auto model = parse_urdf(xml, source);
  const auto root = model->getRoot();
  if (!root) SENSORPLAN_THROW(ParseError, source, ": URDF has no root link");

  const std::string base = base_link.empty() ? root->name : base_link;
  std::string tip = tip_link;
  if (tip.empty()) {
    // The single leaf below the base: a serial robot has exactly one.
    auto link = model->getLink(base);
    while (link && link->child_links.size() == 1) link = link->child_links.front();
    if (!link || !link->child_links.empty()) {
      SENSORPLAN_THROW(InvalidArgument, source, ": the tree branches below '", base, "'; name the tip_link");
    }
    tip = link->name;
  }
  if (!model->getLink(base)) SENSORPLAN_THROW(InvalidArgument, source, ": base_link '", base, "' is not a link of the URDF");
  if (!model->getLink(tip)) SENSORPLAN_THROW(InvalidArgument, source, ": tip_link '", tip, "' is not a link of the URDF");

  // Walk from the tip up to the base, then build the chain top-down (as kdl_parser does).
  std::vector<urdf::JointConstSharedPtr> joints;
  for (auto link = model->getLink(tip); link->name != base;) {
    const auto joint = link->parent_joint;
    if (!joint) {
      SENSORPLAN_THROW(InvalidArgument, source, ": tip_link '", tip, "' is not below base_link '", base, "'");
    }
    joints.push_back(joint);
    link = model->getLink(joint->parent_link_name);
  }
  std::reverse(joints.begin(), joints.end());

  Robot robot;
  robot.base_link_ = base;
  robot.tip_link_ = tip;
  robot.link_names_.push_back(base);
  append_collision_shapes(*model->getLink(base), 0, mesh_dir, source, robot.collision_shapes_);
  std::vector<double> lower, upper, velocity;
  for (const auto& joint : joints) {
    const std::string& name = joint->name;
    if (joint->type == urdf::Joint::FLOATING || joint->type == urdf::Joint::PLANAR ||
        joint->type == urdf::Joint::UNKNOWN) {
      SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' is ", joint_type_name(joint->type),
                       "; only revolute, continuous, prismatic and fixed joints are supported");
    }
    if (joint->mimic) {
      SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' is a mimic joint, which is not supported");
    }
    const KDL::Frame origin = to_kdl(joint->parent_to_joint_origin_transform);
    KDL::Joint kdl_joint(name, KDL::Joint::None);
    if (joint->type != urdf::Joint::FIXED) {
      KDL::Vector axis = to_kdl(joint->axis);
      const double norm = axis.Norm();
      if (!(norm > 1e-12) || !std::isfinite(norm)) {
        SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' has a zero or invalid axis");
      }
      axis = axis / norm;  // URDF allows unnormalised axes; KDL's joint pose assumes unit ones
      const bool prismatic = joint->type == urdf::Joint::PRISMATIC;
      kdl_joint = KDL::Joint(name, origin.p, origin.M * axis, prismatic ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
      const auto& limits = joint->limits;
      double lo = -M_PI, hi = M_PI, vmax = std::numeric_limits<double>::infinity();
      if (joint->type == urdf::Joint::CONTINUOUS) {
        robot.joint_types_.push_back(JointType::Continuous);
      } else {
        if (!limits) SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' has no <limit> element");
        lo = limits->lower;
        hi = limits->upper;
        // urdfdom reads a missing lower or upper attribute as 0, so an empty range means it was left out.
        if (!(lo < hi)) {
          SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' has lower limit ", lo,
                           " not below upper limit ", hi, " (a missing lower/upper attribute reads as 0)");
        }
        robot.joint_types_.push_back(prismatic ? JointType::Prismatic : JointType::Revolute);
      }
      if (limits && limits->velocity > 0.0) vmax = limits->velocity;
      robot.joint_names_.push_back(name);
      lower.push_back(lo);
      upper.push_back(hi);
      velocity.push_back(vmax);
    }
    robot.chain_.addSegment(KDL::Segment(joint->child_link_name, kdl_joint, origin));
    robot.link_names_.push_back(joint->child_link_name);
    append_collision_shapes(*model->getLink(joint->child_link_name), static_cast<int>(robot.link_names_.size()) - 1,
                            mesh_dir, source, robot.collision_shapes_);
  }
  if (robot.joint_names_.empty()) {
    SENSORPLAN_THROW(InvalidArgument, source, ": no movable joint between '", base, "' and '", tip, "'");
  }
  robot.lower_ = Eigen::Map<Eigen::VectorXd>(lower.data(), lower.size());
  robot.upper_ = Eigen::Map<Eigen::VectorXd>(upper.data(), upper.size());
  robot.max_velocity_ = Eigen::Map<Eigen::VectorXd>(velocity.data(), velocity.size());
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
    SENSORPLAN_THROW(InvalidArgument, "joint configuration has ", q.size(), " values, the robot has ", dof(), " joints");
  }
  if (!q.allFinite()) SENSORPLAN_THROW(InvalidArgument, "joint configuration must be finite (got NaN or inf)");
}

bool Robot::within_limits(const Eigen::VectorXd& q, double tolerance) const {
  return q.size() == dof() && ((q.array() >= lower_.array() - tolerance) && (q.array() <= upper_.array() + tolerance)).all();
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

// -----------------------------------------------------------------------------------------------------
// KinematicsSolver

// The chain in a form for the IK's inner loop: fixed-size Eigen, no allocation, no KDL joint caches.
// KDL's own LMA solver costs ~8 us per iteration on this chain (dynamic-size SVD, KDL frames); this
// evaluation with Levenberg-Marquardt on 6x6 normal equations costs well under 1 us. KDL stays the
// model and the final, independent check of every solution (KinematicsSolver::fk).
struct IkLink {
  int motion = 0;  // 0 fixed, 1 revolute, 2 prismatic
  Eigen::Vector3d axis = Eigen::Vector3d::Zero(), origin = Eigen::Vector3d::Zero();  // parent frame
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();  // segment frame at q = 0
};

constexpr int kMaxIkDof = 16;
using IkJacobian = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxIkDof>;
using IkVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxIkDof, 1>;
using IkMatrix = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxIkDof, kMaxIkDof>;

struct KinematicsSolver::Impl {
  KDL::Chain chain;  // private copy: KDL joints cache their last pose
  KDL::ChainFkSolverPos_recursive fk;
  KDL::JntArray q_in;
  std::vector<IkLink> links;
  std::mt19937_64 rng;

  // The reach bound (may_reach): points fixed in the base, on the last joint axis (in the tip frame),
  // and the most the distance between them can be. Unbounded with a prismatic joint.
  bool bounded = false;
  Eigen::Vector3d shoulder = Eigen::Vector3d::Zero(), wrist_in_tip = Eigen::Vector3d::Zero();
  double reach = std::numeric_limits<double>::infinity();

  explicit Impl(const Robot& robot) : chain(robot.chain_), fk(chain), q_in(robot.dof()) {
    for (const auto& seg : chain.segments) {
      IkLink link;
      const KDL::Joint& j = seg.getJoint();
      const KDL::Frame tip = seg.getFrameToTip();  // the segment's frame at q = 0
      link.tip = to_eigen(tip);
      if (j.getType() != KDL::Joint::None) {
        const KDL::Vector a = j.JointAxis(), o = j.JointOrigin();
        link.axis = Eigen::Vector3d(a.x(), a.y(), a.z()).normalized();
        link.origin = Eigen::Vector3d(o.x(), o.y(), o.z());
        const bool prismatic = j.getType() == KDL::Joint::TransAxis || j.getType() == KDL::Joint::TransX ||
                               j.getType() == KDL::Joint::TransY || j.getType() == KDL::Joint::TransZ;
        link.motion = prismatic ? 2 : 1;
      }
      links.push_back(link);
    }
    bound_reach();
  }

  // For revolute joints k and k+1, a point on axis k and a point on axis k+1 are both fixed in the
  // link between them, so their distance never changes; along the chain the triangle inequality then
  // bounds the distance from a point on the first axis to one on the last by the sum of those
  // distances. The points are chosen along their axes to make the sum small (a convex function of
  // their positions on the axes, minimised coordinate-wise; any choice gives a valid bound).
  void bound_reach() {
    std::vector<Eigen::Vector3d> points, axes;
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    for (const IkLink& link : links) {
      if (link.motion == 2) return;
      if (link.motion == 1) {
        points.push_back(T * link.origin);
        axes.push_back(T.linear() * link.axis);
      }
      T = T * link.tip;
    }
    const std::size_t n = points.size();
    if (n < 2) return;
    std::vector<double> t(n, 0.0);
    auto on_axis = [&](std::size_t k, double tk) -> Eigen::Vector3d { return points[k] + tk * axes[k]; };
    auto local = [&](std::size_t k, double tk) {  // the terms of the sum that involve point k
      double sum = 0.0;
      if (k > 0) sum += (on_axis(k, tk) - on_axis(k - 1, t[k - 1])).norm();
      if (k + 1 < n) sum += (on_axis(k + 1, t[k + 1]) - on_axis(k, tk)).norm();
      return sum;
    };
    double span = 1.0;
    for (std::size_t k = 1; k < n; ++k) span += (points[k] - points[k - 1]).norm();
    for (int sweep = 0; sweep < 50; ++sweep) {
      for (std::size_t k = 0; k < n; ++k) {
        double lo = t[k] - span, hi = t[k] + span;  // golden-section search of a convex function
        constexpr double kGolden = 0.6180339887498949;
        for (int it = 0; it < 100 && hi - lo > 1e-12; ++it) {
          const double a = hi - kGolden * (hi - lo), b = lo + kGolden * (hi - lo);
          if (local(k, a) < local(k, b)) {
            hi = b;
          } else {
            lo = a;
          }
        }
        if (local(k, 0.5 * (lo + hi)) < local(k, t[k])) t[k] = 0.5 * (lo + hi);
      }
    }
    reach = 0.0;
    for (std::size_t k = 1; k < n; ++k) reach += (on_axis(k, t[k]) - on_axis(k - 1, t[k - 1])).norm();
    shoulder = on_axis(0, t[0]);
    wrist_in_tip = T.inverse(Eigen::Isometry) * on_axis(n - 1, t[n - 1]);
    bounded = true;
  }

  // Tip pose and the geometric Jacobian (rows: linear velocity, angular velocity) in the base frame.
  void forward(const IkVector& q, Eigen::Isometry3d& T, IkJacobian& J) const {
    T.setIdentity();
    J.setZero(6, q.size());
    Eigen::Matrix<double, 3, kMaxIkDof> axes, points;
    std::array<int, kMaxIkDof> motions{};
    int k = 0;
    for (const IkLink& link : links) {
      if (link.motion != 0) {
        const Eigen::Vector3d axis_w = T.linear() * link.axis;
        axes.col(k) = axis_w;
        motions[k] = link.motion;
        points.col(k) = T * link.origin;
        Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
        if (link.motion == 1) {
          motion.linear() = Eigen::AngleAxisd(q[k], link.axis).toRotationMatrix();
          motion.translation() = link.origin - motion.linear() * link.origin;  // about the axis through origin
        } else {
          motion.translation() = q[k] * link.axis;
        }
        T = T * motion;
        ++k;
      }
      T = T * link.tip;
    }
    const Eigen::Vector3d p = T.translation();
    for (int i = 0; i < k; ++i) {
      if (motions[i] == 1) {
        J.block<3, 1>(0, i) = axes.col(i).cross(p - points.col(i));
        J.block<3, 1>(3, i) = axes.col(i);
      } else {
        J.block<3, 1>(0, i) = axes.col(i);
      }
    }
  }

};

namespace {

// Residual of the IK task and its Jacobian. Free roll: position and optical axis, r = (p - p_goal,
// z - z_goal), whose derivative in z is the angular velocity crossed with z: roll costs nothing.
// Full: position and the rotation vector of R_goal^T R.
double ik_residual(const Eigen::Isometry3d& T, const IkJacobian& J, const Eigen::Isometry3d& goal, bool free_roll,
                   Eigen::Matrix<double, 6, 1>& r, IkJacobian& Jr) {
  r.head<3>() = T.translation() - goal.translation();
  Jr = J;
  if (free_roll) {
    const Eigen::Vector3d z = T.linear().col(2);
    r.tail<3>() = z - goal.linear().col(2);
    for (int i = 0; i < J.cols(); ++i) Jr.block<3, 1>(3, i) = J.block<3, 1>(3, i).cross(z);
  } else {
    const Eigen::AngleAxisd err(T.linear() * goal.linear().transpose());
    r.tail<3>() = err.angle() * err.axis();
  }
  return r.squaredNorm();
}

}  // namespace

KinematicsSolver::KinematicsSolver(const Robot& robot, const IkOptions& options)
    : robot_(&robot), options_(options), impl_(std::make_unique<Impl>(robot)) {}

KinematicsSolver::~KinematicsSolver() = default;

Eigen::Isometry3d KinematicsSolver::fk(const Eigen::VectorXd& q) {
  robot_->check_configuration(q);
  impl_->q_in.data = q;
  KDL::Frame f;
  impl_->fk.JntToCart(impl_->q_in, f);
  return to_eigen(f);
}

void KinematicsSolver::link_frames(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& frames) {
  robot_->check_configuration(q);
  const auto& segments = impl_->chain.segments;
  frames.resize(segments.size() + 1);
  KDL::Frame f = KDL::Frame::Identity();
  frames[0] = Eigen::Isometry3d::Identity();
  int j = 0;
  for (std::size_t s = 0; s < segments.size(); ++s) {
    const auto& seg = segments[s];
    const bool moves = seg.getJoint().getType() != KDL::Joint::None;
    f = f * seg.pose(moves ? q[j++] : 0.0);
    frames[s + 1] = to_eigen(f);
  }
}

bool KinematicsSolver::converge(const Eigen::Isometry3d& goal, bool free_roll, Eigen::VectorXd& q) {
  // Levenberg-Marquardt with Marquardt's diagonal scaling.
  const int n = static_cast<int>(q.size());
  IkVector x = q, x_new(n);
  Eigen::Isometry3d T;
  IkJacobian J(6, n), Jr(6, n), J_new(6, n), Jr_new(6, n);
  Eigen::Matrix<double, 6, 1> r, r_new;
  impl_->forward(x, T, J);
  double cost = ik_residual(T, J, goal, free_roll, r, Jr);
  double lambda = 1e-3;
  constexpr double kConverged = 1e-22;  // |r| < 1e-11: far below the acceptance tolerances
  constexpr double kStalledAbove = 1e-6;
  for (int it = 0; it < options_.max_iterations && cost > kConverged; ++it) {
    const IkMatrix A = Jr.transpose() * Jr;
    const IkVector g = Jr.transpose() * r;
    IkMatrix damped = A;
    damped.diagonal() += lambda * A.diagonal().cwiseMax(1e-9);
    const IkVector step = -damped.ldlt().solve(g);
    x_new = x + step;
    impl_->forward(x_new, T, J_new);
    const double cost_new = ik_residual(T, J_new, goal, free_roll, r_new, Jr_new);
    if (cost_new < cost) {
      // Stalled far from the goal (the residual no longer shrinks by even 1% per accepted step while
      // the position is still off by more than ~1 mm): a local minimum of an unreachable pose.
      const bool stalled = cost_new > kStalledAbove && cost_new > 0.99 * cost;
      x = x_new;
      cost = cost_new;
      r = r_new;
      Jr = Jr_new;
      lambda = std::max(lambda * 0.2, 1e-12);
      if (step.squaredNorm() < 1e-30 || stalled) break;
    } else {
      lambda *= 8.0;
      if (lambda > 1e10) break;  // a local minimum away from the goal: give up this attempt
    }
  }
  q = x;
  return cost <= kConverged * 1e6;
}

bool KinematicsSolver::may_reach(const Eigen::Isometry3d& goal, bool free_roll) const {
  const Impl& k = *impl_;
  if (!k.bounded) return true;
  const Eigen::Vector3d& c = k.wrist_in_tip;
  double distance;
  if (free_roll) {
    // The roll is free: the wrist point lies on a circle of radius |c_xy| about the optical axis;
    // the distance is to the circle's nearest point.
    const Eigen::Vector3d z = goal.linear().col(2).normalized();
    const Eigen::Vector3d v = k.shoulder - (goal.translation() + c.z() * z);
    const double along = v.dot(z);
    const double across = (v - along * z).norm() - std::hypot(c.x(), c.y());
    distance = std::hypot(along, across);
  } else {
    distance = (goal * c - k.shoulder).norm();
  }
  // Slack for what the IK accepts: the tolerances, and rounding.
  const double slack = 1e-6 + options_.position_tolerance + options_.axis_tolerance * c.norm() + 1e-12 * k.reach;
  return distance <= k.reach + slack;
}

std::optional<Eigen::VectorXd> KinematicsSolver::ik(const Eigen::Isometry3d& goal, const Eigen::VectorXd& seed,
                                                    bool free_roll) {
  last_attempts_ = 0;
  robot_->check_configuration(seed);
  if (!goal.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "IK goal pose must be finite");
  Eigen::Isometry3d target = goal;
  target.linear().col(2).normalize();
  const Eigen::Vector3d goal_z = target.linear().col(2);
  const Eigen::VectorXd& lo = robot_->lower();
  const Eigen::VectorXd& hi = robot_->upper();
  const auto& types = robot_->joint_types();
  const int n = robot_->dof();
  if (n > kMaxIkDof) SENSORPLAN_THROW(InvalidArgument, "IK supports up to ", kMaxIkDof, " joints, the robot has ", n);

  if (options_.reach_check && !may_reach(target, free_roll)) return std::nullopt;
  impl_->rng.seed(options_.restart_seed);  // each call is a pure function of its arguments
  Eigen::VectorXd q = seed;
  for (int attempt = 0; attempt <= options_.restarts; ++attempt) {
    ++last_attempts_;
    if (attempt > 0) {
      for (int j = 0; j < n; ++j) q[j] = std::uniform_real_distribution<double>(lo[j], hi[j])(impl_->rng);
    } else {
      q = seed;
    }
    converge(target, free_roll, q);
    bool inside = q.allFinite();
    for (int j = 0; inside && j < n; ++j) {
      if (types[j] == JointType::Prismatic) {
        inside = q[j] >= lo[j] && q[j] <= hi[j];
      } else {
        inside = wrap_into_limits(q[j], lo[j], hi[j], seed[j]);
      }
    }
    if (!inside) continue;
    // Accept on the task's own terms, with KDL's forward kinematics: independent of the solver.
    const Eigen::Isometry3d reached = fk(q);
    const double position_error = (reached.translation() - goal.translation()).norm();
    const Eigen::Vector3d reached_z = reached.linear().col(2);
    const double axis_error = std::atan2(reached_z.cross(goal_z).norm(), reached_z.dot(goal_z));
    bool ok = position_error <= options_.position_tolerance && axis_error <= options_.axis_tolerance;
    if (ok && !free_roll) {
      const Eigen::AngleAxisd err(reached.linear().transpose() * goal.linear());
      ok = std::abs(err.angle()) <= options_.axis_tolerance;
    }
    if (ok) return q;
  }
  return std::nullopt;
}

}  // namespace sensorplan
