// Lines of sight through a mesh (mesh.hpp): the exact segment test down FCL's bounding-volume tree,
// and the same answers for many segments from one origin through a faster tree.
//
// The reference (crosses) walks FCL's OBB tree: a segment is blocked when, for some leaf, the slab
// test of every OBB from the root down to the leaf and the test of the leaf's triangle all pass
// (line_of_sight.hpp, each grown by kSightMargin). The batch (cross_from) finds the leaves to try
// with a flat tree of axis-aligned boxes, stored as floats, walked with the segment's inverse
// direction (no division, no box frame), and decides each leaf it reaches with those very tests in
// the same double arithmetic. Each box holds its leaf's OBB grown by kSightMargin and a slack far
// above rounding, rounded outward, so a leaf where the reference finds a crossing is always reached:
// the answers are the reference's, bit for bit, only the work is less (docs/benchmarks.md).
//
// Thread safety: immutable after construction; every const member may be called from several threads.
#pragma once

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBB.h>

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

namespace sensorplan::detail {

class SightTree {
 public:
  // The mesh's vertices and its faces, the triangles FCL's tree `bvh` was built from (in that order).
  SightTree(std::shared_ptr<const fcl::BVHModel<fcl::OBBd>> bvh, const std::vector<Eigen::Vector3d>& vertices,
            const std::vector<Eigen::Vector3i>& faces);

  // The reference: does the segment p + t d, t in [0, 1], cross the mesh? One walk down FCL's tree.
  bool crosses(const Eigen::Vector3d& p, const Eigen::Vector3d& d) const;
  // crosses(origin, d[k]) for the `count` segments k listed in `open`, into blocked[k] (1 blocked,
  // 0 clear); the entries not listed are left alone.
  void cross_from(const Eigen::Vector3d& origin, const Eigen::Vector3d* d, const int* open, std::size_t count,
                  std::uint8_t* blocked) const;

  std::size_t box_nodes() const { return nodes_.size(); }  // four boxes each

 private:
  using Float4 = float __attribute__((vector_size(16)));
  // Four children's boxes side by side (lane c: child c), rounded outward to floats.
  struct Node {
    Float4 lo[3], hi[3];
    std::int32_t child[4];  // >= 0: a node; < -1: the leaf -2 - child; -1: no child
  };
  struct Leaf {
    std::int32_t triangle;  // index into faces
    std::int32_t fcl_node;  // its leaf in FCL's tree
  };
  struct Region {
    Eigen::Vector3d lo, hi;
  };

  bool crosses_from(int node_index, const Eigen::Vector3d& p, const Eigen::Vector3d& d) const;
  bool leaf_crosses(const Leaf& leaf, const Eigen::Vector3d& p, const Eigen::Vector3d& d) const;
  bool box_walk(const Eigen::Vector3d& origin, const Eigen::Vector3d& d) const;
  static constexpr int kPacket = 32;  // segments walked together (<= 32: a bit each)
  void packet_walk(const Eigen::Vector3d& origin, const Eigen::Vector3d* d, const int* ks, int count,
                   std::uint8_t* blocked) const;
  std::int32_t build(std::vector<int>& items, std::size_t begin, std::size_t end, const std::vector<Region>& regions,
                     const std::vector<Eigen::Vector3d>& centres, Region& bounds);

  std::shared_ptr<const fcl::BVHModel<fcl::OBBd>> bvh_;
  std::vector<std::array<Eigen::Vector3d, 3>> corners_;  // per triangle
  std::vector<int> parent_;                              // per FCL node (-1: the root)
  std::vector<Node> nodes_;
  std::vector<Leaf> leaves_;
  std::int32_t root_ = -1;
  double reach_ = 0.0;  // segments within this box-norm of the world origin use the box tree
};

}  // namespace sensorplan::detail
