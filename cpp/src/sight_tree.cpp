#include "detail/sight_tree.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <limits>

#include "detail/line_of_sight.hpp"

namespace sensorplan::detail {

namespace {

// The float at or below x, and at or above: a box rounded outward holds what the double box held.
float float_down(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}

float float_up(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

}  // namespace

SightTree::SightTree(std::shared_ptr<const fcl::BVHModel<fcl::OBBd>> bvh, const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<Eigen::Vector3i>& faces)
    : bvh_(std::move(bvh)) {
  corners_.reserve(faces.size());
  for (const auto& t : faces) corners_.push_back({vertices[t[0]], vertices[t[1]], vertices[t[2]]});
  double scale = 0.0;
  for (const auto& v : vertices) scale = std::max(scale, v.cwiseAbs().maxCoeff());
  // Rounding in the box tree's float slab test moves a segment by a few float ulps of the
  // coordinates it meets (the reference's double test by far less): below 6 x 6e-8 x 13 (1 + scale)
  // m for segments within reach_, under half the slack.
  const double slack = 1e-5 * (1.0 + scale);
  reach_ = 10.0 * (1.0 + scale);

  const int count = bvh_->getNumBVs();
  parent_.assign(static_cast<std::size_t>(count), -1);
  std::vector<Region> regions;
  std::vector<Eigen::Vector3d> centres;
  for (int i = 0; i < count; ++i) {
    const fcl::BVNode<fcl::OBBd>& node = bvh_->getBV(i);
    if (!node.isLeaf()) {
      parent_[static_cast<std::size_t>(node.leftChild())] = i;
      parent_[static_cast<std::size_t>(node.rightChild())] = i;
      continue;
    }
    // The points whose frame coordinates y = axes^T (x - centre) satisfy |y_a| <= extent_a + margin:
    // x = centre + axes^-T y, bounded per world axis by the sum of |axes^-T| (extent + margin).
    const fcl::OBBd& box = node.bv;
    const Eigen::Matrix3d inverse = box.axis.transpose().inverse();
    const Eigen::Vector3d reach = inverse.cwiseAbs() * (box.extent.array() + kSightMargin).matrix();
    Region r;
    if (reach.allFinite() && box.To.allFinite()) {
      r.lo = box.To - reach - Eigen::Vector3d::Constant(slack);
      r.hi = box.To + reach + Eigen::Vector3d::Constant(slack);
    } else {  // no bound: the leaf is always tried
      r.lo = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
      r.hi = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    }
    leaves_.push_back({node.primitiveId(), i});
    regions.push_back(r);
    centres.push_back(box.To.allFinite() ? box.To : Eigen::Vector3d::Zero());
  }
  std::vector<int> items(leaves_.size());
  for (std::size_t k = 0; k < items.size(); ++k) items[k] = static_cast<int>(k);
  nodes_.reserve(items.size() / 2 + 1);
  Region all;
  if (!items.empty()) root_ = build(items, 0, items.size(), regions, centres, all);
}

namespace {

double half_area(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  const Eigen::Vector3d e = (hi - lo).cwiseMax(0.0);
  return e[0] * e[1] + e[1] * e[2] + e[2] * e[0];
}

// Reorders items[begin, end) into two groups and returns where the second begins: the cut, among
// 32 bins of the centres along each axis, of least surface-area cost (the expected boxes a segment
// meets), or about the median along the widest spread when the centres do not spread.
template <typename Regions>
std::size_t split(std::vector<int>& items, std::size_t begin, std::size_t end, const Regions& regions,
                  const std::vector<Eigen::Vector3d>& centres) {
  constexpr int kBins = 32;
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::Vector3d clo = Eigen::Vector3d::Constant(inf), chi = -clo;
  for (std::size_t k = begin; k < end; ++k) {
    clo = clo.cwiseMin(centres[static_cast<std::size_t>(items[k])]);
    chi = chi.cwiseMax(centres[static_cast<std::size_t>(items[k])]);
  }
  double best = inf;
  int best_axis = -1, best_cut = 0;
  for (int axis = 0; axis < 3; ++axis) {
    const double width = chi[axis] - clo[axis];
    if (!(width > 0.0) || !std::isfinite(width)) continue;
    Eigen::Vector3d lo[kBins], hi[kBins];
    int n[kBins] = {};
    for (int b = 0; b < kBins; ++b) lo[b] = Eigen::Vector3d::Constant(inf), hi[b] = -lo[b];
    for (std::size_t k = begin; k < end; ++k) {
      const auto i = static_cast<std::size_t>(items[k]);
      const int b = std::min(kBins - 1, static_cast<int>(kBins * (centres[i][axis] - clo[axis]) / width));
      ++n[b];
      lo[b] = lo[b].cwiseMin(regions[i].lo);
      hi[b] = hi[b].cwiseMax(regions[i].hi);
    }
    // Cost of cutting after bin c: the left bins' box area times their count, plus the right's.
    double right_cost[kBins];
    Eigen::Vector3d rlo = Eigen::Vector3d::Constant(inf), rhi = -rlo;
    int rn = 0;
    for (int b = kBins - 1; b > 0; --b) {
      rlo = rlo.cwiseMin(lo[b]);
      rhi = rhi.cwiseMax(hi[b]);
      rn += n[b];
      right_cost[b] = rn > 0 ? rn * half_area(rlo, rhi) : 0.0;
    }
    Eigen::Vector3d llo = Eigen::Vector3d::Constant(inf), lhi = -llo;
    int ln = 0;
    for (int c = 0; c < kBins - 1; ++c) {
      llo = llo.cwiseMin(lo[c]);
      lhi = lhi.cwiseMax(hi[c]);
      ln += n[c];
      if (ln == 0 || ln == static_cast<int>(end - begin)) continue;
      const double cost = ln * half_area(llo, lhi) + right_cost[c + 1];
      if (cost < best) best = cost, best_axis = axis, best_cut = c;
    }
  }
  const auto at = [&](std::size_t k) { return items.begin() + static_cast<std::ptrdiff_t>(k); };
  if (best_axis >= 0 && std::isfinite(best)) {
    const double width = chi[best_axis] - clo[best_axis];
    const auto middle = std::partition(at(begin), at(end), [&](int i) {
      const double c = centres[static_cast<std::size_t>(i)][best_axis];
      return std::min(kBins - 1, static_cast<int>(kBins * (c - clo[best_axis]) / width)) <= best_cut;
    });
    return static_cast<std::size_t>(middle - items.begin());
  }
  int axis = 0;
  (chi - clo).maxCoeff(&axis);
  const std::size_t middle = begin + (end - begin) / 2;
  std::nth_element(at(begin), at(middle), at(end), [&](int a, int b) {
    const double ca = centres[static_cast<std::size_t>(a)][axis], cb = centres[static_cast<std::size_t>(b)][axis];
    return ca < cb || (ca == cb && a < b);
  });
  return middle;
}

}  // namespace

// A node of up to four children: the items split about their median, and each half again; a group
// of one item is a leaf. Returns the child code of items[begin, end) and their bounds.
std::int32_t SightTree::build(std::vector<int>& items, std::size_t begin, std::size_t end,
                              const std::vector<Region>& regions, const std::vector<Eigen::Vector3d>& centres,
                              Region& bounds) {
  if (end - begin == 1) {
    bounds = regions[static_cast<std::size_t>(items[begin])];
    return -2 - items[begin];
  }
  std::size_t cut[5] = {begin, 0, 0, 0, end};
  cut[2] = split(items, begin, end, regions, centres);
  cut[1] = cut[2] - begin > 1 ? split(items, begin, cut[2], regions, centres) : cut[2];
  cut[3] = end - cut[2] > 1 ? split(items, cut[2], end, regions, centres) : end;
  const auto index = static_cast<std::int32_t>(nodes_.size());
  nodes_.emplace_back();
  bounds.lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  bounds.hi = -bounds.lo;
  for (int c = 0; c < 4; ++c) {
    Node& node = nodes_[static_cast<std::size_t>(index)];
    node.child[c] = -1;
    for (int a = 0; a < 3; ++a) {  // an empty box, and lane masked out below
      node.lo[a][c] = 0.0f;
      node.hi[a][c] = 0.0f;
    }
    if (cut[c + 1] == cut[c]) continue;
    Region box;
    const std::int32_t child = build(items, cut[c], cut[c + 1], regions, centres, box);
    Node& after = nodes_[static_cast<std::size_t>(index)];  // build may have moved the nodes
    after.child[c] = child;
    for (int a = 0; a < 3; ++a) {
      after.lo[a][c] = float_down(box.lo[a]);
      after.hi[a][c] = float_up(box.hi[a]);
    }
    bounds.lo = bounds.lo.cwiseMin(box.lo);
    bounds.hi = bounds.hi.cwiseMax(box.hi);
  }
  return index;
}

bool SightTree::crosses(const Eigen::Vector3d& p, const Eigen::Vector3d& d) const { return crosses_from(0, p, d); }

// FCL offers no segment query; standing the segment in as a thin capsule spent ~80% of the
// planner's line-of-sight time in FCL's 15-axis box-box tests (perf), where a segment needs only
// three slabs.
bool SightTree::crosses_from(int node_index, const Eigen::Vector3d& p, const Eigen::Vector3d& d) const {
  const fcl::BVNode<fcl::OBBd>& node = bvh_->getBV(node_index);
  if (!segment_meets_box(node.bv.To, node.bv.axis, node.bv.extent, p, d)) return false;
  if (node.isLeaf()) {
    const auto& c = corners_[static_cast<std::size_t>(node.primitiveId())];
    return segment_meets_triangle(p, d, c[0], c[1], c[2]);
  }
  return crosses_from(node.leftChild(), p, d) || crosses_from(node.rightChild(), p, d);
}

// The reference's verdict on one leaf: its triangle, then every box from the leaf up to the root.
bool SightTree::leaf_crosses(const Leaf& leaf, const Eigen::Vector3d& p, const Eigen::Vector3d& d) const {
  const auto& c = corners_[static_cast<std::size_t>(leaf.triangle)];
  if (!segment_meets_triangle(p, d, c[0], c[1], c[2])) return false;
  for (int n = leaf.fcl_node; n >= 0; n = parent_[static_cast<std::size_t>(n)]) {
    const fcl::OBBd& box = bvh_->getBV(n).bv;
    if (!segment_meets_box(box.To, box.axis, box.extent, p, d)) return false;
  }
  return true;
}

void SightTree::cross_from(const Eigen::Vector3d& origin, const Eigen::Vector3d* d, const int* open, std::size_t count,
                           std::uint8_t* blocked) const {
  const bool near = origin.cwiseAbs().maxCoeff() <= reach_ && root_ != -1;
  // The segments for the box tree go down it in packets of kPacket, in the order given (the scene
  // lists neighbours on the part next to each other, so a packet's segments meet mostly the same boxes).
  int packet[kPacket];
  int filled = 0;
  for (std::size_t i = 0; i < count; ++i) {
    const int k = open[i];
    const Eigen::Vector3d& dk = d[k];
    if (!(near && (origin + dk).cwiseAbs().maxCoeff() <= reach_)) {
      blocked[k] = crosses(origin, dk);
    } else if (root_ < -1) {
      blocked[k] = box_walk(origin, dk);  // a tree of one leaf
    } else {
      packet[filled++] = k;
      if (filled == kPacket) packet_walk(origin, d, packet, filled, blocked), filled = 0;
    }
  }
  if (filled > 0) packet_walk(origin, d, packet, filled, blocked);
}

// box_walk for up to kPacket segments from one origin at once: each node's boxes are read once for
// the packet and their offsets from the origin computed once, and each segment's slab test is
// box_walk's own (the same float operations on the same numbers), so a segment reaches the same
// leaves, each decided by leaf_crosses; a segment leaves the packet at its first crossing leaf.
void SightTree::packet_walk(const Eigen::Vector3d& origin, const Eigen::Vector3d* d, const int* ks, int count,
                            std::uint8_t* blocked) const {
  Float4 o[3], inv[kPacket][3];
  for (int a = 0; a < 3; ++a) o[a] = Float4{} + static_cast<float>(origin[a]);
  for (int s = 0; s < count; ++s) {
    const Eigen::Vector3d& dk = d[ks[s]];
    for (int a = 0; a < 3; ++a) {
      const float da = static_cast<float>(dk[a]);
      const float ia = std::abs(dk[a]) < 1e-20 ? std::copysign(1e30f, da) : 1.0f / da;
      inv[s][a] = Float4{} + ia;
    }
  }
  const std::uint32_t all = count == 32 ? ~0u : (1u << count) - 1u;
  std::uint32_t crossed = 0;
  struct Entry {
    std::int32_t node;
    std::uint32_t active;
  };
  Entry stack[128];
  int top = 0;
  stack[top++] = {root_, all};
  const Float4 zero{}, one = zero + 1.0f;
  while (top > 0 && crossed != all) {
    const Entry e = stack[--top];
    std::uint32_t active = e.active & ~crossed;
    if (!active) continue;
    const Node& node = nodes_[static_cast<std::size_t>(e.node)];
    Float4 lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = node.lo[a] - o[a];
      hi[a] = node.hi[a] - o[a];
    }
    std::uint32_t meets_child[4] = {0, 0, 0, 0};
    for (; active; active &= active - 1) {
      const int s = __builtin_ctz(active);
      Float4 t0 = zero, t1 = one;
      for (int a = 0; a < 3; ++a) {
        const Float4 ta = lo[a] * inv[s][a], tb = hi[a] * inv[s][a];
        const Float4 near = ta < tb ? ta : tb, far = ta > tb ? ta : tb;
        t0 = t0 < near ? near : t0;
        t1 = far < t1 ? far : t1;
      }
      const auto meets = t0 <= t1;
      for (int c = 0; c < 4; ++c) meets_child[c] |= static_cast<std::uint32_t>(meets[c] != 0) << s;
    }
    for (int c = 0; c < 4; ++c) {
      const std::int32_t child = node.child[c];
      std::uint32_t reached = meets_child[c] & ~crossed;
      if (!reached || child == -1) continue;
      if (child >= 0) {
        stack[top++] = {child, reached};
        continue;
      }
      const Leaf& leaf = leaves_[static_cast<std::size_t>(-2 - child)];
      for (; reached; reached &= reached - 1) {
        const int s = __builtin_ctz(reached);
        if (leaf_crosses(leaf, origin, d[ks[s]])) crossed |= 1u << s;
      }
    }
  }
  for (int s = 0; s < count; ++s) blocked[ks[s]] = (crossed >> s) & 1u;
}

// The box tree, four boxes at a time, for the leaves to decide; the same verdict as crosses.
bool SightTree::box_walk(const Eigen::Vector3d& origin, const Eigen::Vector3d& d) const {
  if (root_ < -1) return leaf_crosses(leaves_[static_cast<std::size_t>(-2 - root_)], origin, d);
  // A direction component that is (nearly) zero stands in as a tiny one of its sign: the segment
  // then never leaves its slab for t in [0, 1], as it (within the slack) does not.
  Float4 o[3], inv[3];
  for (int a = 0; a < 3; ++a) {
    const float da = static_cast<float>(d[a]);
    const float ia = std::abs(d[a]) < 1e-20 ? std::copysign(1e30f, da) : 1.0f / da;
    o[a] = Float4{} + static_cast<float>(origin[a]);
    inv[a] = Float4{} + ia;
  }
  const Float4 zero{}, one = zero + 1.0f;
  std::int32_t stack[128];
  int top = 0;
  stack[top++] = root_;
  while (top > 0) {
    const Node& node = nodes_[static_cast<std::size_t>(stack[--top])];
    Float4 t0 = zero, t1 = one;
    for (int a = 0; a < 3; ++a) {
      const Float4 ta = (node.lo[a] - o[a]) * inv[a], tb = (node.hi[a] - o[a]) * inv[a];
      const Float4 near = ta < tb ? ta : tb, far = ta > tb ? ta : tb;
      t0 = t0 < near ? near : t0;
      t1 = far < t1 ? far : t1;
    }
    const auto meets = t0 <= t1;
    for (int c = 0; c < 4; ++c) {
      const std::int32_t child = node.child[c];
      if (!meets[c] || child == -1) continue;
      if (child >= 0) {
        stack[top++] = child;
      } else if (leaf_crosses(leaves_[static_cast<std::size_t>(-2 - child)], origin, d)) {
        return true;
      }
    }
  }
  return false;
}

}  // namespace sensorplan::detail
