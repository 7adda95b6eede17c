// Environment tests: the table and obstacles, their line of sight against sampled segments.
#include <gtest/gtest.h>

#include <random>

#include "scene_fixtures.hpp"
#include "sensorplan/environment.hpp"
#include "sensorplan/errors.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using Eigen::Vector3i;
using namespace scene_fixtures;

TEST(Environment, TableAndObstaclesBlockAndContain) {
  sp::Box wall;
  wall.center = Vector3d(0, 0, 1);
  wall.size = Vector3d(0.1, 2, 2);
  const sp::Environment env(0.0, std::nullopt, {wall});
  EXPECT_TRUE(env.contains(Vector3d(0, 0, -0.01)));
  EXPECT_TRUE(env.contains(Vector3d(0.04, 0.9, 1.9)));
  EXPECT_FALSE(env.contains(Vector3d(0.06, 0, 1)));
  EXPECT_TRUE(env.occluded(Vector3d(-1, 0, 1), Vector3d(1, 0, 1), kEndEpsilon));       // through the wall
  EXPECT_FALSE(env.occluded(Vector3d(-1, 0, 2.5), Vector3d(1, 0, 2.5), kEndEpsilon));  // over it
  EXPECT_TRUE(env.occluded(Vector3d(1, 0, 0.5), Vector3d(2, 0, -0.5), kEndEpsilon));   // into the table
  EXPECT_FALSE(env.occluded(Vector3d(1, 0, 0.5), Vector3d(2, 0, 0.01), kEndEpsilon));
  EXPECT_THROW(sp::Environment(0.0, wall, {}), sp::InvalidArgument);
  sp::Box flat = wall;
  flat.size.z() = 0.0;
  EXPECT_THROW(sp::Environment(std::nullopt, std::nullopt, {flat}), sp::InvalidArgument);
}

// Random segments against a plane table and rotated boxes, checked by sampling each segment densely:
// a sample inside a box shrunk by the margin means blocked; no sample inside the boxes grown by half
// the sample spacing (and the margin) means clear; in between (a near-tangent segment) either will do.
TEST(Environment, LineOfSightAgreesWithSampledSegments) {
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<sp::Box> boxes;
  for (int k = 0; k < 3; ++k) {
    sp::Box b;
    b.center = Vector3d(u(rng), u(rng), 0.6 + 0.4 * u(rng));
    b.size = Vector3d(0.4 + 0.4 * std::abs(u(rng)), 0.4 + 0.4 * std::abs(u(rng)), 0.4 + 0.4 * std::abs(u(rng)));
    b.rotation = Eigen::AngleAxisd(3.0 * u(rng), Vector3d(u(rng), u(rng), u(rng)).normalized()).toRotationMatrix();
    boxes.push_back(b);
  }
  const double table = 0.1;
  const sp::Environment env(table, std::nullopt, boxes);
  auto in_boxes = [&](const Vector3d& p, double grow) {
    if (p.z() < table + grow) return true;
    return std::any_of(boxes.begin(), boxes.end(), [&](const sp::Box& b) {
      const Vector3d local = b.rotation.transpose() * (p - b.center);
      return (local.cwiseAbs().array() <= 0.5 * b.size.array() + grow).all();
    });
  };
  constexpr int kSamples = 4000;
  int blocked = 0, clear = 0;
  for (int i = 0; i < 3000; ++i) {
    const Vector3d origin(1.5 * u(rng), 1.5 * u(rng), 0.8 + 0.7 * u(rng));
    const Vector3d target(1.5 * u(rng), 1.5 * u(rng), 0.8 + 0.7 * u(rng));
    const Vector3d end = origin + (target - origin) * (1.0 - kEndEpsilon / (target - origin).norm());
    const double step = (end - origin).norm() / kSamples;
    bool inside = false, near = false;
    for (int k = 0; k <= kSamples; ++k) {
      const Vector3d p = origin + (end - origin) * (static_cast<double>(k) / kSamples);
      inside = inside || in_boxes(p, -1e-6);
      near = near || in_boxes(p, 0.5 * step + 2e-6);
    }
    const bool got = env.occluded(origin, target, kEndEpsilon);
    if (inside) {
      EXPECT_TRUE(got) << "segment " << i;
    }
    if (!near) {
      EXPECT_FALSE(got) << "segment " << i;
    }
    blocked += inside;
    clear += !near;
  }
  EXPECT_GT(blocked, 500) << clear;  // both outcomes well represented
  EXPECT_GT(clear, 500) << blocked;
}
