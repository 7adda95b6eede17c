#include "sensorplan/self_collision.hpp"

#include <map>
#include <mutex>
#include <sstream>

#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/random.hpp"

namespace sensorplan {

namespace {

// A text that identifies the robot's kinematics and geometry, and the options: the cache key.
std::string fingerprint(const Robot& robot, const SelfCollisionOptions& o) {
  std::ostringstream key;
  key.precision(17);
  key << robot.urdf_path() << '|' << robot.base_link() << '|' << robot.tip_link() << '|' << o.sample << '|' << o.samples
      << '|' << o.seed;
  for (const auto& n : robot.link_names()) key << '|' << n;
  for (const auto& seg : robot.chain().segments) {
    const KDL::Frame f = seg.pose(0.0);
    key << '|' << seg.getJoint().getType();
    for (int i = 0; i < 3; ++i) key << ',' << f.p[i] << ',' << seg.getJoint().JointAxis()[i];
    for (int i = 0; i < 9; ++i) key << ',' << f.M.data[i];
  }
  for (int j = 0; j < robot.dof(); ++j) key << '|' << robot.lower()[j] << ',' << robot.upper()[j];
  for (const auto& s : robot.collision_shapes()) {
    key << '|' << static_cast<int>(s.kind) << ',' << s.link << ',' << s.size.transpose() << ',' << s.mesh_path;
    for (int i = 0; i < 16; ++i) key << ',' << s.origin.matrix().data()[i];
  }
  for (const auto& d : o.disabled) key << "|d:" << d.first << ',' << d.second;
  return key.str();
}

SelfCollisionMatrix compute(const Robot& robot, const RobotCollision& geometry, const SelfCollisionOptions& o) {
  const auto& links = robot.link_names();
  const int n = static_cast<int>(links.size());
  // The rigid body of each link: how many movable joints lie before it.
  std::vector<int> body(static_cast<std::size_t>(n), 0);
  for (int k = 1; k < n; ++k) {
    const bool moves = robot.chain().getSegment(static_cast<unsigned>(k - 1)).getJoint().getType() != KDL::Joint::None;
    body[static_cast<std::size_t>(k)] = body[static_cast<std::size_t>(k - 1)] + (moves ? 1 : 0);
  }
  std::vector<std::vector<int>> shapes_of(static_cast<std::size_t>(n));
  for (int s = 0; s < geometry.num_shapes(); ++s)
    shapes_of[static_cast<std::size_t>(geometry.shape_link(s))].push_back(s);
  const auto is_disabled = [&](int a, int b) {
    for (const auto& d : o.disabled) {
      if ((d.first == links[a] && d.second == links[b]) || (d.first == links[b] && d.second == links[a])) return true;
    }
    return false;
  };

  SelfCollisionMatrix m;
  std::vector<std::pair<int, int>> candidates;
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      if (shapes_of[a].empty() || shapes_of[b].empty()) continue;
      if (std::abs(body[a] - body[b]) <= 1) {
        ++m.adjacent;
      } else if (is_disabled(a, b)) {
        ++m.disabled;
      } else {
        candidates.emplace_back(a, b);
      }
    }
  }
  if (!o.sample) {
    m.checked = candidates;
    return m;
  }
  if (o.samples <= 0) SENSORPLAN_THROW(InvalidArgument, "self-collision: samples must be > 0, got ", o.samples);
  std::vector<int> contacts(candidates.size(), 0);
  KinematicsSolver solver(robot);
  Random random(o.seed);
  std::vector<Eigen::Isometry3d> frames;
  Eigen::VectorXd q(robot.dof());
  for (int k = 0; k < o.samples; ++k) {
    for (int j = 0; j < robot.dof(); ++j)
      q[j] = robot.lower()[j] + (robot.upper()[j] - robot.lower()[j]) * random.uniform();
    solver.link_frames(q, frames);
    for (std::size_t c = 0; c < candidates.size(); ++c) {
      bool touch = false;
      for (int sa : shapes_of[candidates[c].first]) {
        for (int sb : shapes_of[candidates[c].second]) {
          touch = touch || geometry.shapes_touch(sa, sb, frames);
        }
      }
      contacts[c] += touch ? 1 : 0;
    }
  }
  m.samples = o.samples;
  for (std::size_t c = 0; c < candidates.size(); ++c) {
    if (contacts[c] == 0) {
      ++m.never;
    } else if (contacts[c] == o.samples) {
      ++m.always;
    } else {
      m.checked.push_back(candidates[c]);
    }
  }
  return m;
}

}  // namespace

SelfCollisionMatrix self_collision_matrix(const Robot& robot, const RobotCollision& geometry,
                                          const SelfCollisionOptions& options) {
  if (geometry.num_links() != static_cast<int>(robot.link_names().size())) {
    SENSORPLAN_THROW(InvalidArgument, "self-collision: the geometry has ", geometry.num_links(), " links, the robot ",
                     robot.link_names().size());
  }
  static std::mutex mutex;
  static std::map<std::string, SelfCollisionMatrix> cache;
  const std::string key = fingerprint(robot, options);
  {
    std::lock_guard<std::mutex> lock(mutex);
    const auto it = cache.find(key);
    if (it != cache.end()) return it->second;
  }
  SelfCollisionMatrix m = compute(robot, geometry, options);
  std::lock_guard<std::mutex> lock(mutex);
  if (cache.size() > 64) cache.clear();  // bounded: a process rarely sees many robots
  cache.emplace(key, m);
  return m;
}

std::vector<std::pair<int, int>> self_collision_shape_pairs(const RobotCollision& geometry,
                                                            const SelfCollisionMatrix& matrix) {
  std::vector<std::pair<int, int>> out;
  for (const auto& [a, b] : matrix.checked) {
    for (int sa = 0; sa < geometry.num_shapes(); ++sa) {
      if (geometry.shape_link(sa) != a) continue;
      for (int sb = 0; sb < geometry.num_shapes(); ++sb) {
        if (geometry.shape_link(sb) == b) out.emplace_back(sa, sb);
      }
    }
  }
  return out;
}

}  // namespace sensorplan
