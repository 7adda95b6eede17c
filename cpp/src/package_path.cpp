#include "sensorplan/package_path.hpp"

#include <cstdlib>
#include <filesystem>
#include <sstream>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

namespace fs = std::filesystem;

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

std::vector<std::string> split_path_list(const char* value) {
  std::vector<std::string> out;
  if (value == nullptr) return out;
  std::stringstream in(value);
  std::string item;
  while (std::getline(in, item, ':')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

void add_package_candidates(const fs::path& dir, const std::string& name, const fs::path& rest,
                            std::vector<std::string>& out) {
  out.push_back((dir / name / rest).lexically_normal().string());
  if (dir.filename() == name) out.push_back((dir / rest).lexically_normal().string());
}

}  // namespace

std::vector<std::string> mesh_uri_candidates(const std::string& uri, const PackageSearch& search) {
  std::vector<std::string> out;
  const std::string package_scheme = "package://";
  if (starts_with(uri, package_scheme)) {
    const std::string body = uri.substr(package_scheme.size());
    const auto slash = body.find('/');
    const std::string name = body.substr(0, slash);
    const fs::path rest = slash == std::string::npos ? fs::path() : fs::path(body.substr(slash + 1));
    for (const auto& d : search.package_dirs) add_package_candidates(fs::path(d), name, rest, out);
    if (search.use_environment) {
      for (const auto& e : split_path_list(std::getenv("ROS_PACKAGE_PATH"))) {
        add_package_candidates(fs::path(e), name, rest, out);
      }
      for (const auto& p : split_path_list(std::getenv("AMENT_PREFIX_PATH"))) {
        out.push_back((fs::path(p) / "share" / name / rest).lexically_normal().string());
      }
    }
    if (!search.urdf_dir.empty()) {
      fs::path dir = fs::absolute(fs::path(search.urdf_dir)).lexically_normal();
      if (dir.filename().empty()) dir = dir.parent_path();  // a trailing separator
      while (true) {
        add_package_candidates(dir, name, rest, out);
        if (dir == dir.root_path() || dir.parent_path() == dir) break;
        dir = dir.parent_path();
      }
    }
    return out;
  }
  std::string name = uri;
  if (starts_with(name, "file://")) name = name.substr(7);
  fs::path p(name);
  if (p.is_relative() && !search.urdf_dir.empty()) p = fs::path(search.urdf_dir) / p;
  out.push_back(p.lexically_normal().string());
  return out;
}

std::string resolve_mesh_uri(const std::string& uri, const PackageSearch& search, const std::string& what) {
  const auto candidates = mesh_uri_candidates(uri, search);
  std::error_code ec;
  for (const auto& c : candidates) {
    if (fs::is_regular_file(c, ec)) return fs::absolute(fs::path(c)).lexically_normal().string();
  }
  std::ostringstream tried;
  for (std::size_t i = 0; i < candidates.size(); ++i) tried << (i ? ", " : "") << candidates[i];
  std::string hint;
  if (starts_with(uri, "package://")) {
    const std::string body = uri.substr(10);
    hint =
        "; set [robot] package_dirs (Robot.from_urdf(..., package_dirs=[...])) to a directory holding the "
        "package folder '" +
        body.substr(0, body.find('/')) + "/', or ROS_PACKAGE_PATH";
  } else {
    hint = "; relative paths are taken from the URDF's folder";
  }
  SENSORPLAN_THROW(FileNotFound, what, " '", uri, "' not found (tried: ", tried.str(), ")", hint);
}

}  // namespace sensorplan
