// Standalone benchmark of sensorplan's C++ core; prints one JSON object, one member per area.
// Single thread throughout: the figures are per-query costs.
#include <chrono>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sensorplan/scene.hpp"

namespace {

// Mean microseconds per call of body(), over repeated batches of `calls` lasting at least ~0.3 s.
template <typename Body>
double microseconds_per_call(long calls, Body&& body) {
  using clock = std::chrono::steady_clock;
  long done = 0;
  const auto start = clock::now();
  double elapsed = 0.0;
  do {
    for (long i = 0; i < calls; ++i) body(i);
    done += calls;
    elapsed = std::chrono::duration<double, std::micro>(clock::now() - start).count();
  } while (elapsed < 3e5);
  return elapsed / static_cast<double>(done);
}

}  // namespace

// ---- scene (begin) ---------------------------------------------------------------------------------
namespace {

std::string bench_scene() {
  using namespace sensorplan;
  const std::string objects = std::string(SENSORPLAN_DATA_DIR) + "/objects/";
  const Scene scene(Mesh::load(objects + "bracket.obj"), Features::load_csv(objects + "bracket_features.csv"),
                    Environment(0.0, std::nullopt, {}));
  const Eigen::Vector3d centre(0.0, 0.0, 0.1);
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> azimuth(0.0, 360.0), elevation(5.0, 85.0), unit(-1.0, 1.0);

  // Lines of sight as the planner asks them: from cameras on the viewing sphere to the features.
  std::vector<Camera> cameras;
  for (int i = 0; i < 200; ++i) cameras.emplace_back(Intrinsics{}, look_at_pose(azimuth(rng), elevation(rng), centre, 0.6));
  const auto& points = scene.features().points;
  const long m = static_cast<long>(points.size());
  long blocked = 0;
  const double sight_us = microseconds_per_call(200 * m, [&](long i) {
    blocked += scene.object().occluded(cameras[static_cast<std::size_t>(i / m)].position(),
                                       points[static_cast<std::size_t>(i % m)]);
  });
  // Random segments through the part's neighbourhood.
  std::vector<Eigen::Vector3d> ends;
  for (int i = 0; i < 4000; ++i) ends.push_back(centre + 0.2 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
  const double random_sight_us = microseconds_per_call(2000, [&](long i) {
    blocked += scene.object().occluded(ends[static_cast<std::size_t>(2 * i)], ends[static_cast<std::size_t>(2 * i + 1)]);
  });
  std::vector<std::uint8_t> visible(static_cast<std::size_t>(m));
  std::vector<double> incidence(static_cast<std::size_t>(m));
  const double camera_us = microseconds_per_call(200, [&](long i) {
    scene.visibility(cameras[static_cast<std::size_t>(i)], visible.data(), incidence.data());
  });

  // Robot collision: a six-link arm of cylinders and a sphere (PUMA-like proportions) at random
  // link poses around the part, the base on the table 0.5 m away.
  using Kind = CollisionShape::Kind;
  std::vector<CollisionShape> shapes;
  const double radius[7] = {0.15, 0.1, 0.08, 0.07, 0.05, 0.05, 0.04};
  const double length[7] = {0.6, 0.3, 0.45, 0.3, 0.4, 0.1, 0.1};
  for (int k = 0; k < 7; ++k) {
    CollisionShape s;
    s.kind = k == 6 ? Kind::Sphere : Kind::Cylinder;
    s.size = Eigen::Vector3d(radius[k], length[k], 0.0);
    s.link = k;
    s.link_name = "link" + std::to_string(k);
    s.origin.translation() = Eigen::Vector3d(0.0, 0.0, k == 0 ? 0.3 : 0.0);
    shapes.push_back(s);
  }
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(-0.7, 0.0, 0.0);
  const RobotCollision robot(shapes, 7, scene, base);
  // Clear configurations only: a clear check is the full cost (a contact ends a check early).
  std::vector<std::vector<Eigen::Isometry3d>> configurations;
  while (configurations.size() < 500) {
    std::vector<Eigen::Isometry3d> frames(7, Eigen::Isometry3d::Identity());
    for (std::size_t k = 1; k < 7; ++k) {
      frames[k].linear() =
          Eigen::Quaterniond(Eigen::Vector4d(unit(rng), unit(rng), unit(rng), unit(rng)).normalized()).toRotationMatrix();
      // Links reaching from the base (at 0) toward the part (at 0.7 m).
      frames[k].translation() = Eigen::Vector3d(0.1 * static_cast<double>(k) + 0.2 * unit(rng), 0.3 * unit(rng),
                                                0.45 + 0.2 * unit(rng));
    }
    if (!robot.in_collision(frames)) configurations.push_back(frames);
  }
  long collisions = 0;
  const double collision_us = microseconds_per_call(500, [&](long i) {
    collisions += robot.in_collision(configurations[static_cast<std::size_t>(i)]);
  });

  std::ostringstream out;
  out << "  \"scene\": {\n"
      << "    \"object_triangles\": " << scene.object().num_triangles() << ",\n"
      << "    \"features\": " << m << ",\n"
      << "    \"line_of_sight_us\": " << sight_us << ",\n"
      << "    \"line_of_sight_random_segments_us\": " << random_sight_us << ",\n"
      << "    \"visibility_per_camera_us\": " << camera_us << ",\n"
      << "    \"robot_collision_check_clear_us\": " << collision_us << ",\n"
      << "    \"robot_collision_shapes\": " << robot.num_shapes() << "\n"
      << "  }";
  (void)blocked;
  (void)collisions;
  return out.str();
}

}  // namespace
// ---- scene (end) -----------------------------------------------------------------------------------

int main() {
  // One entry per area, each a `"name": {...}` member.
  const std::vector<std::string> sections = {
      bench_scene(),
  };
  std::cout << "{\n";
  for (std::size_t i = 0; i < sections.size(); ++i) std::cout << (i ? ",\n" : "") << sections[i];
  std::cout << "\n}\n";
  return 0;
}
