// Which closed-form IK a chain gets (opw_ik.hpp, ur_ik.hpp), detected from its geometry, never from
// its name: the joint axes and their points at q = 0 are fitted to each family's canonical model
// (signs, offsets, a base and a tool transform), and the fit is accepted only if the model's FK
// reproduces the chain's on fixed test configurations to 1e-9. Then the goal of ik.hpp (a tip pose,
// or a position and optical axis with the roll free) is solved branch by branch, joint limits applied
// with 2 pi wrapping, and the solutions ranked by their distance to the seed.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <kdl/chain.hpp>
#include <memory>
#include <string>
#include <vector>

#include "sensorplan/opw_ik.hpp"
#include "sensorplan/ur_ik.hpp"

namespace sensorplan {

class ClosedFormIk {
 public:
  enum class Family { Opw, Ur };

  // The closed form whose FK is the chain's (six revolute joints), or nullptr when neither family fits.
  static std::shared_ptr<const ClosedFormIk> detect(const KDL::Chain& chain);

  Family family() const { return family_; }
  const char* name() const { return family_ == Family::Opw ? "opw" : "ur"; }
  // The tip's z axis is joint 6's axis (and its origin on it): the free roll is joint 6 alone.
  bool roll_is_last_joint() const { return roll_is_joint6_; }

  // Every solution (up to 8) for a full tip pose in the base frame, as joint values of the chain (not
  // wrapped into limits); returns the bitmask of the slots filled, of those `wanted`.
  unsigned solve_pose(const Eigen::Isometry3d& tip, const Eigen::VectorXd& seed, std::array<Joints6, 8>& out,
                      unsigned wanted = 0xffu, double* margin = nullptr) const;
  Eigen::Isometry3d fk(const Joints6& q) const;  // the model's FK in the chain's terms
  // fk(q).linear().col(0), the tip's x axis, bit for bit, without the translations (the roll search's
  // start needs only the seed's x axis).
  Eigen::Vector3d tip_x_axis(const Joints6& q) const;

  struct Limits {
    Eigen::VectorXd lower, upper;
  };
  // Solutions within the limits, nearest to the seed first (Euclidean joint distance, revolute joints
  // wrapped by 2 pi to their value nearest the seed): with free_roll, the roll about the tip's z axis
  // is chosen too (joint 6 alone, or a 1-D search when the tip is off joint 6's axis: the nearest
  // solution along the branches, found by a local search from the seed's roll). `exhaustive`
  // (out) is false when the roll search may have missed a solution (candidates empty although part
  // of the roll circle is reachable): the caller should then try the numeric solver.
  // Returns the number of candidates written. nearest_only: for a full pose or a roll on joint 6's
  // axis, only the first candidate (the nearest), found without solving the branches that cannot be
  // it; the same first candidate as without (the others: call again without). `every_seed` (out, if
  // given) is true when no candidate was found by a proof that holds whatever the seed (the roll
  // certificates: no roll of the goal has a branch within the limits), so a caller may remember the
  // refusal for the goal alone.
  using Vector6 = Eigen::Matrix<double, 6, 1>;
  int solve(const Eigen::Isometry3d& goal, const Eigen::VectorXd& seed, const Limits& limits, bool free_roll,
            std::array<Vector6, 8>& candidates, bool& exhaustive, bool nearest_only = false,
            bool* every_seed = nullptr) const;

 private:
  ClosedFormIk() = default;
  // solve_pose for the flange in the model's canonical frame (base_inv tip tool_inv) and the seed in
  // canonical angles (sign * q + offset).
  unsigned solve_flange(const Eigen::Isometry3d& flange, const Joints6& canonical_seed, std::array<Joints6, 8>& out,
                        unsigned wanted = 0xffu, double* margin = nullptr) const;
  // Wraps the solution in slot into the limits, nearest the seed; false if a joint cannot be.
  bool to_limits(const Joints6& q, const Vector6& seed, const Limits& limits, Vector6& out) const;

  Family family_ = Family::Opw;
  OpwGeometry opw_;
  UrGeometry ur_;
  Eigen::Isometry3d base_ = Eigen::Isometry3d::Identity(), base_inv_ = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d tool_ = Eigen::Isometry3d::Identity(), tool_inv_ = Eigen::Isometry3d::Identity();
  Joints6 sign_{}, offset_{};  // theta = sign * q + offset
  bool roll_is_joint6_ = false;
};

}  // namespace sensorplan
