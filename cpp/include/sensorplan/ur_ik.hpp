// Closed-form inverse kinematics of the Universal Robots geometry (K. P. Hawkins, "Analytic inverse
// kinematics for the Universal Robots UR-5/UR-10 arms", Georgia Tech, 2013): joints 2, 3 and 4
// parallel and perpendicular to joint 1, joint 5 perpendicular to 4 and 6 to 5, consecutive axes
// meeting. The model is standard DH, T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), with
// alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), a = (0, a2, a3, 0, 0, 0), d = (0, 0, 0, d4, d5, 0); UR's d1
// and d6 are carried by the base and tool transforms of closed_form_ik.hpp.
#pragma once

#include <Eigen/Geometry>
#include <array>

#include "sensorplan/opw_ik.hpp"

namespace sensorplan {

struct UrGeometry {
  double a2 = 0.0;  // upper arm
  double a3 = 0.0;  // forearm
  double d4 = 0.0;  // lateral offset of joint 5 from joint 1 (along the parallel axes)
  double d5 = 0.0;  // joint 5 to joint 6, along joint 5's axis
};

// Frame 6 (on joint 6's axis, where joint 5's axis meets it) at joint angles theta.
Eigen::Isometry3d ur_fk(const UrGeometry& g, const Joints6& theta);

// Every solution for frame 6, up to 8 (shoulder x wrist x elbow), in model angles; 0 when out of
// reach. At the wrist singularity (sin theta5 ~ 0) joint 6 takes the seed's angle.
// Returns the bitmask of the slots filled (slot = 4 shoulder + 2 b + c); `wanted` limits the work to
// those slots. `margin` (optional) is how far the pose is inside the reachable set (> 0) or outside it
// (< 0), in the cosines of the solution: continuous in the pose, for the roll search.
unsigned ur_solve(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                  std::array<Joints6, 8>& out, unsigned wanted = 0xffu, double* margin = nullptr);

}  // namespace sensorplan
