// The support-function bound is a lower bound on the distance between two primitives: against FCL's
// distance (GJK, libccd) and against the least distance between points sampled on the two surfaces
// (an upper bound on the true distance, computed independently of both), on many random pairs of
// spheres, boxes and cylinders, touching or not; exact in the cases it must be (two spheres, two
// boxes face to face); and tight enough to be worth it (within a few mm of FCL's distance on most
// pairs). Then RobotCollision::pair_support_bound on every pair of the PUMA 560's shapes and of the
// real UR5's collision meshes (example-robot-data) at random configurations, against FCL's distance
// between the shapes themselves (the meshes, not their proxies).
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "scene_fixtures.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/mesh.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"
#include "sensorplan/scene.hpp"
#include "sensorplan/support_bound.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;

namespace {

using Geometry = std::shared_ptr<fcl::CollisionGeometry<double>>;

double fcl_distance(const Geometry& a, const Eigen::Isometry3d& ta, const Geometry& b, const Eigen::Isometry3d& tb) {
  fcl::DistanceRequestd request;
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::DistanceResultd result;
  return std::max(0.0, fcl::distance(a.get(), ta, b.get(), tb, request, result));
}

bool fcl_collide(const Geometry& a, const Eigen::Isometry3d& ta, const Geometry& b, const Eigen::Isometry3d& tb) {
  fcl::CollisionRequestd request(1, false);
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::CollisionResultd result;
  return fcl::collide(a.get(), ta, b.get(), tb, request, result) > 0;
}

struct Primitive {
  sp::SupportShape shape;
  Geometry geometry;
};

Primitive random_primitive(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> size(0.01, 0.3);
  Primitive p;
  switch (rng() % 3) {
    case 0:
      p.shape.half = Vector3d(size(rng), 0, 0);
      p.geometry = std::make_shared<fcl::Sphered>(p.shape.half.x());
      break;
    case 1:
      p.shape.kind = sp::SupportShape::Kind::Box;
      p.shape.half = Vector3d(size(rng), size(rng), size(rng));
      p.geometry = std::make_shared<fcl::Boxd>(2.0 * p.shape.half);
      break;
    default:
      p.shape.kind = sp::SupportShape::Kind::Cylinder;
      p.shape.half = Vector3d(size(rng), size(rng), 0);
      p.geometry = std::make_shared<fcl::Cylinderd>(p.shape.half.x(), 2.0 * p.shape.half.y());
  }
  return p;
}

Eigen::Isometry3d random_pose(std::mt19937_64& rng, double spread) {
  std::uniform_real_distribution<double> u(-spread, spread);
  std::normal_distribution<double> n;
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = Vector3d(u(rng), u(rng), u(rng));
  t.linear() = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  return t;
}

// Points on the surface of a primitive (its own parametrisation, in the world), m per unit of area
// roughly: the least distance between two such sets is an upper bound on the shapes' distance.
std::vector<Vector3d> surface_points(const sp::SupportShape& s, const Eigen::Isometry3d& pose, int m) {
  std::vector<Vector3d> out;
  const Vector3d& h = s.half;
  switch (s.kind) {
    case sp::SupportShape::Kind::Sphere:
      for (int i = 0; i <= m; ++i)
        for (int j = 0; j < 2 * m; ++j) {
          const double th = M_PI * i / m, ph = M_PI * j / m;
          out.push_back(pose * Vector3d(h.x() * std::sin(th) * std::cos(ph), h.x() * std::sin(th) * std::sin(ph),
                                        h.x() * std::cos(th)));
        }
      break;
    case sp::SupportShape::Kind::Box:
      for (int f = 0; f < 3; ++f)
        for (const double side : {-1.0, 1.0})
          for (int i = 0; i <= m; ++i)
            for (int j = 0; j <= m; ++j) {
              Vector3d p;
              p[f] = side * h[f];
              p[(f + 1) % 3] = h[(f + 1) % 3] * (2.0 * i / m - 1.0);
              p[(f + 2) % 3] = h[(f + 2) % 3] * (2.0 * j / m - 1.0);
              out.push_back(pose * p);
            }
      break;
    case sp::SupportShape::Kind::Cylinder:
      for (int i = 0; i <= m; ++i)
        for (int j = 0; j < 2 * m; ++j) {
          const double ph = M_PI * j / m, z = h.y() * (2.0 * i / m - 1.0);
          out.push_back(pose * Vector3d(h.x() * std::cos(ph), h.x() * std::sin(ph), z));
          const double r = h.x() * i / m;  // the caps
          out.push_back(pose * Vector3d(r * std::cos(ph), r * std::sin(ph), h.y()));
          out.push_back(pose * Vector3d(r * std::cos(ph), r * std::sin(ph), -h.y()));
        }
      break;
  }
  return out;
}

double sampled_upper_bound(const std::vector<Vector3d>& a, const std::vector<Vector3d>& b) {
  double best = INFINITY;
  for (const auto& x : a)
    for (const auto& y : b) best = std::min(best, (x - y).squaredNorm());
  return std::sqrt(best);
}

sp::PosedSupport posed(const sp::SupportShape& s, const Eigen::Isometry3d& pose) {
  return {&s, pose.translation(), pose.linear()};
}

}  // namespace

TEST(SupportBound, NeverAboveTheDistanceOfRandomPrimitives) {
  std::mt19937_64 rng(7);
  int separated = 0, touching = 0, within_5mm = 0;
  double worst_gap = 0.0;
  for (int k = 0; k < 20000; ++k) {
    const Primitive a = random_primitive(rng), b = random_primitive(rng);
    const Eigen::Isometry3d ta = random_pose(rng, 0.4), tb = random_pose(rng, 0.4);
    const double bound = sp::support_distance_bound(posed(a.shape, ta), posed(b.shape, tb));
    if (fcl_collide(a.geometry, ta, b.geometry, tb)) {
      ++touching;
      ASSERT_LE(bound, 1e-9) << "pair " << k << " touches";
      continue;
    }
    const double d = fcl_distance(a.geometry, ta, b.geometry, tb);
    ASSERT_LE(bound, d + 1e-7) << "pair " << k << ": bound " << bound << " above FCL's distance " << d;
    ++separated;
    within_5mm += bound > d - 0.005;
    worst_gap = std::max(worst_gap, d - bound);
    if (k % 50 == 0) {  // the independent upper bound (dear: 1000 x 1000 points)
      const double up = sampled_upper_bound(surface_points(a.shape, ta, 20), surface_points(b.shape, tb, 20));
      ASSERT_LE(bound, up + 1e-12) << "pair " << k << ": bound " << bound << " above sampled points " << up;
    }
  }
  EXPECT_GT(touching, 1000);
  EXPECT_GT(separated, 5000);
  // Tight enough to spare FCL most of the time: within 5 mm of the distance on most pairs (measured:
  // 78% of these, shapes up to 0.6 m across at random angles; 99% of the PUMA's pairs below).
  EXPECT_GT(within_5mm, 0.7 * separated) << "worst gap " << worst_gap;
}

TEST(SupportBound, ExactForSpheresAndBoxesFaceToFace) {
  sp::SupportShape sphere_a, sphere_b, box_a, box_b;
  sphere_a.half = Vector3d(0.1, 0, 0);
  sphere_b.half = Vector3d(0.05, 0, 0);
  Eigen::Isometry3d ta = Eigen::Isometry3d::Identity(), tb = Eigen::Isometry3d::Identity();
  tb.translation() = Vector3d(0.3, 0.2, -0.1);
  EXPECT_NEAR(sp::support_distance_bound(posed(sphere_a, ta), posed(sphere_b, tb)),
              Vector3d(0.3, 0.2, -0.1).norm() - 0.15, 1e-12);
  box_a.kind = box_b.kind = sp::SupportShape::Kind::Box;
  box_a.half = Vector3d(0.2, 0.1, 0.05);
  box_b.half = Vector3d(0.05, 0.05, 0.05);
  // b beside a's +y face, overlapping it in x and z, turned about y (its face towards a stays flat).
  tb = Eigen::Isometry3d(Eigen::AngleAxisd(0.7, Vector3d::UnitY()));
  tb.translation() = Vector3d(0.1, 0.1 + 0.03 + 0.05, 0.0);
  EXPECT_NEAR(sp::support_distance_bound(posed(box_a, ta), posed(box_b, tb)), 0.03, 1e-12);
}

namespace {

const std::string kData = SENSORPLAN_DATA_DIR;
const std::string kErd = kData + "/../../../tests/data/example-robot-data/robots";

// Every pair of shapes on different links, at random configurations: the bound against FCL's
// distance between the shapes themselves.
// The least distance between the vertices of two meshes: an upper bound on their distance.
double vertex_distance(const sp::CollisionShape& a, const Eigen::Isometry3d& ta, const sp::CollisionShape& b,
                       const Eigen::Isometry3d& tb) {
  std::vector<Vector3d> va, vb;
  const sp::Mesh ma = sp::Mesh::load(a.mesh_path, a.size), mb = sp::Mesh::load(b.mesh_path, b.size);
  for (const auto& v : ma.vertices()) va.push_back(ta * v);
  for (const auto& v : mb.vertices()) vb.push_back(tb * v);
  return sampled_upper_bound(va, vb);
}

void check_robot(const sp::Robot& robot, int configurations, bool meshes, int* pairs_checked, int* separated,
                 int* fcl_spared) {
  const sp::Scene scene(scene_fixtures::box_mesh(Vector3d(5, 5, 5), Vector3d(5.01, 5.01, 5.01)),
                        sp::Features({Vector3d(5, 5, 5.01)}, {Vector3d::UnitZ()}));
  const sp::RobotCollision collision(robot, scene);
  std::vector<Geometry> geometry;
  for (const auto& s : robot.collision_shapes()) {
    switch (s.kind) {
      case sp::CollisionShape::Kind::Box:
        geometry.push_back(std::make_shared<fcl::Boxd>(s.size));
        break;
      case sp::CollisionShape::Kind::Cylinder:
        geometry.push_back(std::make_shared<fcl::Cylinderd>(s.size.x(), s.size.y()));
        break;
      case sp::CollisionShape::Kind::Sphere:
        geometry.push_back(std::make_shared<fcl::Sphered>(s.size.x()));
        break;
      case sp::CollisionShape::Kind::Mesh:
        geometry.push_back(std::const_pointer_cast<fcl::CollisionGeometry<double>>(
            sp::Mesh::load(s.mesh_path, s.size).collision_geometry()));
        break;
    }
  }
  sp::KinematicsSolver solver(robot);
  std::vector<Eigen::Isometry3d> frames;
  std::mt19937_64 rng(11);
  const auto& shapes = robot.collision_shapes();
  for (int c = 0; c < configurations; ++c) {
    Eigen::VectorXd q(robot.dof());
    for (int j = 0; j < robot.dof(); ++j)
      q[j] = std::uniform_real_distribution<double>(robot.lower()[j], robot.upper()[j])(rng);
    solver.link_frames(q, frames);
    for (int a = 0; a < collision.num_shapes(); ++a)
      for (int b = a + 1; b < collision.num_shapes(); ++b) {
        if (shapes[a].link == shapes[b].link) continue;
        const Eigen::Isometry3d ta = frames[shapes[a].link] * shapes[a].origin;
        const Eigen::Isometry3d tb = frames[shapes[b].link] * shapes[b].origin;
        const double bound = collision.pair_support_bound(a, b, frames);
        ASSERT_GE(bound, collision.pair_bound(a, b, frames));
        ++*pairs_checked;
        if (fcl_collide(geometry[a], ta, geometry[b], tb)) {
          ASSERT_LE(bound, 1e-9) << "shapes " << a << ", " << b << " touch at configuration " << c;
          continue;
        }
        ++*separated;
        if (meshes) {  // (FCL has no distance between two meshes): their vertices' least distance
          const double up = vertex_distance(shapes[a], ta, shapes[b], tb);
          ASSERT_LE(bound, up + 1e-12) << "shapes " << a << ", " << b << " at configuration " << c << ": bound "
                                       << bound << ", vertices " << up << ", pair_bound "
                                       << collision.pair_bound(a, b, frames) << ", proxies "
                                       << collision.pair_clearance(a, b, frames);
          continue;
        }
        const double d = fcl_distance(geometry[a], ta, geometry[b], tb);
        ASSERT_LE(bound, d + 1e-7) << "shapes " << a << ", " << b << " at configuration " << c << ": bound " << bound
                                   << ", distance " << d;
        *fcl_spared += bound > collision.pair_clearance(a, b, frames) - 0.005;
      }
  }
}

}  // namespace

TEST(SupportBound, RobotPairsAtRandomConfigurations) {
  int pairs = 0, separated = 0, spared = 0;
  check_robot(sp::Robot::from_urdf_file(kData + "/robots/puma560.urdf", "base_link", "camera_optical_frame"), 2000,
              false, &pairs, &separated, &spared);
  EXPECT_GT(separated, 50000);
  // Within 5 mm of FCL's distance between the same convex proxies on most pairs.
  EXPECT_GT(spared, 0.95 * separated);
}

TEST(SupportBound, RealUr5MeshesAtRandomConfigurations) {
  int pairs = 0, separated = 0, spared = 0;
  check_robot(sp::Robot::from_urdf_file(kErd + "/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"), 20, true,
              &pairs, &separated, &spared);
  EXPECT_GT(separated, 200);
}
