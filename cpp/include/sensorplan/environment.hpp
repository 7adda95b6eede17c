// The working environment of the local restrictions (paper §4.2): the table and box obstacles, as
// solids for the robot's collisions (FCL) and as blockers of lines of sight. In the world frame, in
// metres. Immutable after construction; const members may be called from several threads at once.
#pragma once

#include <Eigen/Geometry>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace fcl {
template <typename S>
class CollisionGeometry;
}

namespace sensorplan {

// An oriented box obstacle: centre, full side lengths, orientation (box frame to world).
struct Box {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Ones();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  bool contains(const Eigen::Vector3d& p) const;
};

// The working environment: a table, either a plane z = table_height (solid below) or a box, and box
// obstacles. Validates finite values and positive box sizes.
class Environment {
 public:
  Environment() = default;
  Environment(std::optional<double> table_height, std::optional<Box> table_box, std::vector<Box> obstacles);

  const std::optional<double>& table_height() const { return table_height_; }
  const std::optional<Box>& table_box() const { return table_box_; }
  const std::vector<Box>& obstacles() const { return obstacles_; }
  // Below the table plane or inside the table box or an obstacle.
  bool contains(const Eigen::Vector3d& p) const;
  // The segment crosses the table or an obstacle (the last end_epsilon metres at the target excluded).
  bool occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double end_epsilon) const;

  // FCL geometry with its world pose; the table (if any) first.
  struct Solid {
    std::shared_ptr<const fcl::CollisionGeometry<double>> geometry;
    Eigen::Isometry3d pose;
    bool is_table;
    std::string name;
  };
  const std::vector<Solid>& solids() const { return solids_; }

 private:
  std::optional<double> table_height_;
  std::optional<Box> table_box_;
  std::vector<Box> obstacles_;
  std::vector<Solid> solids_;
};

}  // namespace sensorplan
