// Free maps against the closed form: l0 and l2 of a planar arm of spheres (radii 0.1) have centres
// |cos(q2 / 2)| m apart, so they touch when |cos(q2 / 2)| < 0.2, whatever q1; a 1-D map over q2 (the
// sphere l0 is centred on j1's axis, so q1 does not count). Every marked cell must be free by the
// closed form; the unmarked ones must lie near the contact region (the proof is not loose); a path's
// proved-free stretch (free_until) must hold no contact, checked at 1e-5 of the path, and end where the
// line enters a cell not marked. And a 2-D map
// (l0 and l3 over j2 and j3) against brute force sampling of the exact check.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "arm_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/pair_map.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using namespace scene_fixtures;

TEST(PairFreeMap, OneJointAgainstTheClosedForm) {
  const sp::Robot robot = pair_map_arm();
  const sp::Scene scene = far_scene();
  const sp::RobotCollision geometry(robot, scene);
  const sp::PairFreeMap map(robot, geometry, 0, 2, {1}, 12);
  // Cells of 2 pi / 4096 of q2: marked ones free by the closed form over the whole cell.
  const double w = 2.0 * M_PI / 4096.0;
  int marked = 0, near = 0;
  for (int c = 0; c < 4096; ++c) {
    Eigen::VectorXd q(3);
    q << 0.7, -M_PI + (c + 0.5) * w, 0.0;
    double least = 1e9;
    for (int i = 0; i <= 20; ++i) least = std::min(least, std::abs(std::cos((-M_PI + (c + i / 20.0) * w) / 2.0)));
    if (map.free_at(q)) {
      ++marked;
      EXPECT_GT(least, 0.2) << "cell " << c;
    } else {
      near += least < 0.25;  // unmarked cells are in or beside the contact region
    }
  }
  EXPECT_EQ(marked + near, 4096);
  EXPECT_NEAR(map.free_fraction(), marked / 4096.0, 1e-12);
  EXPECT_GT(marked, 3000);  // |cos(q2/2)| >= 0.2 on 87% of the range

  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-3.1, 3.1);
  int crossed = 0, stopped = 0;
  for (int k = 0; k < 300; ++k) {
    Eigen::VectorXd qa(3), qb(3);
    qa << u(rng), u(rng), u(rng);
    qb << u(rng), u(rng), u(rng);
    const double until = map.free_until(qa, qb - qa, 0.0);
    EXPECT_EQ(until > 0.0, map.free_at(qa));
    for (int i = 0; until > 0.0 && i <= 100000 && i <= until * 100000; ++i) {
      const double q2 = qa[1] + (i / 100000.0) * (qb[1] - qa[1]);
      ASSERT_GT(std::abs(std::cos(q2 / 2.0)), 0.2) << "leg " << k << " t " << i / 100000.0;
    }
    crossed += until >= 1.0;
    // and no shorter than the marks: just past it (1e-6 of the leg, well within a cell) the line is in
    // a cell not marked
    if (until > 0.0 && until < 1.0) {
      EXPECT_FALSE(map.free_at(qa + (until + 1e-6) * (qb - qa))) << "leg " << k;
      ++stopped;
    }
  }
  EXPECT_GT(crossed, 30);
  EXPECT_GT(stopped, 20);  // measured: 29
  EXPECT_THROW(sp::PairFreeMap(robot, geometry, 2, 0, {1}), sp::InvalidArgument);
  EXPECT_THROW(sp::PairFreeMap(robot, geometry, 0, 2, {}), sp::InvalidArgument);
}

TEST(PairFreeMap, TwoJointsAgainstTheExactCheck) {
  const sp::Robot robot = pair_map_arm();
  const sp::Scene scene = far_scene();
  const sp::RobotCollision geometry(robot, scene);
  const sp::PairFreeMap map(robot, geometry, 0, 3, {1, 2}, 7);
  sp::KinematicsSolver solver(robot);
  std::vector<Eigen::Isometry3d> frames;
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  int marked = 0, touching = 0;
  for (int k = 0; k < 20000; ++k) {
    Eigen::VectorXd q(3);
    q << u(rng), u(rng), u(rng);
    solver.link_frames(q, frames);
    const bool touch = geometry.shapes_touch(0, 3, frames);
    touching += touch;
    if (map.free_at(q)) {
      ++marked;
      EXPECT_FALSE(touch) << q.transpose();
    }
  }
  EXPECT_GT(touching, 100);
  EXPECT_GT(marked, 10000);
  for (int k = 0; k < 100; ++k) {
    Eigen::VectorXd qa(3), qb(3);
    qa << u(rng), u(rng), u(rng);
    qb << u(rng), u(rng), u(rng);
    const double until = map.free_until(qa, qb - qa, 0.0);
    for (int i = 0; until > 0.0 && i <= 10000 && i <= until * 10000; ++i) {
      solver.link_frames(qa + (i / 10000.0) * (qb - qa), frames);
      ASSERT_FALSE(geometry.shapes_touch(0, 3, frames)) << "leg " << k << " t " << i / 10000.0;
    }
  }
}

// The process-wide cache: the same robot and shapes give the same map (the very object), marking the
// same cells as a map built afresh; a robot whose limits differ, or a shape that differs, another.
TEST(PairFreeMap, CachedPerRobotAndShapes) {
  const sp::Robot robot = pair_map_arm();
  const sp::Scene scene = far_scene();
  const sp::RobotCollision geometry(robot, scene), again(robot, scene);
  const auto first = sp::cached_pair_map(robot, geometry, 0, 3, {1, 2}, 7);
  const auto second = sp::cached_pair_map(robot, again, 0, 3, {1, 2}, 7);
  EXPECT_EQ(first.get(), second.get());
  const sp::PairFreeMap fresh(robot, geometry, 0, 3, {1, 2}, 7);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-M_PI, M_PI);
  for (int k = 0; k < 5000; ++k) {
    Eigen::VectorXd q(3);
    q << u(rng), u(rng), u(rng);
    ASSERT_EQ(first->free_at(q), fresh.free_at(q));
  }
  EXPECT_NE(sp::cached_pair_map(robot, geometry, 0, 3, {1, 2}, 6).get(), first.get());  // another depth
  std::string urdf = "<robot name='s'>" + sphere_link("l0", 0.1, "0 0 0") + sphere_link("l1", 0.05, "0.25 0 0.3") +
                     sphere_link("l2", 0.1, "0.5 0 0") + sphere_link("l3", 0.06, "0.3 0 0") +
                     revolute_z_joint("j1", "l0", "l1", "0 0 0") + revolute_z_joint("j2", "l1", "l2", "0.5 0 0") +
                     revolute_z_joint("j3", "l2", "l3", "0.5 0 0") + "</robot>";
  const sp::Robot fatter = sp::Robot::from_urdf_string(urdf, "l0", "l3");  // l3's sphere 0.06, not 0.05
  const sp::RobotCollision fat(fatter, scene);
  const auto other = sp::cached_pair_map(fatter, fat, 0, 3, {1, 2}, 7);
  EXPECT_NE(other.get(), first.get());
  EXPECT_LT(other->free_fraction(), first->free_fraction());
}
