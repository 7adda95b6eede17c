// Forward kinematics of a KDL chain for the hot paths (the IK's checks and iterations, link frames
// for every collision check): each segment's fixed transforms (joint origin and axis, the segment's
// f_tip) composed once when the chain is loaded, so a joint costs one sincos, a rotation of two
// columns and (at most) one rigid-transform product, without KDL's Rotation::Rot2, its per-joint
// caches or conversions. KDL stays the model and the reference (tests/cpp/test_fk.cpp compares
// the two on every bundled robot).
//
// A segment of KDL is T(q) = J(q) * F: J the joint's motion about (or along) its axis through its
// origin, F the fixed frame to the tip. Here it is pre * M(q) * post, M a rotation about (or
// translation along) a coordinate axis: pre = F and post = identity when the axis passes through
// F's origin along one of F's own axes (a URDF joint), pre = identity and post = F when the axis is
// the parent's (a DH row), and otherwise pre = G, post = G^-1 F with G a frame on the axis.
#pragma once

#include <Eigen/Geometry>
#include <kdl/chain.hpp>
#include <vector>

namespace sensorplan {

class ChainFk {
 public:
  // Throws InvalidArgument for a joint whose KDL scale is not 1 (sensorplan builds none).
  explicit ChainFk(const KDL::Chain& chain);

  int dof() const { return dof_; }
  int segments() const { return static_cast<int>(segments_.size()); }

  // Pose of the tip in the base frame; q points to dof() joint values.
  Eigen::Isometry3d tip(const double* q) const;
  // The base frame and the end frame of every segment (segments() + 1 frames).
  void link_frames(const double* q, Eigen::Isometry3d* frames) const;
  // The tip pose, and each joint's axis (unit) and a point on it, in the base frame, at q: the
  // columns of the geometric Jacobian. revolute[k] says whether joint k turns.
  void tip_and_axes(const double* q, Eigen::Isometry3d& tip, Eigen::Vector3d* axes, Eigen::Vector3d* points) const;
  bool revolute(int joint) const { return joints_revolute_[static_cast<std::size_t>(joint)]; }

  // A rigid transform as rotation and translation (the layout the kernel multiplies).
  struct Frame {
    Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
  };

 private:
  struct Segment {
    Frame pre, post;
    bool pre_identity = true, post_identity = true;
    int motion = 0;     // 0 fixed, 1 revolute, 2 prismatic
    int axis = 2;       // the coordinate axis of M (0 x, 1 y, 2 z)
    double sign = 1.0;  // M turns (moves) by sign * q
  };
  // The tip-only program: fixed frames folded between the joints.
  struct Step {
    Frame before;
    bool before_identity = true;
    int motion = 1, axis = 2;
    double sign = 1.0;
  };
  std::vector<Segment> segments_;
  std::vector<Step> steps_;
  Frame last_;
  bool last_identity_ = true;
  std::vector<bool> joints_revolute_;
  int dof_ = 0;
};

}  // namespace sensorplan
