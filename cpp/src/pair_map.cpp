#include "sensorplan/pair_map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <sstream>
#include <string>

#include "sensorplan/disk_cache.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"

namespace sensorplan {

PairFreeMap::PairFreeMap(GridOnly, const Robot& robot, const RobotCollision& geometry, int a, int b,
                         std::vector<int> joints, int depth)
    : a_(a), b_(b), joints_(std::move(joints)) {
  const int nd = static_cast<int>(joints_.size());
  if (nd < 1 || nd > 2) SENSORPLAN_THROW(InvalidArgument, "pair map: 1 or 2 joints, got ", nd);
  if (depth < 1 || depth > 12) SENSORPLAN_THROW(InvalidArgument, "pair map: depth must be in [1, 12], got ", depth);
  if (geometry.shape_link(a) >= geometry.shape_link(b)) {
    SENSORPLAN_THROW(InvalidArgument, "pair map: shape ", a, "'s link must come before shape ", b, "'s");
  }
  // The segment of each joint (segment i moves link i + 1), for its axis.
  std::vector<int> segment_of;
  const auto& segments = robot.chain().segments;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    if (segments[i].getJoint().getType() != KDL::Joint::None) segment_of.push_back(static_cast<int>(i));
  }
  for (int d = 0; d < nd; ++d) {
    const int j = joints_[static_cast<std::size_t>(d)];
    if (j < 0 || j >= robot.dof()) SENSORPLAN_THROW(InvalidArgument, "pair map: no joint ", j);
    const double lo = robot.lower()[j], hi = robot.upper()[j];
    if (!(std::isfinite(lo) && std::isfinite(hi) && hi - lo < 1e3)) {
      SENSORPLAN_THROW(InvalidArgument, "pair map: joint ", j, " needs a finite range");
    }
    lower_[static_cast<std::size_t>(d)] = lo;
    cells_[static_cast<std::size_t>(d)] = 1L << depth;
    width_[static_cast<std::size_t>(d)] = (hi - lo) / static_cast<double>(1L << depth);
    prismatic_[static_cast<std::size_t>(d)] = robot.joint_types()[static_cast<std::size_t>(j)] == JointType::Prismatic;
    segment_[static_cast<std::size_t>(d)] = segment_of[static_cast<std::size_t>(j)];
  }
  free_.assign(static_cast<std::size_t>(cells_[0] * cells_[1]), 0);
}

PairFreeMap::PairFreeMap(const Robot& robot, const RobotCollision& geometry, int a, int b, std::vector<int> joints,
                         int depth, long budget)
    : PairFreeMap(GridOnly{}, robot, geometry, a, b, std::move(joints), depth) {
  const int nd = static_cast<int>(joints_.size());
  const auto& segments = robot.chain().segments;
  const std::array<bool, 2>& prismatic = prismatic_;
  const std::array<int, 2>& seg = segment_;
  KinematicsSolver solver(robot);
  std::vector<Eigen::Isometry3d> frames;
  Eigen::VectorXd q = 0.5 * (robot.lower() + robot.upper());
  for (int j = 0; j < robot.dof(); ++j) {
    if (!std::isfinite(q[j])) q[j] = 0.0;
  }
  const int link_b = geometry.shape_link(b);
  struct Cells {
    std::array<long, 2> first, size;  // cells
  };
  std::vector<Cells> stack{{{0, 0}, {cells_[0], cells_[1]}}};
  long boxes = 0;
  while (!stack.empty() && boxes < budget) {
    const Cells box = stack.back();
    stack.pop_back();
    ++boxes;
    std::array<double, 2> half{0.0, 0.0};
    for (int d = 0; d < nd; ++d) {
      const auto u = static_cast<std::size_t>(d);
      half[u] = 0.5 * static_cast<double>(box.size[u]) * width_[u];
      q[joints_[u]] = lower_[u] + static_cast<double>(box.first[u]) * width_[u] + half[u];
    }
    solver.link_frames(q, frames);
    const Eigen::Vector3d centre = frames[static_cast<std::size_t>(link_b)] * geometry.shape_sphere_center(b);
    double moves = 0.0;
    for (int d = nd - 1; d >= 0; --d) {  // the last joint first
      const auto u = static_cast<std::size_t>(d);
      if (prismatic[u]) {
        moves += half[u];
        continue;
      }
      const KDL::Joint& jt = segments[static_cast<std::size_t>(seg[u])].getJoint();
      const Eigen::Isometry3d& parent = frames[static_cast<std::size_t>(seg[u])];
      const KDL::Vector ko = jt.JointOrigin(), ka = jt.JointAxis();
      const Eigen::Vector3d o = parent * Eigen::Vector3d(ko.x(), ko.y(), ko.z());
      const Eigen::Vector3d axis = (parent.linear() * Eigen::Vector3d(ka.x(), ka.y(), ka.z())).normalized();
      const double r = (centre - o).cross(axis).norm() + geometry.shape_sphere_radius(b);
      moves += half[u] * (r + moves);
    }
    bool proved = geometry.pair_bound(a, b, frames) - moves > kClearanceMargin;
    if (!proved) proved = geometry.pair_support_bound(a, b, frames) - moves > kClearanceMargin;
    if (!proved) proved = geometry.pair_clearance(a, b, frames) - moves > kClearanceMargin;
    if (proved) {
      // Each cell keeps the side of the proved box it belongs to (as 1 + log2 of its cells).
      std::uint8_t level = 1;
      while ((1L << (level - 1)) < box.size[0]) ++level;
      for (long i = box.first[0]; i < box.first[0] + box.size[0]; ++i) {
        for (long j = box.first[1]; j < box.first[1] + box.size[1]; ++j) {
          free_[static_cast<std::size_t>(i * cells_[1] + j)] = level;
        }
      }
      continue;
    }
    if (box.size[0] == 1 && box.size[1] == 1) continue;
    // Quarter (halve along each dimension wider than a cell).
    std::array<long, 2> parts{box.size[0] > 1 ? 2L : 1L, box.size[1] > 1 ? 2L : 1L};
    for (long i = 0; i < parts[0]; ++i) {
      for (long j = 0; j < parts[1]; ++j) {
        Cells child = box;
        child.size = {box.size[0] / parts[0], box.size[1] / parts[1]};
        child.first = {box.first[0] + i * child.size[0], box.first[1] + j * child.size[1]};
        stack.push_back(child);
      }
    }
  }
  index_runs();
}

void PairFreeMap::index_runs() {
  if (joints_.size() == 2) {
    // Each cell's mark raised to the side of the largest aligned square of marked cells holding it
    // (boxes the proof quartered but then proved part by part): free_until's walk takes longer steps
    // and stops where it did, at the first cell not marked. Squares of side 2^L from those of 2^(L-1).
    const long n = cells_[0];
    std::vector<char> full(free_.size()), coarse;
    for (std::size_t c = 0; c < free_.size(); ++c) full[c] = free_[c] != 0;
    for (long side = 2, m = n / 2; m >= 1; side *= 2, m /= 2) {
      coarse.assign(static_cast<std::size_t>(m * m), 0);
      const long below = 2 * m;  // the squares of the level below, per row
      bool any = false;
      for (long i = 0; i < m; ++i) {
        for (long j = 0; j < m; ++j) {
          const auto at = [&](long a, long b) { return full[static_cast<std::size_t>(a * below + b)] != 0; };
          if (!(at(2 * i, 2 * j) && at(2 * i, 2 * j + 1) && at(2 * i + 1, 2 * j) && at(2 * i + 1, 2 * j + 1))) continue;
          coarse[static_cast<std::size_t>(i * m + j)] = 1;
          any = true;
          std::uint8_t level = 1;
          while ((1L << (level - 1)) < side) ++level;
          for (long a = i * side; a < (i + 1) * side; ++a)
            for (long b = j * side; b < (j + 1) * side; ++b)
              free_[static_cast<std::size_t>(a * n + b)] = std::max(free_[static_cast<std::size_t>(a * n + b)], level);
        }
      }
      if (!any) break;
      full.swap(coarse);
    }
    return;
  }
  if (joints_.size() != 1) return;
  const long n = cells_[0];
  up_.assign(static_cast<std::size_t>(n), static_cast<std::int32_t>(n));
  down_.assign(static_cast<std::size_t>(n), -1);
  for (long i = n - 1, next = n; i >= 0; --i) {
    if (free_[static_cast<std::size_t>(i)] == 0) next = i;
    up_[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(next);
  }
  for (long i = 0, last = -1; i < n; ++i) {
    if (free_[static_cast<std::size_t>(i)] == 0) last = i;
    down_[static_cast<std::size_t>(i)] = static_cast<std::int32_t>(last);
  }
}

std::string PairFreeMap::marks() const {
  // Runs of equal marks: the mark, then the run's length in base 128 (the low digits first, a set
  // high bit: more digits follow).
  std::string out;
  for (std::size_t i = 0; i < free_.size();) {
    std::size_t j = i;
    while (j < free_.size() && free_[j] == free_[i]) ++j;
    out += static_cast<char>(free_[i]);
    for (std::size_t run = j - i; true; run >>= 7) {
      const auto digit = static_cast<unsigned char>(run & 0x7f);
      if (run < 0x80) {
        out += static_cast<char>(digit);
        break;
      }
      out += static_cast<char>(digit | 0x80);
    }
    i = j;
  }
  return out;
}

std::shared_ptr<const PairFreeMap> PairFreeMap::from_marks(const Robot& robot, const RobotCollision& geometry, int a,
                                                           int b, std::vector<int> joints, int depth,
                                                           const std::string& bytes) {
  auto map = std::shared_ptr<PairFreeMap>(new PairFreeMap(GridOnly{}, robot, geometry, a, b, std::move(joints), depth));
  // A mark is the side of its proved box, 1 + log2 of its cells: at most 1 + depth.
  const auto top = static_cast<unsigned char>(1 + depth);
  std::size_t cell = 0, at = 0;
  while (at < bytes.size()) {
    const auto mark = static_cast<unsigned char>(bytes[at++]);
    if (mark > top) return nullptr;
    std::size_t run = 0;
    for (int shift = 0; true; shift += 7) {
      if (at >= bytes.size() || shift > 35) return nullptr;
      const auto digit = static_cast<unsigned char>(bytes[at++]);
      run |= static_cast<std::size_t>(digit & 0x7f) << shift;
      if (!(digit & 0x80)) break;
    }
    if (run == 0 || run > map->free_.size() - cell) return nullptr;
    std::fill_n(map->free_.begin() + static_cast<std::ptrdiff_t>(cell), run, mark);
    cell += run;
  }
  if (cell != map->free_.size()) return nullptr;
  map->index_runs();
  return map;
}

bool PairFreeMap::operator==(const PairFreeMap& other) const {
  return a_ == other.a_ && b_ == other.b_ && joints_ == other.joints_ && lower_ == other.lower_ &&
         width_ == other.width_ && cells_ == other.cells_ && free_ == other.free_;
}

double PairFreeMap::free_fraction() const {
  long n = 0;
  for (const auto f : free_) n += f != 0;
  return static_cast<double>(n) / static_cast<double>(free_.size());
}

long PairFreeMap::cell_of(int d, double v) const {
  const auto u = static_cast<std::size_t>(d);
  const double x = (v - lower_[u]) / width_[u];
  if (!(x >= 0.0) || x > static_cast<double>(cells_[u])) return -1;
  return std::min(cells_[u] - 1, static_cast<long>(x));
}

bool PairFreeMap::free_at(const Eigen::VectorXd& q) const {
  const long i = cell_of(0, q[joints_[0]]);
  const long j = joints_.size() > 1 ? cell_of(1, q[joints_[1]]) : 0;
  return i >= 0 && j >= 0 && marked(i, j);
}

double PairFreeMap::free_until(const Eigen::VectorXd& qa, const Eigen::VectorXd& dq, double t0) const {
  const int nd = static_cast<int>(joints_.size());
  std::array<long, 2> cell{0, 0};
  for (int d = 0; d < nd; ++d) {
    const int j = joints_[static_cast<std::size_t>(d)];
    cell[static_cast<std::size_t>(d)] = cell_of(d, qa[j] + t0 * dq[j]);
    if (cell[static_cast<std::size_t>(d)] < 0) return t0;
  }
  constexpr double kSlack = 1e-9;  // in t: stop a little early, for the rounding of the crossings
  if (nd == 1) {
    // One joint: the first cell not marked in the direction of travel, from the runs' index, and the
    // time the line reaches it (the walk below would stop at the same boundary, box by box).
    const auto c = static_cast<std::size_t>(cell[0]);
    if (free_[c] == 0) return t0;
    const int j = joints_[0];
    if (dq[j] == 0.0) return 1.0;
    const long edge = dq[j] > 0.0 ? up_[c] : down_[c] + 1;  // the far side of the marked run
    const double exit = (lower_[0] + static_cast<double>(edge) * width_[0] - qa[j]) / dq[j];
    return exit >= 1.0 ? 1.0 : std::max(t0, exit - kSlack);
  }
  // Proved box to proved box along the line: each is left through its far side in the direction of
  // travel, at the least crossing time over the joints; the line is inside the closed box until then.
  double t = t0;
  while (true) {
    const std::uint8_t level = free_[static_cast<std::size_t>(cell[0] * cells_[1] + cell[1])];
    if (level == 0) return t == t0 ? t0 : std::max(t0, t - kSlack);
    const long side = 1L << (level - 1);
    std::array<long, 2> first{0, 0}, size{1, 1};
    double exit = std::numeric_limits<double>::infinity();
    for (int d = 0; d < nd; ++d) {
      const auto u = static_cast<std::size_t>(d);
      size[u] = std::min(side, cells_[u]);
      first[u] = cell[u] - cell[u] % size[u];
      const int j = joints_[u];
      if (dq[j] == 0.0) continue;
      const double far = lower_[u] + static_cast<double>(first[u] + (dq[j] > 0.0 ? size[u] : 0)) * width_[u];
      exit = std::min(exit, (far - qa[j]) / dq[j]);
    }
    if (exit >= 1.0) return 1.0;
    // The next cells: past the box along the joints that leave it at `exit` (within kSlack: a corner,
    // and then the cells beside it must be free too), where the line is along the others.
    std::array<bool, 2> leaves{false, false};
    for (int d = 0; d < nd; ++d) {
      const auto u = static_cast<std::size_t>(d);
      const int j = joints_[u];
      if (dq[j] == 0.0) continue;
      const double far = lower_[u] + static_cast<double>(first[u] + (dq[j] > 0.0 ? size[u] : 0)) * width_[u];
      leaves[u] = (far - qa[j]) / dq[j] <= exit + kSlack;
    }
    std::array<long, 2> next = cell;
    for (int d = 0; d < nd; ++d) {
      const auto u = static_cast<std::size_t>(d);
      const int j = joints_[u];
      if (leaves[u]) {
        next[u] = dq[j] > 0.0 ? first[u] + size[u] : first[u] - 1;
        if (next[u] < 0 || next[u] >= cells_[u]) return std::max(t0, exit - kSlack);
      } else {
        const long c = cell_of(d, qa[j] + exit * dq[j]);
        next[u] = std::clamp(c < 0 ? cell[u] : c, first[u], first[u] + size[u] - 1);
      }
    }
    if (nd == 2 && leaves[0] && leaves[1]) {
      if (free_[static_cast<std::size_t>(next[0] * cells_[1] + cell[1])] == 0 ||
          free_[static_cast<std::size_t>(cell[0] * cells_[1] + next[1])] == 0) {
        return std::max(t0, exit - kSlack);
      }
    }
    cell = next;
    t = exit;
  }
}

namespace {
struct MapCache {
  std::mutex mutex;
  std::map<std::string, std::shared_ptr<const PairFreeMap>> maps;
};
MapCache& map_cache() {
  static MapCache cache;
  return cache;
}
}  // namespace

void clear_pair_map_cache() {
  MapCache& c = map_cache();
  std::lock_guard<std::mutex> lock(c.mutex);
  c.maps.clear();
}

std::shared_ptr<const PairFreeMap> cached_pair_map(const Robot& robot, const RobotCollision& geometry, int a, int b,
                                                   const std::vector<int>& joints, int depth, long budget) {
  // The key: what the map's proof reads (the chain's segments at q = 0 and their joints, the limits,
  // the two shapes' bounds and proxies) and its settings.
  std::ostringstream key;
  key.precision(17);
  for (const auto& seg : robot.chain().segments) {
    const KDL::Frame f = seg.pose(0.0);
    const KDL::Joint& jt = seg.getJoint();
    key << '|' << jt.getType();
    for (int i = 0; i < 3; ++i) key << ',' << f.p[i] << ',' << jt.JointAxis()[i] << ',' << jt.JointOrigin()[i];
    for (int i = 0; i < 9; ++i) key << ',' << f.M.data[i];
  }
  for (int j = 0; j < robot.dof(); ++j)
    key << '|' << robot.lower()[j] << ',' << robot.upper()[j] << ',' << static_cast<int>(robot.joint_types()[j]);
  key << "|a:" << geometry.shape_key(a) << "|b:" << geometry.shape_key(b) << '|' << depth << '|' << budget;
  for (const int j : joints) key << ',' << j;
  MapCache& store = map_cache();
  std::mutex& mutex = store.mutex;
  auto& cache = store.maps;
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = cache.find(key.str());
    if (it != cache.end()) return it->second;
  }
  // Then the disk cache, for the same key and code.
  const std::string disk_key = "pair-map|" + disk_cache_code_version() + '|' + key.str();
  std::shared_ptr<const PairFreeMap> map;
  if (const auto bytes = disk_cache_read("pair-map", disk_key))
    map = PairFreeMap::from_marks(robot, geometry, a, b, joints, depth, *bytes);
  if (!map) {
    map = std::make_shared<const PairFreeMap>(robot, geometry, a, b, joints, depth, budget);
    disk_cache_write("pair-map", disk_key, map->marks());
  }
  std::lock_guard<std::mutex> lock(mutex);
  if (cache.size() > 256) cache.clear();  // bounded: a few robots' maps (up to 256 KB each)
  return cache.emplace(key.str(), std::move(map)).first->second;
}

}  // namespace sensorplan
