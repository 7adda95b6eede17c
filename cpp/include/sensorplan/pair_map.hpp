// A self pair's free map: for two collision shapes whose distance depends on one or two joints only
// (those between their links, less a first joint the nearer shape is symmetric about), a grid over
// those joints' limits whose cells are marked where the shapes are proved apart for every
// configuration of the cell. Built once, by branch and bound; then a path check crosses a stretch of
// marked cells without forward kinematics or FCL, and a viewpoint check skips the pair in one.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"

namespace sensorplan {

class PairFreeMap {
 public:
  // Shapes a and b of `geometry` (built from `robot`), a's link before b's; `joints`: the one or two
  // joints (indices, ascending) their distance depends on. Each joint's range [lower, upper] is cut
  // into 2^depth cells (a finite range is required). A box of joint space (centre c, half-widths h)
  // is proved free when a lower bound on the shapes' distance at c exceeds how far b can move
  // relative to a over the box: taking the joints from c one at a time, the last first, turning joint
  // m by h_m moves a point at most h_m (r_m + D) with r_m the distance at c of b's bounding sphere
  // from m's axis (plus its radius) and D what the later joints moved it already (h_m itself for a
  // prismatic joint). Boxes not proved are quartered (halved in 1-D) down to single cells, at most
  // `budget` boxes in all; cells never proved stay unmarked.
  PairFreeMap(const Robot& robot, const RobotCollision& geometry, int a, int b, std::vector<int> joints, int depth = 9,
              long budget = 1000000);

  int shape_a() const { return a_; }
  int shape_b() const { return b_; }
  const std::vector<int>& joints() const { return joints_; }
  // Share of the cells proved free.
  double free_fraction() const;
  // Whether configuration q lies in a cell proved free.
  bool free_at(const Eigen::VectorXd& q) const;
  // Along q(t) = qa + t dq from t0 (t0 <= 1): a t1 >= t0 such that q(t) is in cells proved free for
  // every t in [t0, t1] (1 when the rest of the path is), or t0 itself when q(t0)'s cell is not.
  double free_until(const Eigen::VectorXd& qa, const Eigen::VectorXd& dq, double t0) const;

  // The marks as bytes (run-length coded), for the disk cache; and the map of the same robot,
  // shapes, joints and depth from them, or null when the bytes are not such a map's.
  std::string marks() const;
  static std::shared_ptr<const PairFreeMap> from_marks(const Robot& robot, const RobotCollision& geometry, int a, int b,
                                                       std::vector<int> joints, int depth, const std::string& bytes);
  bool operator==(const PairFreeMap& other) const;

 private:
  struct GridOnly {};
  // The grid of the map, every cell unmarked (the constructor's checks and set-up, without the proof).
  PairFreeMap(GridOnly, const Robot& robot, const RobotCollision& geometry, int a, int b, std::vector<int> joints,
              int depth);
  // The cell of joint value v along dimension d, or -1 outside the range.
  long cell_of(int d, double v) const;
  bool marked(long i, long j) const { return free_[static_cast<std::size_t>(i * cells_[1] + j)] != 0; }

  int a_, b_;
  std::vector<int> joints_;
  std::array<double, 2> lower_{0.0, 0.0}, width_{1.0, 1.0};
  std::array<long, 2> cells_{1, 1};
  std::vector<std::uint8_t> free_;
  std::array<bool, 2> prismatic_{false, false};
  std::array<int, 2> segment_{0, 0};  // each joint's segment (segment i moves link i + 1)
  // One joint: per cell, the first cell at or above it not marked (cells_ if none), and the last at
  // or below it (-1 if none), for free_until in one step.
  std::vector<std::int32_t> up_, down_;
  void index_runs();
};

// The free map of shapes a and b as PairFreeMap builds it, built once per process for the same
// kinematics, joint limits, two shapes (RobotCollision::shape_key), joints, depth and budget: a plan
// after the first with the same robot (sp.plan again, a sweep's worker) finds its maps built. And
// kept in the disk cache (disk_cache.hpp) for the same key and code version: a later process finds
// it there.
std::shared_ptr<const PairFreeMap> cached_pair_map(const Robot& robot, const RobotCollision& geometry, int a, int b,
                                                   const std::vector<int>& joints, int depth = 9,
                                                   long budget = 1000000);

// Forgets the maps cached in this process (not those on disk): for tests and benchmarks.
void clear_pair_map_cache();

}  // namespace sensorplan
