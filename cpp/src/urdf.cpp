#include "sensorplan/urdf.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <utility>

#include "detail/kdl_eigen.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/package_path.hpp"

namespace sensorplan {

namespace {

using detail::to_eigen;

KDL::Vector to_kdl(const urdf::Vector3& v) { return {v.x, v.y, v.z}; }

KDL::Frame to_kdl(const urdf::Pose& p) {
  return {KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w), to_kdl(p.position)};
}
Eigen::Isometry3d to_eigen(const urdf::Pose& p) { return to_eigen(to_kdl(p)); }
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

// urdfdom 3.0 (Debian 12) passes some of its messages, which quote the file, to printf as the format:
// a '%' in an attribute it cannot parse crashes the process (found by benchmarks/fuzz_campaign.py).
// A '%' outside comments is refused before urdfdom sees the file; no URDF needs one.
void refuse_percent(const std::string& xml, const std::string& source) {
  int line = 1;
  for (size_t i = 0; i < xml.size(); ++i) {
    if (xml.compare(i, 4, "<!--") == 0) {
      const size_t end = xml.find("-->", i + 4);
      if (end == std::string::npos) return;  // an unclosed comment: urdfdom refuses it
      line += static_cast<int>(std::count(xml.begin() + static_cast<std::ptrdiff_t>(i),
                                          xml.begin() + static_cast<std::ptrdiff_t>(end), '\n'));
      i = end + 2;
    } else if (xml[i] == '\n') {
      ++line;
    } else if (xml[i] == '%') {
      SENSORPLAN_THROW(ParseError, source, ": line ", line,
                       ": a '%' outside a comment (urdfdom cannot report errors about it safely)");
    }
  }
}

urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& xml, const std::string& source) {
  refuse_percent(xml, source);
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
    case urdf::Joint::FLOATING:
      return "floating";
    case urdf::Joint::PLANAR:
      return "planar";
    default:
      return "unknown";
  }
}

void append_collision_shapes(const urdf::Link& link, int link_index, const PackageSearch& search,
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
        shape.mesh_path =
            resolve_mesh_uri(mesh.filename, search, source + ": link '" + link.name + "': collision mesh");
        break;
      }
    }
    if (!shape.size.allFinite() || (shape.kind != CollisionShape::Kind::Mesh && shape.size.maxCoeff() <= 0.0)) {
      SENSORPLAN_THROW(ParseError, source, ": link '", link.name, "': collision geometry has non-positive size");
    }
    out.push_back(std::move(shape));
  }
}

}  // namespace

UrdfChain urdf_chain(const std::string& xml, const std::string& base_link, const std::string& tip_link,
                     const std::string& source, const PackageSearch& search) {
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
  if (!model->getLink(base))
    SENSORPLAN_THROW(InvalidArgument, source, ": base_link '", base, "' is not a link of the URDF");
  if (!model->getLink(tip))
    SENSORPLAN_THROW(InvalidArgument, source, ": tip_link '", tip, "' is not a link of the URDF");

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

  UrdfChain out;
  out.base_link = base;
  out.tip_link = tip;
  out.link_names.push_back(base);
  append_collision_shapes(*model->getLink(base), 0, search, source, out.collision_shapes);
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
        out.joint_types.push_back(JointType::Continuous);
      } else {
        if (!limits) SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' has no <limit> element");
        lo = limits->lower;
        hi = limits->upper;
        // urdfdom reads a missing lower or upper attribute as 0, so an empty range means it was left out.
        if (!(lo < hi)) {
          SENSORPLAN_THROW(InvalidArgument, source, ": joint '", name, "' has lower limit ", lo,
                           " not below upper limit ", hi, " (a missing lower/upper attribute reads as 0)");
        }
        out.joint_types.push_back(prismatic ? JointType::Prismatic : JointType::Revolute);
      }
      if (limits && limits->velocity > 0.0) vmax = limits->velocity;
      out.joint_names.push_back(name);
      lower.push_back(lo);
      upper.push_back(hi);
      velocity.push_back(vmax);
    }
    out.chain.addSegment(KDL::Segment(joint->child_link_name, kdl_joint, origin));
    out.link_names.push_back(joint->child_link_name);
    append_collision_shapes(*model->getLink(joint->child_link_name), static_cast<int>(out.link_names.size()) - 1,
                            search, source, out.collision_shapes);
  }
  if (out.joint_names.empty()) {
    SENSORPLAN_THROW(InvalidArgument, source, ": no movable joint between '", base, "' and '", tip, "'");
  }
  out.lower = std::move(lower);
  out.upper = std::move(upper);
  out.max_velocity = std::move(velocity);
  return out;
}

}  // namespace sensorplan
