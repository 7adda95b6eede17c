// The target features of the object (paper §4.2): points on its surface with outward normals, from a
// CSV file or sampled on the mesh. In the world frame, in metres.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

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
  // throwing), each with its face's normal. Deterministic for a seed. Throws InvalidArgument if the
  // spacing cannot be met.
  static Features sample(const Mesh& mesh, int count, double min_spacing, std::uint64_t seed);
};

}  // namespace sensorplan
