// A lower bound on the distance between two convex primitives (sphere, box, cylinder) by their
// support functions, in tens of nanoseconds: for any unit vector u, the gap between the two shapes'
// extents along u, |u . (c_b - c_a)| - h_a(u) - h_b(u) (c the centres, h the support functions of
// shapes symmetric about their centres), is at most their distance (a plane normal to u separates
// them by that much). The bound is the best gap over a few directions: the centres', a hint (the
// capsules' closest points), the boxes' face normals, the cylinders' axes, their cross products, and
// a few steps from the best of them towards the closest support points. For the self pairs of the
// path check and the viewpoint check, before FCL's distance (GJK, ~100x dearer).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace sensorplan {

struct SupportShape {
  enum class Kind { Sphere, Box, Cylinder };
  Kind kind = Kind::Sphere;
  // Box: half sides along the local x, y, z; cylinder: (radius, half length along the local z, 0);
  // sphere: (radius, 0, 0).
  Eigen::Vector3d half = Eigen::Vector3d::Zero();
};

// A shape posed in space: its centre and axes (the columns of the pose's rotation).
struct PosedSupport {
  const SupportShape* shape = nullptr;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d axes = Eigen::Matrix3d::Identity();
};

// The support function about the centre: max over the shape's points x of u . (x - centre), for a
// unit vector u.
double support(const PosedSupport& s, const Eigen::Vector3d& u);

// A lower bound on the distance between a and b (<= 0 when it cannot tell them apart; never above
// their distance, up to rounding). `hint`: a direction to try first (need not be unit; zero: none).
double support_distance_bound(const PosedSupport& a, const PosedSupport& b,
                              const Eigen::Vector3d& hint = Eigen::Vector3d::Zero());

}  // namespace sensorplan
