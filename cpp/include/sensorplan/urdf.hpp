// URDF -> KDL: the serial chain between two links of a URDF (urdfdom), converted to a KDL chain with
// its joints' limits and its links' collision geometry, for Robot::from_urdf_string (robot.hpp).
#pragma once

#include <kdl/chain.hpp>
#include <string>
#include <vector>

#include "sensorplan/package_path.hpp"
#include "sensorplan/robot.hpp"

namespace sensorplan {

// The chain from base_link to tip_link of a URDF, in the form a Robot keeps it.
struct UrdfChain {
  KDL::Chain chain;
  std::string base_link, tip_link;
  std::vector<std::string> link_names;   // the base link, then the child link of each segment
  std::vector<std::string> joint_names;  // the movable joints, base to tip
  std::vector<JointType> joint_types;
  std::vector<double> lower, upper, max_velocity;
  std::vector<CollisionShape> collision_shapes;
};

// Parses the URDF and takes the chain from base_link to tip_link (empty: the root link, and the
// single leaf below it). `source` names the data in errors; mesh references (package://, file://,
// relative paths) are resolved as package_path.hpp says. Throws FileNotFound (a collision mesh), ParseError (naming the
// element) or InvalidArgument.
UrdfChain urdf_chain(const std::string& xml, const std::string& base_link, const std::string& tip_link,
                     const std::string& source, const PackageSearch& search);

}  // namespace sensorplan
