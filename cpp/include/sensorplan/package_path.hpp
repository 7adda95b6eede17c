// Mesh references of robot descriptions as they ship: `package://NAME/rest`, `file://path`, absolute
// and relative paths, resolved to a file the way ROS tools and pinocchio do (see resolve_mesh_uri).
#pragma once

#include <string>
#include <vector>

namespace sensorplan {

// Where a mesh reference of a URDF is looked for, in order.
struct PackageSearch {
  std::vector<std::string> package_dirs;  // directories holding package folders NAME/ (pinocchio's package_dirs)
  std::string urdf_dir;                   // the URDF's own folder (empty for a URDF given as text)
  bool use_environment = true;            // ROS_PACKAGE_PATH, then AMENT_PREFIX_PATH (<prefix>/share/NAME)
};

// The candidate files a mesh reference may be, in the order they are tried:
// - `package://NAME/rest`: D/NAME/rest for every D of package_dirs; then every entry E of
//   ROS_PACKAGE_PATH (E/NAME/rest, and E/rest when E is itself the folder NAME); then
//   P/share/NAME/rest for every prefix P of AMENT_PREFIX_PATH; then the URDF's folder and each of
//   its parents F (F/NAME/rest, and F/rest when F is itself the folder NAME).
// - `file://path` and plain paths: absolute as they are; relative ones against the URDF's folder.
std::vector<std::string> mesh_uri_candidates(const std::string& uri, const PackageSearch& search);

// The first candidate that is a file, as an absolute path. Throws FileNotFound naming `what` (e.g.
// "model.urdf: link 'wrist': collision mesh"), the reference, every place tried and the setting that
// would find it.
std::string resolve_mesh_uri(const std::string& uri, const PackageSearch& search, const std::string& what);

}  // namespace sensorplan
