// Standalone benchmark of sensorplan's C++ core, single thread unless stated; prints one JSON object.
//   sensorplan_bench [DATA_DIR]     DATA_DIR defaults to the source tree's python/sensorplan/data
// Each section is a function returning a JSON fragment; main() joins them.
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <iostream>
#include <numeric>
#include <optional>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "sensorplan/camera.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/parallel.hpp"
#include "sensorplan/path_collision.hpp"
#include "sensorplan/planning.hpp"
#include "sensorplan/problems.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"
#include "sensorplan/scene.hpp"
#include "sensorplan/self_collision.hpp"
#include "sensorplan/uncertainty.hpp"

using namespace sensorplan;

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

Eigen::VectorXd random_configuration(const Robot& robot, std::mt19937_64& rng) {
  Eigen::VectorXd q(robot.dof());
  for (int j = 0; j < robot.dof(); ++j)
    q[j] = std::uniform_real_distribution<double>(robot.lower()[j], robot.upper()[j])(rng);
  return q;
}

// n reachable camera goals (the pose at a random configuration, turned about the optical axis by a
// random roll) and IK seeds near each (the configuration jittered by 0.05 rad), drawn from rng.
void reachable_goals(const Robot& robot, int n, std::mt19937_64& rng, std::vector<Eigen::Isometry3d>& goals,
                     std::vector<Eigen::VectorXd>& seeds) {
  std::uniform_real_distribution<double> roll(-M_PI, M_PI);
  std::normal_distribution<double> jitter(0.0, 0.05);
  for (int k = 0; k < n; ++k) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    Eigen::Isometry3d g = robot.fk(q);
    g.linear() = g.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
    goals.push_back(g);
    Eigen::VectorXd seed = q;
    for (int j = 0; j < seed.size(); ++j) seed[j] += jitter(rng);
    seeds.push_back(seed);
  }
}

// ---- kinematics ---------------------------------------------------------------------------------
std::string bench_kinematics(const std::string& data_dir) {
  std::ostringstream out;
  out << "\"kinematics\": {";
  bool first = true;
  for (const char* name : {"puma560", "ur5"}) {
    const Robot robot =
        Robot::from_urdf_file(data_dir + "/robots/" + name + ".urdf", "base_link", "camera_optical_frame");
    KinematicsSolver solver(robot);
    std::mt19937_64 rng(1);
    const int n = 2000;
    std::vector<Eigen::VectorXd> qs;
    std::vector<Eigen::Isometry3d> goals;
    std::uniform_real_distribution<double> roll(-M_PI, M_PI);
    for (int k = 0; k < n; ++k) {
      qs.push_back(random_configuration(robot, rng));
      Eigen::Isometry3d g = robot.fk(qs.back());
      g.linear() = g.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
      goals.push_back(g);
    }
    auto t0 = Clock::now();
    double sink = 0.0;
    for (int rep = 0; rep < 50; ++rep)
      for (const auto& q : qs) sink += solver.fk(q).translation().x();
    const double fk_per_s = 50.0 * n / seconds_since(t0);

    // Warm: seeded from a nearby configuration, as consecutive viewpoints of a plan are.
    // Cold: seeded from the zero configuration, restarts allowed.
    std::vector<double> warm_us, cold_us;
    int warm_ok = 0, cold_ok = 0, warm_first_try = 0;
    std::normal_distribution<double> jitter(0.0, 0.05);
    for (int k = 0; k < n; ++k) {
      Eigen::VectorXd seed = qs[k];
      for (int j = 0; j < seed.size(); ++j) seed[j] += jitter(rng);
      auto t = Clock::now();
      const auto q = solver.ik(goals[k], seed);
      warm_us.push_back(1e6 * seconds_since(t));
      warm_ok += q.has_value();
      warm_first_try += q.has_value() && solver.last_attempts() == 1;
      t = Clock::now();
      const auto q_cold = solver.ik(goals[k], Eigen::VectorXd::Zero(robot.dof()));
      cold_us.push_back(1e6 * seconds_since(t));
      cold_ok += q_cold.has_value();
    }
    out << (first ? "" : ", ") << "\"" << name << "\": {\"fk_per_s\": " << fk_per_s
        << ", \"ik_warm_median_us\": " << median(warm_us) << ", \"ik_warm_success\": " << double(warm_ok) / n
        << ", \"ik_warm_first_attempt_success\": " << double(warm_first_try) / n
        << ", \"ik_cold_median_us\": " << median(cold_us)
        << ", \"ik_cold_success_with_restarts\": " << double(cold_ok) / n
        << ", \"ik_warm_per_s\": " << 1e6 * n / std::accumulate(warm_us.begin(), warm_us.end(), 0.0)
        << ", \"ik_cold_per_s\": " << 1e6 * n / std::accumulate(cold_us.begin(), cold_us.end(), 0.0)
        << ", \"poses\": " << n << ", \"checksum\": " << sink << "}";
    first = false;
  }
  out << "}";
  return out.str();
}
// ---- end kinematics -----------------------------------------------------------------------------

// ---- closed-form IK -----------------------------------------------------------------------------
// The closed form (Robot::ik_solver) against the numeric solver on the same goals, one thread, each
// solve timed alone (the clock's own ~20 ns included). Reachable: FK poses of random configurations
// with a random roll, seeded near the configuration. Unreachable: random camera goals in a 2.4 m
// cube about the base that the numeric solver (64 restarts) refuses too; and goals 2-3 m away.
std::string bench_closed_form(const std::string& data_dir) {
  std::ostringstream out;
  out << "\"closed_form_ik\": {";
  bool first = true;
  for (const auto& [name, tip] : std::vector<std::pair<std::string, std::string>>{{"puma560", "camera_optical_frame"},
                                                                                  {"ur5", "camera_optical_frame"},
                                                                                  {"puma560", "flange"},
                                                                                  {"ur5", "flange"}}) {
    const Robot robot = Robot::from_urdf_file(data_dir + "/robots/" + name + ".urdf", "base_link", tip);
    const Robot numeric_robot = robot.with_ik_solver("numeric");
    KinematicsSolver closed(robot), numeric(numeric_robot);
    std::mt19937_64 rng(2);
    std::uniform_real_distribution<double> cube(-1.2, 1.2);
    const int n = 2000;
    std::vector<Eigen::Isometry3d> goals, inside_unreachable, far;
    std::vector<Eigen::VectorXd> seeds;
    reachable_goals(robot, n, rng, goals, seeds);
    const Eigen::VectorXd zero = Eigen::VectorXd::Zero(robot.dof());
    while (static_cast<int>(inside_unreachable.size()) < n / 4) {
      Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
      g.translation() << cube(rng), cube(rng), cube(rng);
      g.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
      if (!numeric.ik(g, zero)) inside_unreachable.push_back(g);
    }
    for (int k = 0; k < n; ++k) {
      Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d dir = Eigen::Vector3d(cube(rng), cube(rng), cube(rng)).normalized();
      g.translation() = (2.0 + (k % 100) / 100.0) * dir;
      g.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
      far.push_back(g);
    }
    const auto time_all = [&](KinematicsSolver& s, const std::vector<Eigen::Isometry3d>& gs, bool warm, int& ok) {
      std::vector<double> us;
      ok = 0;
      for (std::size_t k = 0; k < gs.size(); ++k) {
        const Eigen::VectorXd& seed = warm ? seeds[k % seeds.size()] : zero;
        const auto t = Clock::now();
        const auto q = s.ik(gs[k], seed);
        us.push_back(1e6 * seconds_since(t));
        ok += q.has_value();
      }
      return median(us);
    };
    int ok_c = 0, ok_n = 0, un_c = 0, un_n = 0, far_c = 0, far_n = 0;
    const double reach_c = time_all(closed, goals, true, ok_c), reach_n = time_all(numeric, goals, true, ok_n);
    const double in_c = time_all(closed, inside_unreachable, false, un_c);
    const double in_n = time_all(numeric, inside_unreachable, false, un_n);
    const double far_cu = time_all(closed, far, false, far_c), far_nu = time_all(numeric, far, false, far_n);
    out << (first ? "" : ", ") << "\"" << name << " -> " << tip << "\": {\"ik_solver\": \"" << robot.ik_solver()
        << "\", \"reachable_median_us\": " << reach_c << ", \"reachable_solved\": " << ok_c
        << ", \"numeric_reachable_median_us\": " << reach_n << ", \"numeric_reachable_solved\": " << ok_n
        << ", \"unreachable_in_cube_median_us\": " << in_c << ", \"unreachable_in_cube_solved\": " << un_c
        << ", \"numeric_unreachable_in_cube_median_us\": " << in_n << ", \"unreachable_far_median_us\": " << far_cu
        << ", \"unreachable_far_solved\": " << far_c << ", \"numeric_unreachable_far_median_us\": " << far_nu
        << ", \"goals\": " << n << ", \"unreachable_in_cube_goals\": " << inside_unreachable.size() << "}";
    (void)un_n;
    (void)far_n;
    first = false;
  }
  out << "}";
  return out.str();
}
// The same reachable goals and seeds (and the far goals), each solved once, untimed: for counting
// instructions, which the load does not change (callgrind --toggle-collect='*closed_form_batch*':
// each robot -> tip case is its own function). The hash of the answers' bits says whether a change
// kept them identical.
template <int Case>
__attribute__((noinline)) std::uint64_t closed_form_batch(KinematicsSolver& solver,
                                                          const std::vector<Eigen::Isometry3d>& goals,
                                                          const std::vector<Eigen::VectorXd>& seeds, int& solved) {
  std::uint64_t hash = 1469598103934665603ULL + Case;  // (Case: no identical-code folding)
  solved = 0;
  for (std::size_t k = 0; k < goals.size(); ++k) {
    const auto q = solver.ik(goals[k], seeds[k % seeds.size()]);
    if (!q) continue;
    ++solved;
    for (int j = 0; j < q->size(); ++j) {
      std::uint64_t bits;
      std::memcpy(&bits, &(*q)[j], sizeof bits);
      hash = (hash ^ bits) * 1099511628211ULL;
    }
  }
  return hash;
}

std::string bench_closed_form_count(const std::string& data_dir) {
  std::ostringstream out;
  out << "\"closed_form_ik_count\": {";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"puma560", "camera_optical_frame"}, {"ur5", "camera_optical_frame"}, {"puma560", "flange"}, {"ur5", "flange"}};
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const auto& [name, tip] = cases[c];
    const Robot robot = Robot::from_urdf_file(data_dir + "/robots/" + name + ".urdf", "base_link", tip);
    KinematicsSolver closed(robot);
    std::mt19937_64 rng(2);  // as bench_closed_form: the same reachable goals and seeds
    std::uniform_real_distribution<double> cube(-1.2, 1.2);
    const int n = 2000;
    std::vector<Eigen::Isometry3d> goals, far;
    std::vector<Eigen::VectorXd> seeds;
    reachable_goals(robot, n, rng, goals, seeds);
    for (int k = 0; k < n; ++k) {
      Eigen::Isometry3d g = Eigen::Isometry3d::Identity();
      const Eigen::Vector3d dir = Eigen::Vector3d(cube(rng), cube(rng), cube(rng)).normalized();
      g.translation() = (2.0 + (k % 100) / 100.0) * dir;
      g.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
      far.push_back(g);
    }
    const std::vector<Eigen::VectorXd> zero = {Eigen::VectorXd::Zero(robot.dof())};
    int ok = 0, far_ok = 0;
    std::uint64_t hash = 0;
    switch (c) {
      case 0:
        hash = closed_form_batch<0>(closed, goals, seeds, ok);
        break;
      case 1:
        hash = closed_form_batch<1>(closed, goals, seeds, ok);
        break;
      case 2:
        hash = closed_form_batch<2>(closed, goals, seeds, ok);
        break;
      default:
        hash = closed_form_batch<3>(closed, goals, seeds, ok);
        break;
    }
    closed_form_batch<9>(closed, far, zero, far_ok);
    out << (c ? ", " : "") << "\"" << name << " -> " << tip << "\": {\"solved\": " << ok << ", \"goals\": " << n
        << ", \"far_solved\": " << far_ok << ", \"answers_hash\": \"" << std::hex << hash << std::dec << "\"}";
  }
  out << "}";
  return out.str();
}
// ---- end closed-form IK -------------------------------------------------------------------------

// Median over `repeats` runs of `per_run` calls of f, in calls per second (single thread).
template <typename F>
double calls_per_second(long per_run, int repeats, F&& f) {
  std::vector<double> rates;
  for (int r = 0; r < repeats; ++r) {
    const auto start = std::chrono::steady_clock::now();
    for (long i = 0; i < per_run; ++i) f(i);
    const std::chrono::duration<double> elapsed = std::chrono::steady_clock::now() - start;
    rates.push_back(static_cast<double>(per_run) / elapsed.count());
  }
  std::nth_element(rates.begin(), rates.begin() + repeats / 2, rates.end());
  return rates[repeats / 2];
}

// ===== begin section: uncertainty =====
std::string bench_uncertainty() {
  namespace sp = sensorplan;
  const Eigen::Vector3d centre(0.0, 0.0, 0.0), normal(0.0, 0.0, 1.0);
  std::vector<sp::Camera> cameras;
  for (double alpha : {0.0, 90.0, 180.0, 270.0}) {
    cameras.emplace_back(sp::Intrinsics{}, sp::look_at_pose(alpha, 45.0, centre, 1.0));
  }
  // Features spread over a small patch, so no evaluation repeats the previous one.
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 1024; ++i) points.emplace_back(1e-3 * (i % 32), 1e-3 * (i / 32), 0.0);
  std::vector<std::vector<sp::Observation>> observations;
  for (const Eigen::Vector3d& p : points) {
    std::vector<sp::Observation> obs;
    for (const sp::Camera& c : cameras) obs.push_back({&c, sp::incidence_angle(c.position(), p, normal)});
    observations.push_back(obs);
  }
  volatile double sink = 0.0;
  const double covariance_rate = calls_per_second(2'000'000, 5, [&](long i) {
    const std::size_t k = static_cast<std::size_t>(i) & 1023;
    sink = sink + sp::point_covariance(observations[k].data(), 4, points[k])(2, 2);
  });
  const double noise_rate = calls_per_second(
      5'000'000, 5, [&](long i) { sink = sink + sp::image_noise(static_cast<double>(i & 1023) * (80.0 / 1024.0)); });
  std::vector<const sp::Camera*> pointers;
  std::vector<std::vector<Eigen::Vector2d>> pixels;
  for (const sp::Camera& c : cameras) pointers.push_back(&c);
  for (const Eigen::Vector3d& p : points) {
    std::vector<Eigen::Vector2d> uv;
    for (const sp::Camera& c : cameras) uv.push_back(c.project(p) + Eigen::Vector2d(0.1, -0.1));
    pixels.push_back(uv);
  }
  const double triangulation_rate = calls_per_second(200'000, 5, [&](long i) {
    sink = sink + sp::triangulate(pointers, pixels[static_cast<std::size_t>(i) & 1023]).point.z();
  });
  std::ostringstream out;
  out << "\"uncertainty\": {\"point_covariance_4_views_per_second\": " << covariance_rate
      << ", \"image_noise_per_second\": " << noise_rate
      << ", \"triangulate_4_views_per_second\": " << triangulation_rate << ", \"threads\": 1}";
  return out.str();
}
// ===== end section: uncertainty =====
// ---- scene --------------------------------------------------------------------------------------
// Mean microseconds per call of body(i), over repeated batches of `calls` lasting at least ~0.3 s.
template <typename Body>
double microseconds_per_call(long calls, Body&& body) {
  long done = 0;
  const auto t0 = Clock::now();
  do {
    for (long i = 0; i < calls; ++i) body(i);
    done += calls;
  } while (seconds_since(t0) < 0.3);
  return 1e6 * seconds_since(t0) / static_cast<double>(done);
}

Eigen::Isometry3d pose_xyz_yaw(const Eigen::Vector3d& xyz, double yaw) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  t.translation() = xyz;
  return t;
}

// The paper scenario's geometry (data/scenarios/paper.toml): the bracket on a table box, the robot
// base at the world origin, the viewing sphere about the bracket's centre.
std::string bench_scene(const std::string& data_dir) {
  const Eigen::Isometry3d object_pose = pose_xyz_yaw(Eigen::Vector3d(0.6, 0.0, 0.35), M_PI);
  Box table;
  table.center = Eigen::Vector3d(0.6, 0.0, 0.325);
  table.size = Eigen::Vector3d(1.0, 1.2, 0.05);
  const Scene scene(Mesh::load(data_dir + "/objects/bracket.obj").transformed(object_pose),
                    Features::load_csv(data_dir + "/objects/bracket_features.csv").transformed(object_pose),
                    Environment(std::nullopt, table, {}));
  const Eigen::Vector3d centre = scene.object().bounds().center();
  std::mt19937_64 rng(1);
  std::uniform_real_distribution<double> azimuth(-180.0, 180.0), elevation(5.0, 85.0), unit(-1.0, 1.0);

  // Lines of sight as the planner asks them: from cameras on the viewing sphere to the features.
  std::vector<Camera> cameras;
  for (int i = 0; i < 200; ++i)
    cameras.emplace_back(Intrinsics{}, look_at_pose(azimuth(rng), elevation(rng), centre, 0.45));
  const auto& points = scene.features().points;
  const long m = static_cast<long>(points.size());
  long blocked = 0;
  const double sight_us = microseconds_per_call(200 * m, [&](long i) {
    blocked += scene.object().occluded(cameras[static_cast<std::size_t>(i / m)].position(),
                                       points[static_cast<std::size_t>(i % m)]);
  });
  // The same segments a camera position at a time (Mesh::occluded_from, the planner's batch).
  std::vector<std::uint8_t> batch(static_cast<std::size_t>(m));
  const double batch_us = microseconds_per_call(200,
                                                [&](long i) {
                                                  scene.object().occluded_from(
                                                      cameras[static_cast<std::size_t>(i)].position(), points.data(),
                                                      points.size(), scene.options().end_epsilon, batch.data());
                                                  for (std::uint8_t b : batch) blocked += b;
                                                }) /
                          static_cast<double>(m);
  std::vector<Eigen::Vector3d> ends;
  for (int i = 0; i < 4000; ++i) ends.push_back(centre + 0.2 * Eigen::Vector3d(unit(rng), unit(rng), unit(rng)));
  const double random_sight_us = microseconds_per_call(2000, [&](long i) {
    blocked +=
        scene.object().occluded(ends[static_cast<std::size_t>(2 * i)], ends[static_cast<std::size_t>(2 * i + 1)]);
  });
  std::vector<std::uint8_t> visible(static_cast<std::size_t>(m));
  std::vector<double> incidence(static_cast<std::size_t>(m));
  const double camera_us = microseconds_per_call(
      200, [&](long i) { scene.visibility(cameras[static_cast<std::size_t>(i)], visible.data(), incidence.data()); });

  std::ostringstream out;
  out << "\"scene\": {\"object_triangles\": " << scene.object().num_triangles() << ", \"features\": " << m
      << ", \"line_of_sight_us\": " << sight_us << ", \"line_of_sight_per_s\": " << 1e6 / sight_us
      << ", \"line_of_sight_batch_us\": " << batch_us << ", \"line_of_sight_random_segments_us\": " << random_sight_us
      << ", \"visibility_per_camera_us\": " << camera_us;
  // Robot collision at the configurations the planner meets: IK solutions for cameras on the sphere.
  for (const char* name : {"puma560", "ur5"}) {
    const Robot robot =
        Robot::from_urdf_file(data_dir + "/robots/" + name + ".urdf", "base_link", "camera_optical_frame");
    const RobotCollision collision(robot, scene);
    KinematicsSolver solver(robot);
    std::vector<std::vector<Eigen::Isometry3d>> frames;
    std::vector<Eigen::VectorXd> configurations;
    Eigen::VectorXd seed = Eigen::VectorXd::Zero(robot.dof());
    for (int i = 0; i < 400 && configurations.size() < 200; ++i) {
      const auto q = solver.ik(look_at_pose(azimuth(rng), elevation(rng), centre, 0.45), seed);
      if (!q) continue;
      configurations.push_back(*q);
      frames.emplace_back();
      solver.link_frames(*q, frames.back());
    }
    const long n = static_cast<long>(frames.size());
    long colliding = 0;
    for (const auto& f : frames) colliding += collision.in_collision(f);
    const double check_us = microseconds_per_call(
        n, [&](long i) { blocked += collision.in_collision(frames[static_cast<std::size_t>(i)]); });
    std::vector<Eigen::Isometry3d> scratch;
    const double with_fk_us = microseconds_per_call(n, [&](long i) {
      solver.link_frames(configurations[static_cast<std::size_t>(i)], scratch);
      blocked += collision.in_collision(scratch);
    });
    out << ", \"" << name << "\": {\"collision_shapes\": " << collision.num_shapes() << ", \"configurations\": " << n
        << ", \"colliding_fraction\": " << static_cast<double>(colliding) / static_cast<double>(n)
        << ", \"collision_check_us\": " << check_us << ", \"collision_checks_per_s\": " << 1e6 / check_us
        << ", \"collision_check_with_link_frames_us\": " << with_fk_us << "}";
  }
  out << ", \"checksum\": " << blocked << "}";
  return out.str();
}
// ---- end scene ----------------------------------------------------------------------------------

}  // namespace

// ============================================================================== bench: nsga2 ====

namespace {

// NSGA-II on ZDT1 (30 variables, SBX 0.9 / 20, PM 1/n / 20): generations per second and where the
// time goes, for a small and a large population, on one thread (ZDT1's evaluation is too cheap to
// gain from threads; a problem whose evaluation costs microseconds is what they are for).
std::string bench_nsga2() {
  using namespace sensorplan;
  auto zdt1 = make_zdt(1, 30);
  std::ostringstream out;
  out.precision(4);
  out << "\"nsga2\": {\"problem\": \"zdt1\", \"n_var\": 30, \"runs\": [";
  bool first = true;
  for (int pop_size : {100, 1000}) {
    {
      const int threads = 1;
      Nsga2Settings s;
      s.pop_size = pop_size;
      s.generations = pop_size == 100 ? 1000 : 100;
      s.threads = threads;
      Nsga2 engine(*zdt1, s);
      const auto t0 = std::chrono::steady_clock::now();
      run_nsga2(engine, s, {});
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const Nsga2Timings& t = engine.timings();
      out << (first ? "" : ", ") << "{\"pop_size\": " << pop_size << ", \"threads\": " << resolve_threads(threads)
          << ", \"generations\": " << s.generations << ", \"generations_per_second\": " << s.generations / wall
          << ", \"seconds\": {\"total\": " << wall << ", \"evaluation\": " << t.evaluation
          << ", \"sorting\": " << t.sorting << ", \"crowding\": " << t.crowding << ", \"variation\": " << t.variation
          << "}}";
      first = false;
    }
  }
  out << "]}";
  return out.str();
}

}  // namespace
// ========================================================================== end bench: nsga2 ====

// ============================================================================ bench: planning ====

namespace {

// The default scenario's evaluation in C++: the paper's experiment, built here with the values of
// python/sensorplan/data/scenarios/paper.toml copied by hand (the C++ core reads no TOML):
//   [robot] puma560, base_link -> camera_optical_frame, base at the origin,
//           home = [0, pi/4, -pi, 0, pi/4, 0]
//   [camera] fx = fy = 800, cx = 320, cy = 240, 640 x 480 (the Intrinsics defaults)
//   [object] the bracket with its features, pose xyz (0.6, 0, 0.35), rpy (0, 0, pi)
//   [environment] table top at 0.35, centre (0.6, 0), 1.0 x 1.2, 0.05 thick
//   [sphere] centre = the posed mesh's bounding-box centre, radius 0.45, azimuth -180..180, elevation 0..90
//   [network] 4 cameras, min_views 2, max_incidence 80, image_margin 10
//   [objectives] max_diagonal, joint, genome order; [constraints] dominance, repair_tries 100, repair survey
//   [nsga2] N = 100, 100 generations, SBX 0.8 / 2, PM 0.012 / 2, seed 1
// Runs the whole engine with 1 thread (profiled: the time per part) and with all threads.
// Forwards to a problem and keeps every batch it evaluates (after the repair), to replay them.
class RecordingProblem : public Problem {
 public:
  explicit RecordingProblem(Problem& inner)
      : Problem(inner.n_obj(), inner.lower(), inner.upper(), inner.periodic()), inner_(inner) {}
  void evaluate(const Eigen::Ref<const RowMatrixXd>& X, Eigen::Ref<RowMatrixXd> F,
                Eigen::Ref<Eigen::VectorXd> violation, int threads) override {
    batches.emplace_back(X);
    inner_.evaluate(X, F, violation, threads);
  }
  void repair(Eigen::Ref<RowMatrixXd> X, int threads) override { inner_.repair(X, threads); }
  std::vector<RowMatrixXd> batches;

 private:
  Problem& inner_;
};

std::string bench_planning(const std::string& data_dir) {
  const Eigen::Isometry3d object_pose = pose_xyz_yaw(Eigen::Vector3d(0.6, 0.0, 0.35), M_PI);
  Box table;
  table.center = Eigen::Vector3d(0.6, 0.0, 0.325);
  table.size = Eigen::Vector3d(1.0, 1.2, 0.05);
  VisibilityOptions vis;
  vis.max_incidence = 80.0;
  vis.image_margin = 10.0;
  const Scene scene(Mesh::load(data_dir + "/objects/bracket.obj").transformed(object_pose),
                    Features::load_csv(data_dir + "/objects/bracket_features.csv").transformed(object_pose),
                    Environment(std::nullopt, table, {}), vis);
  const Robot robot = Robot::from_urdf_file(data_dir + "/robots/puma560.urdf", "base_link", "camera_optical_frame");
  PlanningSettings settings;
  settings.home.resize(6);
  settings.home << 0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0;
  settings.sphere_center = scene.object().bounds().center();
  Nsga2Settings engine_settings;
  engine_settings.pop_size = 100;
  engine_settings.generations = 100;
  engine_settings.crossover_prob = 0.8;
  engine_settings.crossover_eta = 2.0;
  engine_settings.mutation_prob = 0.012;
  engine_settings.mutation_eta = 2.0;
  engine_settings.seed = 1;

  std::ostringstream out;
  out.precision(4);
  out << "\"planning\": {\"scenario\": \"paper\", \"runs\": [";
  // One thread without and with self-collision (at the views and along the legs; the path check on
  // in both), profiled; then all threads with the defaults.
  const std::pair<int, bool> runs[] = {{1, false}, {1, true}, {0, true}};
  std::vector<RowMatrixXd> batches;  // every batch the one-thread run with self-collision evaluated
  for (const auto& [threads, self] : runs) {
    settings.self_collision = self;
    PlanningProblem problem(robot, scene, settings);  // fresh: no cache carried over
    problem.set_profiling(threads == 1);
    RecordingProblem recorder(problem);
    const std::clock_t cpu0 = std::clock();
    engine_settings.threads = threads;
    const auto t0 = Clock::now();
    Nsga2 engine(recorder, engine_settings);
    run_nsga2(engine, engine_settings, {});
    const double wall = seconds_since(t0);
    const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    const PlanningStatistics st = problem.statistics();
    const Nsga2Timings& t = engine.timings();
    out << (threads == 1 && !self ? "" : ", ") << "{\"threads\": " << resolve_threads(threads)
        << ", \"self_collision\": " << (self ? "true" : "false") << ", \"wall_s\": " << wall << ", \"cpu_s\": " << cpu
        << ", \"evaluations\": " << engine.evaluations()
        << ", \"evaluations_per_s\": " << static_cast<double>(engine.evaluations()) / t.evaluation
        << ", \"viewpoint_decodes\": " << st.viewpoint_decodes << ", \"cache_hits\": " << st.cache_hits
        << ", \"repaired_viewpoints\": " << st.repaired_viewpoints << ", \"seconds\": {\"evaluation\": " << t.evaluation
        << ", \"sorting\": " << t.sorting << ", \"crowding\": " << t.crowding << ", \"variation\": " << t.variation;
    if (threads == 1) {
      out << ", \"ik\": " << st.ik << ", \"collision\": " << st.collision << ", \"visibility\": " << st.visibility
          << ", \"covariance\": " << st.covariance << ", \"motion\": " << st.motion << ", \"path\": " << st.path;
    }
    out << "}}";
    if (threads == 1 && self) batches = std::move(recorder.batches);
  }
  // The same evaluations (the batches of the one-thread run with self-collision, in order) replayed
  // on fresh problems without and with self-collision, one thread: what self-collision costs on the
  // same plans (CPU seconds; the caches fill as in a run).
  out << "], \"replay\": {\"plans\": " << [&] {
    long n = 0;
    for (const auto& b : batches) n += b.rows();
    return n;
  }();
  for (const bool self : {false, true}) {
    settings.self_collision = self;
    PlanningProblem problem(robot, scene, settings);
    problem.set_profiling(true);
    const std::clock_t cpu0 = std::clock();
    for (const auto& X : batches) {
      RowMatrixXd F(X.rows(), 2);
      Eigen::VectorXd violation(X.rows());
      problem.evaluate(X, F, violation, 1);
    }
    const double cpu = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
    const PlanningStatistics st = problem.statistics();
    out << ", \"self_" << (self ? "on" : "off") << "\": {\"cpu_s\": " << cpu << ", \"collision_s\": " << st.collision
        << ", \"path_s\": " << st.path << ", \"ik_s\": " << st.ik << ", \"visibility_s\": " << st.visibility
        << ", \"infeasible\": " << st.infeasible << "}";
  }
  out << "}}";
  return out.str();
}

}  // namespace
// ======================================================================== end bench: planning ====

// ========================================================================== bench: scale ====
// The evaluation at scale (issue #18): the paper scenario (the planning bench's, seed 1, population
// 100) with m features sampled on the bracket (area-weighted, 3 mm apart, seed 1; those that at least
// two valid viewpoints of the 5-degree survey grid see, the first m of them) and n cameras, on 2
// threads. Evaluations per second of wall time in the engine's evaluation and per CPU second of the
// process (the machine is shared: the CPU figure is what the load does not change); the load average
// is printed with it. SENSORPLAN_BENCH_SCALE="m:n,m:n,..." picks the points (default 41:4 with the
// bundled features, and 1000:16); SENSORPLAN_BENCH_GENERATIONS the generations (default 20).
// The run is sp.plan's: a fresh problem (its caches hold only the repair survey's grid sights), and
// the initial population's first fifth made from the survey (`survey_seeds = "auto"`, seed 1);
// SENSORPLAN_BENCH_SURVEY_SEEDS=0 draws them all at random, as the bench did up to wave 7.
namespace {

double thread_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

// The paper scenario's scene with `features` (world frame) and its settings for n cameras.
struct PaperCell {
  Scene scene;
  Robot robot;
  PlanningSettings settings;
};

PaperCell paper_cell(const std::string& data_dir, const Features* features, int cameras) {
  const Eigen::Isometry3d object_pose = pose_xyz_yaw(Eigen::Vector3d(0.6, 0.0, 0.35), M_PI);
  Box table;
  table.center = Eigen::Vector3d(0.6, 0.0, 0.325);
  table.size = Eigen::Vector3d(1.0, 1.2, 0.05);
  VisibilityOptions vis;
  vis.max_incidence = 80.0;
  vis.image_margin = 10.0;
  const Mesh mesh = Mesh::load(data_dir + "/objects/bracket.obj").transformed(object_pose);
  Features f =
      features ? *features : Features::load_csv(data_dir + "/objects/bracket_features.csv").transformed(object_pose);
  PaperCell cell{Scene(mesh, std::move(f), Environment(std::nullopt, table, {}), vis),
                 Robot::from_urdf_file(data_dir + "/robots/puma560.urdf", "base_link", "camera_optical_frame"),
                 PlanningSettings{}};
  cell.settings.cameras = cameras;
  cell.settings.home.resize(6);
  cell.settings.home << 0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0;
  cell.settings.sphere_center = cell.scene.object().bounds().center();
  return cell;
}

// m features of the bracket that the survey sees twice (see above).
Features visible_features(const std::string& data_dir, int m) {
  const Eigen::Isometry3d object_pose = pose_xyz_yaw(Eigen::Vector3d(0.6, 0.0, 0.35), M_PI);
  const Mesh mesh = Mesh::load(data_dir + "/objects/bracket.obj").transformed(object_pose);
  const Features all = Features::sample(mesh, 3 * m, 0.003, 1);
  PaperCell cell = paper_cell(data_dir, &all, 4);
  PlanningProblem problem(cell.robot, cell.scene, cell.settings);
  const SphereSurvey survey = problem.survey(5.0, 0);
  std::vector<Eigen::Vector3d> points, normals;
  for (int j = 0; j < all.size() && static_cast<int>(points.size()) < m; ++j) {
    if (survey.seen_from[j] < 2) continue;
    points.push_back(all.points[j]);
    normals.push_back(all.normals[j]);
  }
  if (static_cast<int>(points.size()) < m)
    SENSORPLAN_THROW(InvalidArgument, "bench scale: only ", points.size(), " of ", all.size(), " features are seen");
  return Features(points, normals);
}

std::string bench_scale(const std::string& data_dir) {
  std::vector<std::pair<int, int>> points = {{41, 4}, {1000, 16}};
  if (const char* env = std::getenv("SENSORPLAN_BENCH_SCALE")) {
    points.clear();
    std::istringstream in(env);
    std::string item;
    while (std::getline(in, item, ',')) {
      const auto colon = item.find(':');
      points.emplace_back(std::stoi(item.substr(0, colon)), std::stoi(item.substr(colon + 1)));
    }
  }
  int generations = 20;
  if (const char* env = std::getenv("SENSORPLAN_BENCH_GENERATIONS")) generations = std::stoi(env);
  int survey_seeds = 100 / 5;  // the planner's "auto": a fifth of the population
  if (const char* env = std::getenv("SENSORPLAN_BENCH_SURVEY_SEEDS")) survey_seeds = std::stoi(env);
  std::ostringstream out;
  out.precision(5);
  out << "\"scale\": {\"threads\": 2, \"population\": 100, \"generations\": " << generations
      << ", \"survey_seeds\": " << survey_seeds << ", \"runs\": [";
  bool first = true;
  for (const auto& [m, n] : points) {
    // 41 features: the bundled ones (the default scenario); otherwise sampled.
    std::optional<Features> sampled;
    if (m != 41) sampled = visible_features(data_dir, m);
    PaperCell cell = paper_cell(data_dir, sampled ? &*sampled : nullptr, n);
    // What one camera position's sight lines cost (Scene::sight, all m features), over 200 random
    // positions of the viewing sphere.
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> azimuth(-180.0, 180.0), elevation(0.0, 90.0);
    std::vector<Eigen::Vector3d> eyes;
    for (int k = 0; k < 200; ++k)
      eyes.push_back(viewing_sphere_point(azimuth(rng), elevation(rng), cell.settings.sphere_center, 0.45));
    std::vector<std::uint8_t> clear(static_cast<std::size_t>(m));
    std::vector<double> incidence(static_cast<std::size_t>(m));
    long seen = 0;
    const double sight_cpu0 = thread_cpu_seconds();
    for (int rep = 0; rep < 5; ++rep)
      for (const Eigen::Vector3d& eye : eyes) {
        cell.scene.sight(eye, clear.data(), incidence.data());
        for (std::uint8_t c : clear) seen += c;
      }
    const double sight_us = 1e6 * (thread_cpu_seconds() - sight_cpu0) / (5.0 * static_cast<double>(eyes.size()));
    // The same, one segment walk per feature (Scene::sight before issue #18), and the answers compared.
    const auto& fp = cell.scene.features().points;
    const double cos_max = std::cos(cell.scene.options().max_incidence * M_PI / 180.0);
    long differ = 0;
    std::vector<std::uint8_t> one_by_one(static_cast<std::size_t>(m));
    const double walk_cpu0 = thread_cpu_seconds();
    for (int rep = 0; rep < 5; ++rep)
      for (const Eigen::Vector3d& eye : eyes) {
        for (std::size_t k = 0; k < fp.size(); ++k) {
          const Eigen::Vector3d to_eye = (eye - fp[k]).normalized();
          const double c = std::clamp(to_eye.dot(cell.scene.features().normals[k]), -1.0, 1.0);
          incidence[k] = std::acos(c) * (180.0 / M_PI);
          one_by_one[k] = c >= cos_max && !cell.scene.occluded(eye, fp[k]);
        }
        if (rep == 0) {
          cell.scene.sight(eye, clear.data(), incidence.data());
          for (std::size_t k = 0; k < fp.size(); ++k) differ += clear[k] != one_by_one[k];
        }
      }
    const double walk_us = 1e6 * (thread_cpu_seconds() - walk_cpu0) / (5.0 * static_cast<double>(eyes.size()));
    PlanningProblem problem(cell.robot, cell.scene, cell.settings);
    const bool profile = std::getenv("SENSORPLAN_BENCH_PROFILE") != nullptr;
    problem.set_profiling(profile);
    Nsga2Settings es;
    es.pop_size = 100;
    es.generations = generations;
    es.crossover_prob = 0.8;
    es.crossover_eta = 2.0;
    es.mutation_prob = 0.012;
    es.mutation_eta = 2.0;
    es.seed = 1;
    es.threads = 2;
    if (survey_seeds > 0) es.initial = problem.survey_seeds(survey_seeds, es.seed);  // as sp.plan
    double load[1] = {0.0};
    getloadavg(load, 1);
    const double cpu0 = process_cpu_seconds();
    const auto t0 = Clock::now();
    Nsga2 engine(problem, es);
    run_nsga2(engine, es, {});
    const double wall = seconds_since(t0), cpu = process_cpu_seconds() - cpu0;
    const PlanningStatistics st = problem.statistics();
    // A digest of the final population's objectives, to compare builds bit for bit.
    std::uint64_t digest = 1469598103934665603ULL;
    const RowMatrixXd& F = engine.population().F;
    for (Eigen::Index r = 0; r < F.rows(); ++r)
      for (Eigen::Index c = 0; c < F.cols(); ++c) {
        std::uint64_t b;
        const double v = F(r, c);
        std::memcpy(&b, &v, sizeof b);
        digest = (digest ^ b) * 1099511628211ULL;
      }
    out << (first ? "" : ", ") << "{\"features\": " << m << ", \"cameras\": " << n
        << ", \"evaluations\": " << engine.evaluations() << ", \"wall_s\": " << wall << ", \"cpu_s\": " << cpu
        << ", \"evaluations_per_wall_s\": " << static_cast<double>(engine.evaluations()) / wall
        << ", \"evaluations_per_cpu_s\": " << static_cast<double>(engine.evaluations()) / cpu
        << ", \"load_average\": " << load[0] << ", \"sight_per_position_cpu_us\": " << sight_us
        << ", \"sight_one_walk_per_feature_cpu_us\": " << walk_us << ", \"sight_answers_differing\": " << differ
        << ", \"clear_per_position\": " << static_cast<double>(seen) / (5.0 * static_cast<double>(eyes.size()))
        << ", \"viewpoint_decodes\": " << st.viewpoint_decodes << ", \"cache_hits\": " << st.cache_hits
        << ", \"infeasible\": " << st.infeasible << ", \"repaired_viewpoints\": " << st.repaired_viewpoints
        << ", \"lost_viewpoints\": " << st.lost_viewpoints << ", \"digest\": \"" << std::hex << digest << std::dec
        << "\"";
    if (profile) {
      out << ", \"seconds\": {\"ik\": " << st.ik << ", \"collision\": " << st.collision
          << ", \"visibility\": " << st.visibility << ", \"covariance\": " << st.covariance
          << ", \"motion\": " << st.motion << ", \"path\": " << st.path
          << ", \"engine_evaluation\": " << engine.timings().evaluation << "}";
    }
    out << "}";
    first = false;
  }
  out << "]}";
  return out.str();
}

}  // namespace
// ====================================================================== end bench: scale ====

// ====================================================================== bench: collision ====
// Self-collision and motion between views on the paper scenario's PUMA 560 (the planning bench's
// scene): the cost of one viewpoint check without and with the self-collision pairs; of one path
// check (a leg between two random valid configurations); and of a plan's evaluation (2000 random
// plans, no cache, one thread) with each check off and on.
namespace {
std::string bench_collision(const std::string& data_dir) {
  const Eigen::Isometry3d object_pose = pose_xyz_yaw(Eigen::Vector3d(0.6, 0.0, 0.35), M_PI);
  Box table;
  table.center = Eigen::Vector3d(0.6, 0.0, 0.325);
  table.size = Eigen::Vector3d(1.0, 1.2, 0.05);
  const Scene scene(Mesh::load(data_dir + "/objects/bracket.obj").transformed(object_pose),
                    Features::load_csv(data_dir + "/objects/bracket_features.csv").transformed(object_pose),
                    Environment(std::nullopt, table, {}));
  const Robot robot = Robot::from_urdf_file(data_dir + "/robots/puma560.urdf", "base_link", "camera_optical_frame");
  RobotCollision plain(robot, scene), with_self(robot, scene);
  const SelfCollisionMatrix matrix = self_collision_matrix(robot, with_self);
  with_self.set_self_pairs(self_collision_shape_pairs(with_self, matrix));
  KinematicsSolver solver(robot);
  std::mt19937_64 rng(3);
  std::vector<std::vector<Eigen::Isometry3d>> frames;
  std::vector<Eigen::VectorXd> free;
  while (frames.size() < 2000) {
    const Eigen::VectorXd q = random_configuration(robot, rng);
    std::vector<Eigen::Isometry3d> f;
    solver.link_frames(q, f);
    if (with_self.in_collision(f)) continue;
    frames.push_back(f);
    free.push_back(q);
  }
  const long n = static_cast<long>(frames.size());
  long sink = 0;
  const double us_plain =
      microseconds_per_call(n, [&](long k) { sink += plain.in_collision(frames[static_cast<std::size_t>(k)]); });
  const double us_self =
      microseconds_per_call(n, [&](long k) { sink += with_self.in_collision(frames[static_cast<std::size_t>(k)]); });
  const PathCollision plain_path(robot, plain);
  std::vector<Eigen::Isometry3d> scratch;
  const double us_plain_leg = microseconds_per_call(n - 1, [&](long k) {
    sink +=
        plain_path.collides(free[static_cast<std::size_t>(k)], free[static_cast<std::size_t>(k + 1)], solver, scratch);
  });
  PathCheckCounts plain_counts;  // (counted apart: microseconds_per_call may repeat the calls)
  long plain_colliding = 0;
  for (long k = 0; k + 1 < n; ++k) {
    plain_colliding += plain_path.collides(free[static_cast<std::size_t>(k)], free[static_cast<std::size_t>(k + 1)],
                                           solver, scratch, &plain_counts);
  }
  const auto t_maps = Clock::now();
  const PathCollision path(robot, with_self);
  const double maps_s = seconds_since(t_maps);  // (cached if the planning section ran before)
  const auto t_cached = Clock::now();
  const PathCollision path_again(robot, with_self);
  const double maps_cached_s = seconds_since(t_cached);
  const double us_leg = microseconds_per_call(n - 1, [&](long k) {
    sink += path.collides(free[static_cast<std::size_t>(k)], free[static_cast<std::size_t>(k + 1)], solver, scratch);
  });
  PathCheckCounts counts;
  long colliding = 0;
  for (long k = 0; k + 1 < n; ++k) {
    colliding += path.collides(free[static_cast<std::size_t>(k)], free[static_cast<std::size_t>(k + 1)], solver,
                               scratch, &counts);
  }
  PlanningSettings settings;
  settings.home.resize(6);
  settings.home << 0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0;
  settings.sphere_center = scene.object().bounds().center();
  settings.cache_entries = 0;
  Eigen::MatrixXd plans(2000, 2 * settings.cameras);
  std::uniform_real_distribution<double> az(-180.0, 180.0), el(0.0, 90.0);
  for (Eigen::Index r = 0; r < plans.rows(); ++r)
    for (int i = 0; i < settings.cameras; ++i) {
      plans(r, 2 * i) = az(rng);
      plans(r, 2 * i + 1) = el(rng);
    }
  std::ostringstream out;
  out.precision(4);
  out << "\"collision\": {\"robot\": \"puma560\", \"self_pairs\": " << matrix.checked.size()
      << ", \"check_us\": " << us_plain << ", \"check_with_self_us\": " << us_self
      << ", \"path_leg_without_self_us\": " << us_plain_leg << ", \"path_legs\": " << n - 1
      << ", \"path_colliding_legs_without_self\": " << plain_colliding << ", \"path_colliding_legs\": " << colliding
      << ", \"path_samples_per_leg_without_self\": "
      << static_cast<double>(plain_counts.samples) / static_cast<double>(n - 1) << ", \"pair_maps\": " <<
      [&] {
        int m = 0;
        for (const auto& p : path.pair_maps()) m += p != nullptr;
        return m;
      }()
      << ", \"pair_maps_build_s\": " << maps_s << ", \"pair_maps_again_s\": " << maps_cached_s
      << ", \"path_distance_queries_per_leg_without_self\": "
      << static_cast<double>(plain_counts.distance_queries) / static_cast<double>(n - 1)
      << ", \"path_exact_checks_per_leg_without_self\": "
      << static_cast<double>(plain_counts.exact_checks) / static_cast<double>(n - 1) << ", \"path_leg_us\": " << us_leg
      << ", \"path_strides_per_leg\": " << static_cast<double>(counts.strides) / static_cast<double>(n - 1)
      << ", \"path_samples_per_leg\": " << static_cast<double>(counts.samples) / static_cast<double>(n - 1)
      << ", \"path_distance_queries_per_leg\": "
      << static_cast<double>(counts.distance_queries) / static_cast<double>(n - 1)
      << ", \"path_exact_checks_per_leg\": " << static_cast<double>(counts.exact_checks) / static_cast<double>(n - 1)
      << ", \"path_map_crossings_per_leg\": " << static_cast<double>(counts.map_crossings) / static_cast<double>(n - 1)
      << ", \"plan_evaluation_us\": {";
  const std::pair<bool, bool> modes[] = {{false, false}, {true, false}, {false, true}, {true, true}};
  for (const auto& [self, legs] : modes) {
    settings.self_collision = self;
    settings.path_collision = legs;
    PlanningProblem problem(robot, scene, settings);
    const double us = microseconds_per_call(plans.rows(), [&](long r) {
      sink += static_cast<long>(problem.evaluate_plan(plans.row(r).transpose()).violation);
    });
    out << (self || legs ? ", " : "") << "\"self_" << (self ? "on" : "off") << "_path_" << (legs ? "on" : "off")
        << "\": " << us;
  }
  out << "}, \"sink\": " << (sink % 2) << "}";
  return out.str();
}
}  // namespace
// ====================================================================== end bench: collision ====

int main(int argc, char** argv) {
  const char* usage =
      "usage: sensorplan_bench [--section NAME]... [DATA_DIR]\n"
      "  Prints one JSON object with the figures of each section (default: all of them).\n"
      "  NAME: kinematics, closed_form_ik, closed_form_ik_count, uncertainty, nsga2, scene, planning, collision, "
      "scale.\n"
      "  DATA_DIR defaults to the source tree's python/sensorplan/data.\n";
  std::string data_dir = SENSORPLAN_DATA_DIR;
  std::vector<std::string> wanted;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "-h" || arg == "--help") {
      std::cout << usage;
      return 0;
    }
    if (arg == "--section" && i + 1 < argc) {
      wanted.emplace_back(argv[++i]);
    } else if (!arg.empty() && arg[0] == '-') {
      std::cerr << "sensorplan_bench: unknown option " << arg << "\n" << usage;
      return 2;
    } else {
      data_dir = arg;
    }
  }
  using Section = std::string (*)(const std::string&);
  const std::vector<std::pair<std::string, Section>> all = {
      {"kinematics", bench_kinematics},
      {"closed_form_ik", bench_closed_form},
      {"closed_form_ik_count", bench_closed_form_count},
      {"uncertainty", [](const std::string&) { return bench_uncertainty(); }},
      {"nsga2", [](const std::string&) { return bench_nsga2(); }},
      {"scene", bench_scene},
      {"planning", bench_planning},
      {"collision", bench_collision},
      {"scale", bench_scale},
  };
  for (const std::string& w : wanted) {
    if (std::none_of(all.begin(), all.end(), [&](const auto& s) { return s.first == w; })) {
      std::cerr << "sensorplan_bench: unknown section " << w << "\n" << usage;
      return 2;
    }
  }
  try {
    std::cout << "{\n  ";
    bool first = true;
    for (const auto& [name, run] : all) {
      if (!wanted.empty() && std::find(wanted.begin(), wanted.end(), name) == wanted.end()) continue;
      std::cout << (first ? "" : ",\n  ") << run(data_dir) << std::flush;
      first = false;
    }
    std::cout << "\n}\n";
  } catch (const std::exception& e) {
    std::cerr << "\nsensorplan_bench: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
