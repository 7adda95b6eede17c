// FCL shapes with their local bounding boxes computed, for the environment and the robot's links.
#pragma once

#include <fcl/geometry/collision_geometry.h>

#include <memory>
#include <utility>

namespace sensorplan::detail {

template <typename Shape>
std::shared_ptr<const fcl::CollisionGeometry<double>> make_shape(Shape shape) {
  auto g = std::make_shared<Shape>(std::move(shape));
  g->computeLocalAABB();
  return g;
}

}  // namespace sensorplan::detail
