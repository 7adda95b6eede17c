// Mesh references of shipped robot descriptions: package://, file:// and relative paths, against
// files laid out in a temporary directory (every search place in turn), and the error's content.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "sensorplan/errors.hpp"
#include "sensorplan/package_path.hpp"

using namespace sensorplan;
namespace fs = std::filesystem;

namespace {

class PackagePath : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("sensorplan_package_path_" + std::to_string(::getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_);
    unsetenv("ROS_PACKAGE_PATH");
    unsetenv("AMENT_PREFIX_PATH");
  }
  void TearDown() override {
    fs::remove_all(root_);
    unsetenv("ROS_PACKAGE_PATH");
    unsetenv("AMENT_PREFIX_PATH");
  }
  std::string touch(const fs::path& relative) {
    const fs::path p = root_ / relative;
    fs::create_directories(p.parent_path());
    std::ofstream(p) << "solid x\nendsolid x\n";
    return fs::absolute(p).lexically_normal().string();
  }
  std::string dir(const fs::path& relative) { return (root_ / relative).string(); }
  fs::path root_;
};

const char* kUri = "package://my_robot/meshes/link.stl";

}  // namespace

TEST_F(PackagePath, PackageDirsComeFirst) {
  const std::string in_dirs = touch("pkgs/my_robot/meshes/link.stl");
  touch("ros/my_robot/meshes/link.stl");
  setenv("ROS_PACKAGE_PATH", dir("ros").c_str(), 1);
  PackageSearch search;
  search.package_dirs = {dir("empty"), dir("pkgs")};
  EXPECT_EQ(resolve_mesh_uri(kUri, search, "mesh"), in_dirs);
}

TEST_F(PackagePath, RosPackagePathThenAmentPrefixPath) {
  const std::string ros = touch("ros/my_robot/meshes/link.stl");
  const std::string ament = touch("prefix/share/my_robot/meshes/link.stl");
  setenv("ROS_PACKAGE_PATH", (dir("nothing") + ":" + dir("ros")).c_str(), 1);
  setenv("AMENT_PREFIX_PATH", dir("prefix").c_str(), 1);
  PackageSearch search;
  EXPECT_EQ(resolve_mesh_uri(kUri, search, "mesh"), ros);
  unsetenv("ROS_PACKAGE_PATH");
  EXPECT_EQ(resolve_mesh_uri(kUri, search, "mesh"), ament);
  // An entry of ROS_PACKAGE_PATH may be the package folder itself.
  setenv("ROS_PACKAGE_PATH", dir("ros/my_robot").c_str(), 1);
  EXPECT_EQ(resolve_mesh_uri(kUri, search, "mesh"), ros);
  search.use_environment = false;
  EXPECT_THROW(resolve_mesh_uri(kUri, search, "mesh"), FileNotFound);
}

TEST_F(PackagePath, UrdfFolderAndItsParents) {
  // The layout of a package as it ships: <...>/my_robot/urdf/robot.urdf and <...>/my_robot/meshes/.
  const std::string mesh = touch("share/my_robot/meshes/link.stl");
  PackageSearch search;
  search.urdf_dir = dir("share/my_robot/urdf");
  EXPECT_EQ(resolve_mesh_uri(kUri, search, "mesh"), mesh);  // the parent is the folder my_robot
  search.urdf_dir = dir("share/other/deep/urdf");
  EXPECT_EQ(resolve_mesh_uri(kUri, search, "mesh"), mesh);  // a parent holds my_robot/
}

TEST_F(PackagePath, FileAndRelativePaths) {
  const std::string mesh = touch("robot/meshes/a.stl");
  PackageSearch search;
  search.urdf_dir = dir("robot");
  EXPECT_EQ(resolve_mesh_uri("meshes/a.stl", search, "mesh"), mesh);
  EXPECT_EQ(resolve_mesh_uri("file://" + mesh, search, "mesh"), mesh);
  EXPECT_EQ(resolve_mesh_uri(mesh, search, "mesh"), mesh);
  EXPECT_EQ(resolve_mesh_uri("file://meshes/a.stl", search, "mesh"), mesh);
  EXPECT_THROW(resolve_mesh_uri("meshes/b.stl", search, "mesh"), FileNotFound);
}

TEST_F(PackagePath, ErrorNamesTheUriEveryPlaceTriedAndTheKey) {
  setenv("ROS_PACKAGE_PATH", dir("ros").c_str(), 1);
  setenv("AMENT_PREFIX_PATH", dir("prefix").c_str(), 1);
  PackageSearch search;
  search.package_dirs = {dir("pkgs")};
  search.urdf_dir = dir("a/urdf");
  const auto candidates = mesh_uri_candidates(kUri, search);
  // package_dirs, ROS_PACKAGE_PATH, AMENT_PREFIX_PATH, then a/urdf, a, root, ... up to /
  ASSERT_GE(candidates.size(), 6u);
  EXPECT_EQ(candidates[0], (fs::path(dir("pkgs")) / "my_robot/meshes/link.stl").lexically_normal().string());
  EXPECT_EQ(candidates[1], (fs::path(dir("ros")) / "my_robot/meshes/link.stl").lexically_normal().string());
  EXPECT_EQ(candidates[2], (fs::path(dir("prefix")) / "share/my_robot/meshes/link.stl").lexically_normal().string());
  EXPECT_EQ(candidates[3], (fs::path(dir("a/urdf")) / "my_robot/meshes/link.stl").lexically_normal().string());
  EXPECT_EQ(candidates.back(), "/my_robot/meshes/link.stl");
  try {
    resolve_mesh_uri(kUri, search, "robot.urdf: link 'l1': collision mesh");
    FAIL() << "no throw";
  } catch (const FileNotFound& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("robot.urdf: link 'l1': collision mesh"), std::string::npos) << what;
    EXPECT_NE(what.find(kUri), std::string::npos) << what;
    for (const auto& c : candidates) EXPECT_NE(what.find(c), std::string::npos) << c;
    EXPECT_NE(what.find("package_dirs"), std::string::npos) << what;
    EXPECT_NE(what.find("'my_robot/'"), std::string::npos) << what;
  }
}
