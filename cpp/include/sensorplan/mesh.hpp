// The object's triangle mesh (paper §4.2) with its FCL bounding-volume hierarchy, and the exact
// line-of-sight test down that hierarchy. In the world frame, in metres.
//
// Thread safety: a Mesh is immutable after construction and every const member may be called from
// several threads at once. Copies share the FCL geometry (a BVHModel<OBB> built once per mesh)
// read-only; lines of sight only read the tree.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace fcl {
template <typename S>
class CollisionGeometry;
}

namespace sensorplan {

// A triangle mesh with its FCL bounding-volume hierarchy. Cheap to copy (shared, immutable data).
class Mesh {
 public:
  // Validates the arrays: non-empty, finite coordinates, indices in [0, vertices). Degenerate
  // triangles (repeated indices, zero area) are dropped and counted; a mesh with none left is an
  // error. `source` names the data in error messages.
  Mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> faces,
       const std::string& source = "<arrays>");
  // STL, OBJ, PLY, DAE, ... through assimp, in the file's units (metres expected); `scale` multiplies
  // the coordinates (URDF mesh scale). Throws FileNotFound or ParseError naming the file.
  static Mesh load(const std::string& path, const Eigen::Vector3d& scale = Eigen::Vector3d::Ones());

  const std::vector<Eigen::Vector3d>& vertices() const;
  const std::vector<Eigen::Vector3i>& faces() const;
  int num_triangles() const { return static_cast<int>(faces().size()); }
  int dropped_degenerate() const;  // degenerate triangles removed while building
  const std::string& source() const;
  Eigen::AlignedBox3d bounds() const;
  Eigen::Vector3d face_normal(int face) const;  // unit, by the right-hand rule on the vertex order
  double face_area(int face) const;
  double surface_area() const;
  // The same mesh with every vertex mapped by `pose` (e.g. the object placed in the world).
  Mesh transformed(const Eigen::Isometry3d& pose) const;

  // True when the segment origin -> target crosses the mesh, the last `end_epsilon` metres at the
  // target end excluded (so a target on the surface does not block itself). An exact segment test
  // down FCL's bounding-volume tree: segments passing within 1e-6 m of the surface are blocked too.
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double end_epsilon = 1e-4) const;
  // occluded(origin, targets[k], end_epsilon) for count targets seen from one origin, into blocked[k]
  // (1 blocked, 0 clear): the same answers, bit for bit, found through a flat box tree walked in
  // float whose leaves are then decided by occluded's own tests (cpp/src/detail/sight_tree.hpp).
  // Targets near one another in the array are walked best next to each other.
  void occluded_from(const Eigen::Vector3d& origin, const Eigen::Vector3d* targets, std::size_t count,
                     double end_epsilon, std::uint8_t* blocked) const;
  // Inside the closed surface (ray parity, majority of three rays; the mesh should be watertight).
  bool contains(const Eigen::Vector3d& point) const;

  std::shared_ptr<const fcl::CollisionGeometry<double>> collision_geometry() const;

 private:
  struct Data;
  std::shared_ptr<const Data> data_;
};

}  // namespace sensorplan
