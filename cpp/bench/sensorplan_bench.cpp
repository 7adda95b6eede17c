// Standalone benchmark of sensorplan's C++ core; prints one JSON object. Each area contributes one
// section: a function returning a `"name": {...}` fragment, listed in main().
#include <algorithm>
#include <chrono>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "sensorplan/camera.hpp"
#include "sensorplan/uncertainty.hpp"

namespace {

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
  const double noise_rate = calls_per_second(5'000'000, 5, [&](long i) {
    sink = sink + sp::image_noise(static_cast<double>(i & 1023) * (80.0 / 1024.0));
  });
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

}  // namespace

int main() {
  const std::vector<std::string> sections = {
      bench_uncertainty(),
  };
  std::cout << "{";
  for (std::size_t i = 0; i < sections.size(); ++i) std::cout << (i ? ", " : "") << sections[i];
  std::cout << "}\n";
  return 0;
}
