// Robot collision tests: hand-built shapes, mesh shapes, the bundled Puma through a table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "scene_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"
#include "sensorplan/scene.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using Eigen::Vector3i;
using namespace scene_fixtures;

namespace {
sp::CollisionShape shape(sp::CollisionShape::Kind kind, const Vector3d& size, int link,
                         const Vector3d& offset = Vector3d::Zero()) {
  sp::CollisionShape s;
  s.kind = kind;
  s.size = size;
  s.link = link;
  s.link_name = "link" + std::to_string(link);
  s.origin.translation() = offset;
  return s;
}

Eigen::Isometry3d at(const Vector3d& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = p;
  return t;
}

// An L made of two boxes: its bounding box [0, 0.2] x [-0.05, 0.05] x [0, 0.2] has a clear notch
// above the foot, x in (0.04, 0.2], z in (0.04, 0.2].
sp::Scene l_scene() {
  std::vector<Vector3d> v;
  std::vector<Vector3i> f;
  add_box(Vector3d(0, -0.05, 0), Vector3d(0.2, 0.05, 0.04), v, f);
  add_box(Vector3d(0, -0.05, 0.04), Vector3d(0.04, 0.05, 0.2), v, f);
  return sp::Scene(sp::Mesh(v, f, "L"), sp::Features({Vector3d(0.1, 0, 0.04)}, {Vector3d::UnitZ()}),
                   sp::Environment(0.0, std::nullopt, {}));
}
}  // namespace

TEST(RobotCollision, HandBuiltShapes) {
  using Kind = sp::CollisionShape::Kind;
  const sp::Scene scene = l_scene();
  // Base: a cylinder standing 1 cm into the table (allowed to touch it); link 1: a 0.4 m cylinder; link 2:
  // a 2 cm sphere.
  const std::vector<sp::CollisionShape> shapes = {shape(Kind::Cylinder, Vector3d(0.1, 0.2, 0), 0, Vector3d(0, 0, 0.09)),
                                                  shape(Kind::Cylinder, Vector3d(0.03, 0.4, 0), 1),
                                                  shape(Kind::Sphere, Vector3d(0.02, 0, 0), 2)};
  const sp::RobotCollision robot(shapes, 3, scene, at(Vector3d(-0.5, 0, 0)));
  // Link frames in the base frame; the base sits at x = -0.5 in the world.
  const Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  const auto clear = std::vector<Eigen::Isometry3d>{base, at(Vector3d(0, 0, 0.5)), at(Vector3d(0.3, 0, 0.5))};
  EXPECT_FALSE(robot.in_collision(clear));
  // Link 1 through the table: it spans z in [-0.1, 0.3].
  const auto through_table = std::vector<Eigen::Isometry3d>{base, at(Vector3d(0, 0, 0.1)), at(Vector3d(0.3, 0, 0.5))};
  const auto contact = robot.first_contact(through_table);
  ASSERT_TRUE(contact.has_value());
  EXPECT_EQ(contact->obstacle, "table");
  EXPECT_EQ(contact->link_name, "link1");
  // The sphere in the L's notch (world (0.12, 0, 0.12)): inside its bounding box, clear of it.
  const auto in_notch = std::vector<Eigen::Isometry3d>{base, at(Vector3d(0, 0, 0.5)), at(Vector3d(0.62, 0, 0.12))};
  EXPECT_FALSE(robot.in_collision(in_notch));
  // Moved 7 cm toward the upright (centre 0.01 m from its face at x = 0.04): touching it.
  const auto on_upright = std::vector<Eigen::Isometry3d>{base, at(Vector3d(0, 0, 0.5)), at(Vector3d(0.55, 0, 0.12))};
  ASSERT_TRUE(robot.first_contact(on_upright).has_value());
  EXPECT_EQ(robot.first_contact(on_upright)->obstacle, "object");
  // Wholly inside the foot (world (0.1, 0, 0.02), radius 1 cm < 2 cm from every face): no surface
  // crossing, still a collision.
  const sp::RobotCollision small({shape(Kind::Sphere, Vector3d(0.01, 0, 0), 1)}, 2, scene);
  EXPECT_FALSE(small.in_collision({base, at(Vector3d(0.1, 0, 0.1))}));
  ASSERT_TRUE(small.first_contact({base, at(Vector3d(0.1, 0, 0.02))}).has_value());
  EXPECT_EQ(small.first_contact({base, at(Vector3d(0.1, 0, 0.02))})->obstacle, "object");
  // Without the base's table allowance, the base touches the table.
  sp::RobotCollisionOptions strict;
  strict.table_contact_links = {};
  EXPECT_TRUE(sp::RobotCollision(shapes, 3, scene, at(Vector3d(-0.5, 0, 0)), strict).in_collision(clear));
  EXPECT_THROW(robot.in_collision({base}), sp::InvalidArgument);
}

// built_from: true for the shapes a geometry was built from, false for any of them with another
// link, origin, kind or size.
TEST(RobotCollision, BuiltFromTellsItsOwnShapes) {
  sp::CollisionShape sphere, cylinder, box;
  sphere.kind = sp::CollisionShape::Kind::Sphere;
  sphere.size = Vector3d(0.1, 0, 0);
  sphere.link = 1;
  cylinder.kind = sp::CollisionShape::Kind::Cylinder;
  cylinder.size = Vector3d(0.05, 0.3, 0);
  cylinder.origin.translate(Vector3d(0.1, 0.0, 0.2));
  cylinder.link = 2;
  box.kind = sp::CollisionShape::Kind::Box;
  box.size = Vector3d(0.1, 0.2, 0.3);
  box.link = 2;
  const std::vector<sp::CollisionShape> shapes = {sphere, cylinder, box};
  const sp::Mesh far = box_mesh(Vector3d(20, 0, 0), Vector3d(20.1, 0.1, 0.1));
  const sp::RobotCollision collision(
      shapes, 3, sp::Scene(far, sp::Features({Vector3d(20, 0, 0.1)}, {Vector3d::UnitZ()}), sp::Environment()));
  for (int s = 0; s < 3; ++s) {
    EXPECT_TRUE(collision.built_from(s, shapes[static_cast<std::size_t>(s)])) << s;
    sp::CollisionShape other = shapes[static_cast<std::size_t>(s)];
    other.link = 0;
    EXPECT_FALSE(collision.built_from(s, other)) << s;
    other = shapes[static_cast<std::size_t>(s)];
    other.origin.translate(Vector3d(0.0, 0.01, 0.0));
    EXPECT_FALSE(collision.built_from(s, other)) << s;
    other = shapes[static_cast<std::size_t>(s)];
    other.size *= 1.5;
    EXPECT_FALSE(collision.built_from(s, other)) << s;
    for (int t = 0; t < 3; ++t) {  // another kind (moved onto this one's link and origin)
      if (t == s) continue;
      other = shapes[static_cast<std::size_t>(t)];
      other.link = shapes[static_cast<std::size_t>(s)].link;
      other.origin = shapes[static_cast<std::size_t>(s)].origin;
      EXPECT_FALSE(collision.built_from(s, other)) << s << " as " << t;
    }
  }
}

TEST(RobotCollision, MeshShapesAndBadShapes) {
  using Kind = sp::CollisionShape::Kind;
  const sp::Scene scene = l_scene();
  // A unit cube mesh scaled to 0.1 m.
  const auto path = temp_file("cube.obj",
                              "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                              "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\nf 2 3 7\nf 2 7 6\n"
                              "f 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n");
  auto cube = shape(Kind::Mesh, Vector3d(0.1, 0.1, 0.1), 1);
  cube.mesh_path = path;
  const sp::RobotCollision robot({cube}, 2, scene);
  const Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  EXPECT_FALSE(robot.in_collision({base, at(Vector3d(-0.5, 0, 0.2))}));
  EXPECT_TRUE(robot.in_collision({base, at(Vector3d(-0.5, 0, -0.05))}));     // half below the table
  EXPECT_TRUE(robot.in_collision({base, at(Vector3d(-0.05, -0.05, 0.1))}));  // into the upright
  auto missing = cube;
  missing.mesh_path = "/nonexistent/link.stl";
  EXPECT_THROW(sp::RobotCollision({missing}, 2, scene), sp::FileNotFound);
  EXPECT_THROW(sp::RobotCollision({shape(Kind::Box, Vector3d(0.1, 0, 0.1), 1)}, 2, scene), sp::InvalidArgument);
  EXPECT_THROW(sp::RobotCollision({shape(Kind::Sphere, Vector3d(0.1, 0, 0), 2)}, 2, scene), sp::InvalidArgument);
}

TEST(RobotCollision, BundledPumaShoulderThroughATable) {
  const sp::Robot puma = sp::Robot::from_urdf_file(std::string(SENSORPLAN_DATA_DIR) + "/robots/puma560.urdf",
                                                   "base_link", "camera_optical_frame");
  sp::KinematicsSolver solver(puma);
  std::vector<Eigen::Isometry3d> frames;
  // The paper scenario's home (data/scenarios/paper.toml).
  Eigen::VectorXd home(6);
  home << 0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0;
  solver.link_frames(home, frames);
  // The object far out of reach; the shoulder (a cylinder about z = 0.6718, 0.18 m long) crosses a
  // table top at 0.65 m but not one at 0.5 m, where only the base pedestal (0.58 m) reaches it.
  const sp::Mesh far = box_mesh(Vector3d(2, 0, 0), Vector3d(2.1, 0.1, 0.1));
  const sp::Features one({Vector3d(2, 0, 0.1)}, {Vector3d::UnitZ()});
  const sp::Scene high(far, one, sp::Environment(0.65, std::nullopt, {}));
  const sp::Scene low(far, one, sp::Environment(0.5, std::nullopt, {}));
  const auto contact = sp::RobotCollision(puma, high).first_contact(frames);
  ASSERT_TRUE(contact.has_value());
  EXPECT_EQ(contact->link_name, "link_1");
  EXPECT_EQ(contact->obstacle, "table");
  EXPECT_FALSE(sp::RobotCollision(puma, low).in_collision(frames));
  sp::RobotCollisionOptions strict;
  strict.table_contact_links = {};
  EXPECT_TRUE(sp::RobotCollision(puma, low, Eigen::Isometry3d::Identity(), strict).in_collision(frames));
}

namespace {
// Points on the surface of a box (full sides) or a cylinder ((radius, length, 0), along z), in its
// frame, on a grid of n cells a side (a cylinder: 4n around).
std::vector<Vector3d> surface_points(sp::CollisionShape::Kind kind, const Vector3d& size, int n) {
  std::vector<Vector3d> out;
  if (kind == sp::CollisionShape::Kind::Box) {
    const Vector3d h = 0.5 * size;
    for (int axis = 0; axis < 3; ++axis)
      for (const double side : {-1.0, 1.0})
        for (int i = 0; i <= n; ++i)
          for (int j = 0; j <= n; ++j) {
            Vector3d p;
            p[axis] = side * h[axis];
            p[(axis + 1) % 3] = h[(axis + 1) % 3] * (2.0 * i / n - 1.0);
            p[(axis + 2) % 3] = h[(axis + 2) % 3] * (2.0 * j / n - 1.0);
            out.push_back(p);
          }
    return out;
  }
  const double r = size.x(), l = 0.5 * size.y();
  for (int i = 0; i < 4 * n; ++i) {
    const double a = 2.0 * M_PI * i / (4 * n);
    for (int j = 0; j <= n; ++j) out.emplace_back(r * std::cos(a), r * std::sin(a), l * (2.0 * j / n - 1.0));
    for (int j = 0; j < n; ++j)
      for (const double z : {-l, l}) out.emplace_back(r * j / n * std::cos(a), r * j / n * std::sin(a), z);
  }
  return out;
}

Eigen::Isometry3d random_pose(std::mt19937_64& rng, double reach) {
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-reach, reach);
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::Quaterniond(g(rng), g(rng), g(rng), g(rng)).normalized().toRotationMatrix();
  t.translation() = Vector3d(u(rng), u(rng), u(rng));
  return t;
}

double least_distance(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b) {
  double best = 1e9;
  for (const auto& p : a)
    for (const auto& q : b) best = std::min(best, (p - q).squaredNorm());
  return std::sqrt(best);
}
}  // namespace

// The FCL-based clearances are lower bounds: never above the least distance between points on the
// two surfaces (an upper bound on the distance), and within the sampling's spacing of it. A cylinder
// and a box posed at random (GJK's case), between two links and against an obstacle box.
TEST(RobotCollision, ClearancesAreLowerBoundsOfTheDistance) {
  using Kind = sp::CollisionShape::Kind;
  const Vector3d cylinder(0.05, 0.3, 0), box(0.1, 0.2, 0.05), obstacle(0.15, 0.1, 0.25);
  std::mt19937_64 rng(17);
  const auto cylinder_points = surface_points(Kind::Cylinder, cylinder, 16);
  const auto box_points = surface_points(Kind::Box, box, 16);
  const auto obstacle_points = surface_points(Kind::Box, obstacle, 16);
  const sp::Mesh far = box_mesh(Vector3d(20, 0, 0), Vector3d(20.1, 0.1, 0.1));
  int close = 0, separated = 0;
  for (int k = 0; k < 60; ++k) {
    const Eigen::Isometry3d link1 = random_pose(rng, 0.25), block = random_pose(rng, 0.3);
    sp::Box b;
    b.center = block.translation();
    b.rotation = block.linear();
    b.size = obstacle;
    const sp::Scene scene(far, sp::Features({Vector3d(20, 0, 0.1)}, {Vector3d::UnitZ()}),
                          sp::Environment(std::nullopt, std::nullopt, {b}));
    const sp::RobotCollision collision({shape(Kind::Cylinder, cylinder, 0), shape(Kind::Box, box, 1)}, 2, scene);
    const std::vector<Eigen::Isometry3d> frames = {Eigen::Isometry3d::Identity(), link1};
    std::vector<Vector3d> moved, placed;
    for (const auto& p : box_points) moved.push_back(link1 * p);
    for (const auto& p : obstacle_points) placed.push_back(block * p);
    const double pair_up = least_distance(cylinder_points, moved), shape_up = least_distance(cylinder_points, placed);
    const bool pair_touch = collision.shapes_touch(0, 1, frames), shape_touch = collision.shape_collides(0, frames);
    // pair_support_bound from pair_bound's value and offset: the same value, bit for bit, as on its own
    Vector3d offset;
    const double cheap = collision.pair_bound(0, 1, frames, &offset);
    EXPECT_EQ(cheap, collision.pair_bound(0, 1, frames)) << "pose " << k;
    EXPECT_EQ(collision.pair_support_bound(0, 1, frames, cheap, offset), collision.pair_support_bound(0, 1, frames))
        << "pose " << k;
    for (const auto& [bound, up, touch] : {std::tuple{collision.pair_clearance(0, 1, frames), pair_up, pair_touch},
                                           std::tuple{collision.shape_clearance(0, frames), shape_up, shape_touch}}) {
      ASSERT_LE(bound, up + 1e-9) << "pose " << k;
      ASSERT_GE(bound, 0.0);
      ASSERT_LE(collision.pair_support_bound(0, 1, frames), pair_up + 1e-9) << "pose " << k;
      if (touch) {
        EXPECT_EQ(bound, 0.0) << "pose " << k;
        continue;
      }
      separated += 1;
      // Each surface's samples are within 10 mm of any of its points (half a cell's diagonal).
      close += bound > up - 0.02;
    }
  }
  EXPECT_GT(separated, 80);
  EXPECT_EQ(close, separated);
}
