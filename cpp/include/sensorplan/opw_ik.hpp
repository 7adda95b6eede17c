// Closed-form inverse kinematics of the ortho-parallel arm with a spherical wrist (Brandstötter,
// Angerer, Hofbaur, "An analytical solution of the inverse kinematics problem of industrial serial
// manipulators with an ortho-parallel basis and a spherical wrist", ARW 2014): the PUMA 560 and most
// industrial six-axis arms. The model is in its canonical frame (joint 1 along z through the origin,
// joint 2 along y at x = a1, z = 0; at theta = 0 the arm points straight up), with the paper's c1 and
// c4 carried by the base and tool transforms of closed_form_ik.hpp, so the flange's origin is the
// wrist centre.
#pragma once

#include <Eigen/Geometry>
#include <array>

namespace sensorplan {

using Joints6 = std::array<double, 6>;

struct OpwGeometry {
  double a1 = 0.0;  // shoulder offset along x (joint 2's axis from joint 1's)
  double b = 0.0;   // lateral offset of the arm plane (y)
  double c2 = 0.0;  // upper arm, joint 2 to joint 3
  double a2 = 0.0;  // forearm offset perpendicular to joint 4's axis
  double c3 = 0.0;  // forearm along joint 4's axis, joint 3 to the wrist centre
};

// Flange (wrist centre, orientation) at joint angles theta (canonical).
Eigen::Isometry3d opw_fk(const OpwGeometry& g, const Joints6& theta);

// Every solution for the flange pose, up to 8 (shoulder x elbow x wrist), in canonical angles; a
// count of 0 when the wrist centre is out of reach. At the wrist singularity (theta5 ~ 0 or pi)
// joint 4 takes the seed's angle.
// Returns the bitmask of the slots filled (slot = 4 shoulder + 2 b + c); `wanted` limits the work to
// those slots. `margin` (optional) is how far the pose is inside the reachable set (> 0) or outside it
// (< 0), in the cosines of the solution: continuous in the pose, for the roll search.
unsigned opw_solve(const OpwGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                   std::array<Joints6, 8>& out, unsigned wanted = 0xffu, double* margin = nullptr);

}  // namespace sensorplan
