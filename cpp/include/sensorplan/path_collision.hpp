// Motion between views: whether the straight joint path between two configurations collides with
// the object, the environment or the arm itself, checked densely enough to be trusted. The path is
// cut into a grid fine enough that no point of the arm moves more than `resolution` (5 mm) from one
// grid point to the next (a bound derived from the link geometry), and the answer is exactly that of
// the exact check (RobotCollision::in_collision) at every grid point; but each shape and each self
// pair is tested only where a lower bound on its clearance has not already proved it free.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <vector>

#include "sensorplan/ik.hpp"
#include "sensorplan/pair_map.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"

namespace sensorplan {

struct PathCheckOptions {
  double resolution = 0.005;  // m: the most any point of the arm moves between two exact checks
  bool pair_maps = true;      // free maps (pair_map.hpp) for the self pairs that depend on <= 2 joints
};

// Counts of one path check, for benchmarks and reports.
struct PathCheckCounts {
  long strides = 0;           // n: the grid is t_k = k / n, k = 0 .. n (summed over calls)
  long samples = 0;           // grid points visited (forward kinematics once each)
  long distance_queries = 0;  // FCL distances between convex proxies (a shape or a self pair)
  long map_crossings = 0;     // self pairs proved free along the path by their free map
  long exact_checks = 0;      // exact FCL tests of one shape or one self pair at a grid point
};

class PathCollision {
 public:
  // `collision` must be built from `robot` (and outlive this object).
  PathCollision(const Robot& robot, const RobotCollision& collision, const PathCheckOptions& options = {});

  // Per collision shape (rows) and joint (columns): the most any point of the shape moves per unit of
  // the joint (m/rad, or m/m for a prismatic joint), whatever the other joints: a point's distance
  // from a revolute axis, bounded along the chain by the triangle inequality.
  const Eigen::MatrixXd& motion_bounds() const { return motion_bounds_; }
  const PathCheckOptions& options() const { return options_; }
  // Per self pair (self_pairs order): its free map, or null when its distance depends on more than
  // two joints (or a joint of unbounded range).
  const std::vector<std::shared_ptr<const PairFreeMap>>& pair_maps() const { return maps_; }
  // Per self pair: whether its free map is wholly marked, so that the pair never touches while its
  // joints are within their limits (RobotCollision::set_pairs_apart). Legs between two configurations
  // within the limits skip those pairs.
  const std::vector<char>& pairs_apart() const { return apart_; }

  // Whether the path q(t) = qa + t (qb - qa), t in [0, 1], touches anything RobotCollision checks,
  // judged at the grid t_k = k / n, n = ceil(max_s D_s / resolution), D_s the most shape s can move
  // over the path (motion_bounds times |qb - qa|). The answer is that of in_collision at every t_k
  // (the OR, per grid point, of shape_collides over the shapes and shapes_touch over the self pairs),
  // each item tested exactly only where its clearance lower bound c (RobotCollision::clearance_bounds,
  // then shape_clearance or pair_clearance) is <= 1e-5 m: a bound c at t_k proves the item free on
  // [t_k, t_k + (c - 1e-5) / D), D how far it can move (relative to the other shape of a pair) over
  // the path, so it is next looked at on the first grid point past that. A self pair with a free
  // map is first looked up there: from a proved-free cell, the line through the map proves the pair
  // free up to the first cell that is not. Each item is also proved free from the far end (t = 1)
  // backwards by its bounds there (or its map), so the walk stops where the two proofs meet. The
  // ends' link frames and bounds are kept per thread (a small cache keyed by this object and the
  // configuration) for the next legs from the same views: the answer is the same, only cheaper.
  bool collides(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, KinematicsSolver& solver,
                std::vector<Eigen::Isometry3d>& frames, PathCheckCounts* counts = nullptr) const;

  // Items: the shapes (against the object and the environment), then the self pairs.
  int num_items() const { return static_cast<int>(items_.size()); }
  // A bound, from the configuration whose link frames are given, on how far any point of the item's
  // moving shape (a pair's later one, relative to the earlier one's link) moves while the joints
  // turn by at most tau |dq_j| each: taking the joints one at a time, the last first, turning joint
  // m by h_m moves a point by at most h_m (r_m + D), r_m the farthest the shape reaches from m's axis
  // at these frames (the lesser of its bounding sphere's and its capsule's reach: the centre's
  // distance plus the radius, the farther end's plus the capsule's radius, the distance from a line
  // being convex along a segment) and D what the later joints moved it already
  // (h_m itself for a prismatic joint). Tighter than motion_bounds (the arm's worst case) where the
  // arm is folded, or the shape near an axis.
  double motion_bound(int item, const std::vector<Eigen::Isometry3d>& frames, const Eigen::VectorXd& dq,
                      double tau) const;
  // The joints motion_bound counts for an item (ascending): a shape's, every joint before its link; a
  // pair's, those between the two links, less a first one the earlier shape is symmetric about and a
  // last one the later shape is (a sphere centred on its axis, a cylinder along it).
  const std::vector<int>& item_joints(int item) const { return items_.at(static_cast<std::size_t>(item)).joints; }

 private:
  // Per joint: its segment, axis point and direction in the segment's parent frame; prismatic.
  struct JointAxis {
    int segment;
    Eigen::Vector3d origin, axis;
    bool prismatic;
  };
  // Per item: its moving shape's link, bounding sphere (centre in the link frame, radius) and capsule
  // (ends, radius), and the joints that move it (relative to a pair's other shape).
  struct Item {
    int shape, link;
    Eigen::Vector3d centre;
    double radius;
    Eigen::Vector3d end_a, end_b;
    double capsule_radius;
    std::vector<int> joints;
  };
  // The joints' axes in the base frame at these link frames.
  void pose_axes(const std::vector<Eigen::Isometry3d>& frames, std::vector<Eigen::Vector3d>& origins,
                 std::vector<Eigen::Vector3d>& axes) const;
  // The farthest a shape reaches from each joint's axis before its link (r_m of motion_bound; 0 for a
  // prismatic joint), into out[joint]; and an item's coefficients from its moving shape's reaches
  // (see fold in the source).
  double reach(const Item& item, std::size_t joint, const Eigen::Vector3d* ends,
               const std::vector<Eigen::Vector3d>& origins, const std::vector<Eigen::Vector3d>& axes) const;
  void reaches(int shape, const std::vector<Eigen::Isometry3d>& frames, const std::vector<Eigen::Vector3d>& origins,
               const std::vector<Eigen::Vector3d>& axes, double* out) const;
  void coefficients(const Item& item, const Eigen::VectorXd& speed, const double* reach, std::vector<double>& a,
                    std::vector<double>& b) const;

  std::vector<JointAxis> joints_;
  std::vector<Item> items_;
  const RobotCollision* collision_;
  PathCheckOptions options_;
  Eigen::MatrixXd motion_bounds_;
  // Per self pair: how far the farther shape can move relative to the nearer one's link per unit of
  // each joint (only the joints between their links move them apart).
  Eigen::MatrixXd pair_bounds_;
  std::vector<std::shared_ptr<const PairFreeMap>> maps_;
  // Per self pair: whether its free map is wholly marked (the pair never touches within the limits).
  std::vector<char> apart_;
  // This object's number in the process (a key of the per-thread cache of leg ends, which outlives it).
  std::uint64_t id_;
};

}  // namespace sensorplan
