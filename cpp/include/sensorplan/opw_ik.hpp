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
#include <cmath>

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
// opw_fk's rotation alone (the same bits), without the wrist centre (which takes theta2's sincos).
Eigen::Matrix3d opw_fk_rotation(const Joints6& theta);

// Every solution for the flange pose, up to 8 (shoulder x elbow x wrist), in canonical angles; a
// count of 0 when the wrist centre is out of reach. At the wrist singularity (theta5 ~ 0 or pi)
// joint 4 takes the seed's angle.
// Returns the bitmask of the slots filled (slot = 4 shoulder + 2 b + c); `wanted` limits the work to
// those slots. `margin` (optional) is how far the pose is inside the reachable set (> 0) or outside it
// (< 0), in the cosines of the solution: continuous in the pose, for the roll search.
unsigned opw_solve(const OpwGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                   std::array<Joints6, 8>& out, unsigned wanted = 0xffu, double* margin = nullptr);

// opw_solve stage by stage, each stage computed once, when first asked for (the closed form's
// nearest-branch search asks only for the stages that can still beat its best): the shoulder
// (theta1), the elbow (theta2, theta3), the wrist (theta4-6, and its flip), into out (canonical
// angles, slot = 4 shoulder + 2 elbow + flip). opw_solve is made of them: the same arithmetic.
class OpwStages {
 public:
  // joint6 false: theta6 is not wanted (the caller sets it), and not computed.
  OpwStages(const OpwGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed, std::array<Joints6, 8>& out,
            bool joint6 = true);
  // The wrist centre is not inside the shoulder's offset b (no shoulder can reach it).
  bool reachable() const { return reachable_; }
  double shoulder_margin() const { return n2_; }  // < 0 when not reachable
  // theta1 of shoulder s into its four slots; false when its elbow cannot reach (reachable() first).
  bool shoulder(int s);
  double elbow_margin(int s) const { return elbow_margin_[s]; }  // 1 - |cos phi|, after shoulder(s)
  // theta2 and theta3 into slots 4s + 2e and 4s + 2e + 1 (after shoulder(s) returned true).
  void elbow(int s, int e);
  // theta4-6 into the same two slots (after elbow(s, e)); the mask of the slots filled: one at the
  // wrist singularity, where joint 4 keeps the seed's angle.
  unsigned wrist(int s, int e);

 private:
  const OpwGeometry& g_;
  const Eigen::Isometry3d& flange_;
  const Joints6& seed_;
  std::array<Joints6, 8>& out_;
  bool joint6_;
  bool reachable_ = false;
  double n2_ = 0.0, n_ = 0.0, k2_ = 0.0, k_ = 0.0;
  // Per shoulder: -1 not computed, 0 out of reach, 1 done; its cosines and sines.
  int shoulder_state_[2] = {-1, -1};
  double c1_[2] = {}, s1_[2] = {}, dx_[2] = {}, cos_phi_[2] = {}, sin_phi0_[2] = {};
  double elbow_margin_[2] = {-INFINITY, -INFINITY};
  // Per (shoulder, elbow) pair, index 2 s + e: elbow done, wrist mask of the pair's two slots (1:
  // the first alone, 3: both; -1 not computed).
  bool elbow_done_[4] = {};
  int wrist_mask_[4] = {-1, -1, -1, -1};
  double c23_[4] = {}, s23_[4] = {};
};

}  // namespace sensorplan
