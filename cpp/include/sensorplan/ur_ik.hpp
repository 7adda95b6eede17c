// Closed-form inverse kinematics of the Universal Robots geometry (K. P. Hawkins, "Analytic inverse
// kinematics for the Universal Robots UR-5/UR-10 arms", Georgia Tech, 2013): joints 2, 3 and 4
// parallel and perpendicular to joint 1, joint 5 perpendicular to 4 and 6 to 5, consecutive axes
// meeting. The model is standard DH, T_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i), with
// alpha = (pi/2, 0, 0, pi/2, -pi/2, 0), a = (0, a2, a3, 0, 0, 0), d = (0, 0, 0, d4, d5, 0); UR's d1
// and d6 are carried by the base and tool transforms of closed_form_ik.hpp.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cmath>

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
// ur_fk's rotation alone (the same bits), without the translations.
Eigen::Matrix3d ur_fk_rotation(const Joints6& theta);

// Every solution for frame 6, up to 8 (shoulder x wrist x elbow), in model angles; 0 when out of
// reach. At the wrist singularity (sin theta5 ~ 0) joint 6 takes the seed's angle.
// Returns the bitmask of the slots filled (slot = 4 shoulder + 2 b + c); `wanted` limits the work to
// those slots. `margin` (optional) is how far the pose is inside the reachable set (> 0) or outside it
// (< 0), in the cosines of the solution: continuous in the pose, for the roll search.
unsigned ur_solve(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed,
                  std::array<Joints6, 8>& out, unsigned wanted = 0xffu, double* margin = nullptr);

// ur_solve stage by stage, each stage computed once, when first asked for (see OpwStages): the
// shoulder (theta1), the wrist (theta5, theta6, and with them theta3's cosine), the elbow (theta2-4
// of either elbow or both), into out (model angles, slot = 4 shoulder + 2 wrist + elbow). ur_solve is made of
// them: the same arithmetic.
class UrStages {
 public:
  // joint6 false: theta6 is not wanted (the caller sets it), and not computed.
  UrStages(const UrGeometry& g, const Eigen::Isometry3d& flange, const Joints6& seed, std::array<Joints6, 8>& out,
           bool joint6 = true);
  bool reachable() const { return reachable_; }
  // 1 - |d4 / rho|, unless the flange is on joint 1's axis (rho = 0: no margin).
  bool has_shoulder_margin() const { return has_shoulder_margin_; }
  double shoulder_margin() const { return shoulder_margin_; }
  // theta1 of shoulder s into its four slots (reachable() first).
  void shoulder(int s);
  // theta5 and theta6 into slots 4s + 2w and 4s + 2w + 1 (after shoulder(s)); false when the elbow
  // cannot reach.
  bool wrist(int s, int w);
  double wrist_margin(int s, int w) const { return wrist_margin_[2 * s + w]; }  // 1 - |cos theta3|
  // theta2-4 into the same two slots (after wrist(s, w) returned true), of the elbows in `elbows` (bit
  // e: slot 4s + 2w + e); the mask of the slots filled so far.
  unsigned elbow(int s, int w, unsigned elbows = 3u);

 private:
  const UrGeometry& g_;
  const Eigen::Isometry3d& flange_;
  const Joints6& seed_;
  std::array<Joints6, 8>& out_;
  bool joint6_;
  bool reachable_ = false, has_shoulder_margin_ = false;
  double shoulder_margin_ = 0.0, ratio_ = 0.0, ch_ = 0.0, sh_ = 0.0, cl_ = 0.0, a2a3_ = 0.0, reach2_ = 0.0;
  Eigen::Vector3d to_origin_ = Eigen::Vector3d::Zero();
  // Per shoulder.
  bool shoulder_done_[2] = {};
  double c5_[2] = {}, sin_t5_[2] = {}, t5_[2] = {}, fx_[2] = {}, fy_[2] = {};
  bool t5_done_[2] = {};  // theta5's atan2 with the first wrist asked for
  Eigen::Vector3d u_[2];
  Eigen::RowVector3d f0_[2], f1_[2];
  // Per (shoulder, wrist) pair, index 2 s + w: -1 not computed, 0 out of reach, 1 done.
  int wrist_state_[4] = {-1, -1, -1, -1};
  double wrist_margin_[4] = {-INFINITY, -INFINITY, -INFINITY, -INFINITY};
  double x_[4] = {}, y_[4] = {}, c3_[4] = {}, sin_t3_[4] = {}, sum_y_[4] = {}, sum_x_[4] = {};
  // Per pair: the elbows done (bit e), and theta3 and the wrist sum, once the first is.
  unsigned elbows_done_[4] = {};
  double t3_[4] = {}, sum_[4] = {};
};

}  // namespace sensorplan
