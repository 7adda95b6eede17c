// The target features of the object (paper §4.2): points on its surface with outward normals, from a
// CSV file or sampled on the mesh. In the world frame, in metres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "sensorplan/environment.hpp"
#include "sensorplan/mesh.hpp"

namespace sensorplan {

// Target features: points on the object with outward unit normals.
struct Features {
  std::vector<Eigen::Vector3d> points;
  std::vector<Eigen::Vector3d> normals;  // unit

  // Checks equal sizes, finite values, non-zero normals, and normalises the normals. `source` names
  // the data in error messages.
  Features(std::vector<Eigen::Vector3d> points, std::vector<Eigen::Vector3d> normals,
           const std::string& source = "<arrays>");
  Features() = default;
  int size() const { return static_cast<int>(points.size()); }
  Features transformed(const Eigen::Isometry3d& pose) const;

  // CSV rows "x,y,z,nx,ny,nz"; an optional header line, blank lines and '#' comments are skipped.
  // Throws FileNotFound or ParseError naming the file and line.
  static Features load_csv(const std::string& path);
  // `count` points drawn area-weighted on the mesh surface, at least `min_spacing` apart (dart
  // throwing), each with its face's normal. Deterministic for a seed. `excluded` (empty, or one
  // flag per face) leaves faces out, as if their area were zero. Throws InvalidArgument if the
  // spacing cannot be met or every face is excluded.
  static Features sample(const Mesh& mesh, int count, double min_spacing, std::uint64_t seed,
                         const std::vector<std::uint8_t>& excluded = {});
};

// Default tolerance (m) of contact_faces: a face this close to a solid's surface rests on it.
constexpr double kContactTolerance = 1e-4;

// The faces of `mesh` (in the world frame) that rest on a solid of the environment (the table
// plane or box, an obstacle): a face is in contact with a solid S when each of its three vertices
// is within `tolerance` of S (the Euclidean distance to the solid, 0 inside it; the solid grown by
// the tolerance is convex, so the whole triangle is then within it), and its outward normal points
// into S: the centroid moved 2 tolerance along the normal lies inside S. A face on a solid's
// surface seen from outside (its normal away from the solid) is not in contact, nor one that only
// touches the solid along an edge. One flag per face. Throws InvalidArgument for a tolerance that
// is not > 0 and finite.
std::vector<std::uint8_t> contact_faces(const Mesh& mesh, const Environment& environment,
                                        double tolerance = kContactTolerance);

}  // namespace sensorplan
