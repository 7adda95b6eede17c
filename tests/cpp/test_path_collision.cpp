// Motion between views against brute force: an arm of spheres and a box obstacle, whose contact is
// known in closed form (a sphere touches a box when its centre is closer than its radius); every
// straight joint path is walked at 1e-4 of its length and compared with PathCollision. The motion
// bounds are checked by Monte Carlo: no shape moves more than bound * |dq|.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <random>
#include <string>

#include "arm_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/path_collision.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"
#include "sensorplan/self_collision.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using namespace scene_fixtures;

namespace {

std::string link(const std::string& name, double radius, const std::string& xyz) {
  return "<link name='" + name + "'><collision><origin xyz='" + xyz + "'/><geometry><sphere radius='" +
         std::to_string(radius) + "'/></geometry></collision></link>";
}
std::string joint(const std::string& name, const std::string& parent, const std::string& child, const std::string& xyz,
                  const std::string& axis) {
  return "<joint name='" + name + "' type='revolute'><parent link='" + parent + "'/><child link='" + child +
         "'/><origin xyz='" + xyz + "' rpy='0.1 0.2 0.3'/><axis xyz='" + axis +
         "'/><limit lower='-3.14' upper='3.14' effort='1' velocity='1'/></joint>";
}

// A 3-joint arm, spheres of radius 0.05 at the ends of its links, off the joint axes.
sp::Robot arm() {
  const std::string urdf =
      "<robot name='arm'><link name='l0'/>" + link("l1", 0.05, "0.1 0.05 0.3") + link("l2", 0.05, "0.4 0 0.02") +
      link("l3", 0.05, "0.3 0.02 -0.05") + joint("j1", "l0", "l1", "0 0 0.1", "0 0 1") +
      joint("j2", "l1", "l2", "0.1 0.05 0.3", "0 1 0") + joint("j3", "l2", "l3", "0.4 0 0.02", "0 1 0.3") + "</robot>";
  return sp::Robot::from_urdf_string(urdf, "l0", "l3");
}

double box_distance(const sp::Box& b, const Vector3d& p) {
  const Vector3d local = b.rotation.transpose() * (p - b.center);
  return (local.cwiseAbs() - 0.5 * b.size).cwiseMax(0.0).norm();
}

// Brute force: the deepest penetration of arm()'s three 0.05 m spheres into the box (radius - centre
// distance) at 10,001 points of the straight joint path qa -> qb.
double deepest_penetration(const sp::RobotCollision& collision, const sp::Box& box, sp::KinematicsSolver& solver,
                           const Eigen::VectorXd& qa, const Eigen::VectorXd& qb) {
  std::vector<Eigen::Isometry3d> frames;
  double depth = -1e9;
  for (int i = 0; i <= 10000; ++i) {
    solver.link_frames(qa + (i / 10000.0) * (qb - qa), frames);
    for (int s = 0; s < 3; ++s) {
      const Vector3d c = frames[collision.shape_link(s)] * collision.shape_sphere_center(s);
      depth = std::max(depth, 0.05 - box_distance(box, c));
    }
  }
  return depth;
}

}  // namespace

TEST(PathCollision, MotionBoundsHoldByMonteCarlo) {
  const sp::Robot robot = arm();
  const sp::Scene scene = far_scene();
  const sp::RobotCollision collision(robot, scene);
  const sp::PathCollision path(robot, collision);
  const Eigen::MatrixXd& W = path.motion_bounds();
  ASSERT_EQ(W.rows(), 3);
  ASSERT_EQ(W.cols(), 3);
  EXPECT_EQ(W(0, 1), 0.0);  // link 1's sphere does not move with joint 2
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(2);
  std::uniform_real_distribution<double> u(-3.0, 3.0), small(-1e-3, 1e-3);
  std::vector<Eigen::Isometry3d> fa, fb;
  for (int k = 0; k < 5000; ++k) {
    Eigen::VectorXd q(3), dq(3);
    q << u(rng), u(rng), u(rng);
    dq << small(rng), small(rng), small(rng);
    solver.link_frames(q, fa);
    solver.link_frames(q + dq, fb);
    for (int s = 0; s < 3; ++s) {
      const int l = collision.shape_link(s);
      // any point of the sphere: its centre and the point of the sphere in some direction
      for (const Vector3d& off : {Vector3d(0, 0, 0), Vector3d(0.05, 0, 0), Vector3d(0, -0.05, 0)}) {
        const Vector3d p = collision.shape_sphere_center(s) + off;
        const double moved = (fb[l] * p - fa[l] * p).norm();
        EXPECT_LE(moved, (W.row(s) * dq.cwiseAbs())(0) * (1 + 1e-3) + 1e-12);
      }
    }
  }
}

TEST(PathCollision, AgreesWithBruteForce) {
  const sp::Robot robot = arm();
  sp::Box box;
  box.center = Vector3d(0.35, 0.2, 0.35);
  box.size = Vector3d(0.05, 0.3, 0.4);
  const sp::Scene scene = far_scene(sp::Environment(std::nullopt, std::nullopt, {box}));
  const sp::RobotCollision collision(robot, scene);
  const sp::PathCollision path(robot, collision);
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Eigen::Isometry3d> frames;
  int colliding = 0, free = 0;
  long samples = 0, exact = 0;
  for (int k = 0; k < 400; ++k) {
    Eigen::VectorXd qa(3), qb(3);
    qa << u(rng), u(rng), u(rng);
    qb << u(rng), u(rng), u(rng);
    const double depth = deepest_penetration(collision, box, solver, qa, qb);
    if (depth > -1e-3 && depth < 0.01) continue;  // grazing: within the resolution, either answer is right
    sp::PathCheckCounts counts;
    const bool hit = path.collides(qa, qb, solver, frames, &counts);
    EXPECT_EQ(hit, depth > 0.0) << "leg " << k << " depth " << depth;
    (depth > 0.0 ? colliding : free) += 1;
    samples += counts.samples;
    exact += counts.exact_checks;
  }
  EXPECT_GT(colliding, 40);
  EXPECT_GT(free, 40);
  EXPECT_LT(exact, samples);  // the clearance bound spares exact checks
  EXPECT_THROW(sp::PathCollision(robot, collision, sp::PathCheckOptions{0.0}), sp::InvalidArgument);
}

// The ends of the legs are kept per thread for the next legs (their frames and bounds): legs checked
// one after another by path checks of two scenes (built in turn at the same address, one with the box
// above and one without anything near) and each leg both ways give each scene's own answer (brute
// force): nothing of one check's ends is taken for another's.
TEST(PathCollision, LegEndsKeptForTheNextLegsBelongToTheirCheck) {
  const sp::Robot robot = arm();
  sp::Box box;
  box.center = Vector3d(0.35, 0.2, 0.35);
  box.size = Vector3d(0.05, 0.3, 0.4);
  const sp::Scene boxed = far_scene(sp::Environment(std::nullopt, std::nullopt, {box})), clear = far_scene();
  const sp::RobotCollision with_box(robot, boxed), without(robot, clear);
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  std::vector<Eigen::Isometry3d> frames;
  std::optional<sp::PathCollision> path;
  int colliding = 0, free = 0;
  for (int k = 0; k < 150; ++k) {
    Eigen::VectorXd qa(3), qb(3);
    qa << u(rng), u(rng), u(rng);
    qb << u(rng), u(rng), u(rng);
    const double depth = deepest_penetration(with_box, box, solver, qa, qb);
    if (depth > -1e-3 && depth < 0.01) continue;  // grazing: within the resolution, either answer is right
    path.emplace(robot, without);
    EXPECT_FALSE(path->collides(qa, qb, solver, frames)) << "leg " << k;
    EXPECT_FALSE(path->collides(qb, qa, solver, frames)) << "leg " << k;
    path.emplace(robot, with_box);
    EXPECT_EQ(path->collides(qa, qb, solver, frames), depth > 0.0) << "leg " << k;
    EXPECT_EQ(path->collides(qb, qa, solver, frames), depth > 0.0) << "leg " << k << " backwards";
    path.emplace(robot, without);
    EXPECT_FALSE(path->collides(qa, qb, solver, frames)) << "leg " << k;
    (depth > 0.0 ? colliding : free) += 1;
  }
  EXPECT_GT(colliding, 20);
  EXPECT_GT(free, 20);
}

// Self pairs along a path: l0 and l2 of a planar arm of spheres touch when |cos(q2 / 2)| < 0.2 (their
// centres are |cos(q2 / 2)| m apart, radii 0.1 each); q2 is linear along a leg, so brute force over
// t is exact up to its step.
TEST(PathCollision, SelfPairsAgreeWithTheClosedForm) {
  auto sphere_link = [](const std::string& name, double r, const std::string& xyz) {
    return "<link name='" + name + "'><collision><origin xyz='" + xyz + "'/><geometry><sphere radius='" +
           std::to_string(r) + "'/></geometry></collision></link>";
  };
  auto planar = [](const std::string& name, const std::string& parent, const std::string& child,
                   const std::string& xyz) {
    return "<joint name='" + name + "' type='revolute'><parent link='" + parent + "'/><child link='" + child +
           "'/><origin xyz='" + xyz +
           "'/><axis xyz='0 0 1'/><limit lower='-3.141592653589793' upper='3.141592653589793' effort='1' "
           "velocity='1'/></joint>";
  };
  const std::string urdf = "<robot name='s'>" + sphere_link("l0", 0.1, "0 0 0") +
                           sphere_link("l1", 0.05, "0.25 0 0.3") + sphere_link("l2", 0.1, "0.5 0 0") +
                           planar("j1", "l0", "l1", "0 0 0") + planar("j2", "l1", "l2", "0.5 0 0") + "</robot>";
  const sp::Robot robot = sp::Robot::from_urdf_string(urdf, "l0", "l2");
  const sp::Scene scene = far_scene();
  sp::RobotCollision collision(robot, scene);
  collision.set_self_pairs({{0, 2}});
  const sp::PathCollision path(robot, collision);
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-3.1, 3.1);
  std::vector<Eigen::Isometry3d> frames;
  int colliding = 0, free = 0;
  for (int k = 0; k < 500; ++k) {
    Eigen::VectorXd qa(2), qb(2);
    qa << u(rng), u(rng);
    qb << u(rng), u(rng);
    double closest = 1e9;  // the least centre distance minus 0.2 along the leg
    for (int i = 0; i <= 20000; ++i) {
      const double q2 = qa[1] + (i / 20000.0) * (qb[1] - qa[1]);
      closest = std::min(closest, std::abs(std::cos(q2 / 2.0)) - 0.2);
    }
    if (closest > -0.01 && closest < 1e-3) continue;  // grazing, within the resolution
    const bool hit = path.collides(qa, qb, solver, frames);
    EXPECT_EQ(hit, closest < 0.0) << "leg " << k;
    (closest < 0.0 ? colliding : free) += 1;
  }
  EXPECT_GT(colliding, 30);
  EXPECT_GT(free, 30);
}

// The bound from a configuration (motion_bound) on the PUMA 560 with its self pairs, by Monte Carlo:
// from random configurations, joint steps and fractions tau of them, no point of a shape (sampled in
// its bounding sphere and capsule) moves (in the base frame; a pair's later shape relative to the earlier one's link,
// with the pair's joints turning) more than the item's bound over [0, tau]. A pair counts every joint between its links
// but, at most, the first (the PUMA's pedestal cylinder is along the waist axis) and the last (the later shape a
// cylinder along the axis of the joint that moves its link: SymmetricShapesDoNotMoveWithTheirJoint checks those). And
// the bound is tighter than the
// arm's worst case (motion_bounds) on most shapes, or it would not be worth computing.
TEST(PathCollision, ConfigurationMotionBoundHoldsOnThePuma) {
  const sp::Robot robot = puma560();
  const sp::Scene scene = far_scene();
  sp::RobotCollision collision(robot, scene);
  std::vector<std::pair<int, int>> pairs;  // every two shapes of links two or more joints apart
  for (int a = 0; a < collision.num_shapes(); ++a)
    for (int b = a + 1; b < collision.num_shapes(); ++b)
      if (collision.shape_link(b) - collision.shape_link(a) >= 2) pairs.emplace_back(a, b);
  collision.set_self_pairs(pairs);
  const sp::PathCollision path(robot, collision);
  const int n_shapes = collision.num_shapes();
  ASSERT_EQ(path.num_items(), n_shapes + static_cast<int>(pairs.size()));
  for (int item = 0; item < path.num_items(); ++item) {  // the joints (links k and k + 1: joint k)
    const bool is_shape = item < n_shapes;
    const int first = is_shape ? 0 : collision.shape_link(pairs[static_cast<std::size_t>(item - n_shapes)].first);
    const int last = collision.shape_link(is_shape ? item : pairs[static_cast<std::size_t>(item - n_shapes)].second);
    std::vector<int> all;
    for (int j = first; j < std::min(last, 6); ++j) all.push_back(j);
    const auto& used = path.item_joints(item);
    bool expected = used == all;
    if (!is_shape && !all.empty()) {  // the first or the last (or both) left out
      const std::vector<int> no_first(all.begin() + 1, all.end()), no_last(all.begin(), all.end() - 1);
      const std::vector<int> neither = all.size() > 1 ? std::vector<int>(all.begin() + 1, all.end() - 1) : no_first;
      expected = expected || used == no_first || used == no_last || used == neither;
    }
    EXPECT_TRUE(expected) << "item " << item;
  }
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> unit(0.0, 1.0), step(-1.0, 1.0);
  std::normal_distribution<double> normal;
  std::vector<Eigen::Isometry3d> f0, f;
  int checked = 0, tighter = 0;
  double closest = 0.0;  // the largest share of a bound a motion reached
  for (int trial = 0; trial < 300; ++trial) {
    Eigen::VectorXd q(6), dq(6);
    for (int j = 0; j < 6; ++j) {
      q[j] = robot.lower()[j] + (robot.upper()[j] - robot.lower()[j]) * unit(rng);
      dq[j] = step(rng);
    }
    const double tau = unit(rng);
    solver.link_frames(q, f0);
    for (int item = 0; item < path.num_items(); ++item) {
      const bool is_shape = item < n_shapes;
      const int shape = is_shape ? item : pairs[static_cast<std::size_t>(item - n_shapes)].second;
      const int link = collision.shape_link(shape);
      const int base = is_shape ? 0 : collision.shape_link(pairs[static_cast<std::size_t>(item - n_shapes)].first);
      Eigen::VectorXd turn = Eigen::VectorXd::Zero(6);  // the item's joints only
      for (int j : path.item_joints(item)) turn[j] = dq[j];
      const double bound = path.motion_bound(item, f0, turn, tau);
      EXPECT_EQ(bound, path.motion_bound(item, f0, dq, tau)) << "item " << item;  // the others do not count
      // Points that may belong to the shape: in both its bounding sphere and its capsule, on the
      // capsule's surface (its ends, and random points) where they are inside the sphere.
      const double radius = collision.shape_sphere_radius(shape), rho = collision.shape_capsule_radius(shape);
      const Vector3d& c = collision.shape_sphere_center(shape);
      const Vector3d &ea = collision.shape_capsule_a(shape), &eb = collision.shape_capsule_b(shape);
      std::vector<Vector3d> points{c, ea, eb};
      for (int i = 0; i < 40; ++i) {
        const Vector3d d = Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
        const Vector3d p = ea + unit(rng) * (eb - ea) + rho * d;
        if ((p - c).norm() <= radius) points.push_back(p);
      }
      double moved = 0.0;
      for (int i = 1; i <= 40; ++i) {
        solver.link_frames(q + (tau * i / 40.0) * turn, f);
        const Eigen::Isometry3d before = f0[base].inverse() * f0[link], after = f[base].inverse() * f[link];
        for (const auto& p : points) moved = std::max(moved, (after * p - before * p).norm());
      }
      ASSERT_LE(moved, bound + 1e-9) << "item " << item << ", trial " << trial;
      if (bound > 0.0) closest = std::max(closest, moved / bound);
      if (is_shape) tighter += bound < path.motion_bounds().row(shape).dot(dq.cwiseAbs()) * tau ? 1 : 0;
      ++checked;
    }
  }
  EXPECT_GT(checked, 3000);
  EXPECT_GT(closest, 0.5);  // the bound is not loose everywhere
  // and tighter than the worst case on most (measured: 65% of the moving shapes over random tau in [0, 1])
  EXPECT_GT(tighter, 0.5 * 300 * (n_shapes - 1));
}

// A pair's later shape that its joint set leaves out the last joint of (the one that moves its link) must
// not move with that joint, as a set: on the PUMA 560, for every such pair, points sampled on the
// shape's surface (a cylinder's: radius, then height within its length) at random configurations,
// with that joint turned to random values, still lie on the shape's surface as it was before the turn
// (in the link frame before it: at the cylinder's radius from its axis, within its length). And which
// shapes those are: the cylinders centred on and along their link's joint axis, a box off it never.
TEST(PathCollision, SymmetricShapesDoNotMoveWithTheirJoint) {
  const sp::Robot robot = puma560();
  const sp::Scene scene = far_scene();
  sp::RobotCollision collision(robot, scene);
  std::vector<std::pair<int, int>> pairs;  // every two shapes of links two or more joints apart
  for (int a = 0; a < collision.num_shapes(); ++a)
    for (int b = a + 1; b < collision.num_shapes(); ++b)
      if (collision.shape_link(b) - collision.shape_link(a) >= 2) pairs.emplace_back(a, b);
  collision.set_self_pairs(pairs);
  const sp::PathCollision path(robot, collision);
  const auto& shapes = robot.collision_shapes();
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<Eigen::Isometry3d> f0, f1;
  int dropped = 0, checked = 0;
  std::vector<int> symmetric;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const int b = pairs[p].second, link = collision.shape_link(b);
    const int joint = link - 1;  // the PUMA's joint k moves link k + 1 (no fixed joint before link 6)
    if (link > 6) continue;
    const auto& used = path.item_joints(collision.num_shapes() + static_cast<int>(p));
    if (std::find(used.begin(), used.end(), joint) != used.end()) continue;
    ++dropped;
    if (std::find(symmetric.begin(), symmetric.end(), b) == symmetric.end()) symmetric.push_back(b);
    const sp::CollisionShape& c = shapes[static_cast<std::size_t>(b)];
    ASSERT_EQ(c.kind, sp::CollisionShape::Kind::Cylinder) << "shape " << b;
    const double r = c.size.x(), half = 0.5 * c.size.y();
    for (int trial = 0; trial < 50; ++trial) {
      Eigen::VectorXd q(6);
      for (int j = 0; j < 6; ++j) q[j] = robot.lower()[j] + (robot.upper()[j] - robot.lower()[j]) * unit(rng);
      Eigen::VectorXd turned = q;
      turned[joint] = robot.lower()[joint] + (robot.upper()[joint] - robot.lower()[joint]) * unit(rng);
      solver.link_frames(q, f0);
      solver.link_frames(turned, f1);
      for (int i = 0; i < 20; ++i) {
        const double angle = 2.0 * M_PI * unit(rng), h = half * (2.0 * unit(rng) - 1.0);
        const Vector3d local = c.origin * Vector3d(r * std::cos(angle), r * std::sin(angle), h);
        // The point after the turn, in the shape's own frame before it.
        const Vector3d back = c.origin.inverse() * (f0[link].inverse() * (f1[link] * local));
        EXPECT_NEAR(std::hypot(back.x(), back.y()), r, 1e-9) << "shape " << b;
        EXPECT_LE(std::abs(back.z()), half + 1e-9) << "shape " << b;
        ++checked;
      }
    }
  }
  // The PUMA's cylinders on their joints' axes: link_2's first (its shoulder), link_3's two, link_4's
  // two, link_5's and link_6's (link_1's is never a later shape of a pair two joints apart).
  std::sort(symmetric.begin(), symmetric.end());
  EXPECT_EQ(symmetric, (std::vector<int>{2, 4, 5, 7, 8, 9, 10}));
  EXPECT_GT(dropped, 10);
  EXPECT_GT(checked, 10000);
}

// Which shapes are symmetric about a joint is read from the robot's shapes only where the collision
// geometry was built from them: a geometry of as many shapes as the PUMA's, each cylinder moved 1 cm
// off its axis, leaves no joint out of any pair's bounds (each pair's joints are every joint between
// its links but, at most, the first: the pedestal's, which is not moved), where the PUMA's own
// geometry leaves some out.
TEST(PathCollision, SymmetryReadOnlyFromTheShapesTheGeometryWasBuiltFrom) {
  const sp::Robot robot = puma560();
  const sp::Scene scene = far_scene();
  std::vector<sp::CollisionShape> moved = robot.collision_shapes();
  for (std::size_t s = 1; s < moved.size(); ++s)  // (shape 0, the pedestal, kept)
    if (moved[s].kind == sp::CollisionShape::Kind::Cylinder) moved[s].origin.translation().x() += 0.01;
  sp::RobotCollision own(robot, scene), other(moved, static_cast<int>(robot.link_names().size()), scene);
  std::vector<std::pair<int, int>> pairs;  // every two shapes of links two or more joints apart
  for (int a = 0; a < own.num_shapes(); ++a)
    for (int b = a + 1; b < own.num_shapes(); ++b)
      if (own.shape_link(b) - own.shape_link(a) >= 2) pairs.emplace_back(a, b);
  own.set_self_pairs(pairs);
  other.set_self_pairs(pairs);
  sp::PathCheckOptions options;
  options.pair_maps = false;
  const sp::PathCollision own_path(robot, own, options), other_path(robot, other, options);
  int left_out_own = 0, left_out_other = 0;
  for (std::size_t p = 0; p < pairs.size(); ++p) {
    const int first = own.shape_link(pairs[p].first), last = std::min(own.shape_link(pairs[p].second), 6);
    const int item = own.num_shapes() + static_cast<int>(p);
    std::vector<int> all;
    for (int j = first; j < last; ++j) all.push_back(j);
    const auto& o = own_path.item_joints(item);
    const auto& m = other_path.item_joints(item);
    left_out_own += static_cast<int>(all.size() - o.size());
    left_out_other += static_cast<int>(all.size() - m.size());
    const std::vector<int> no_first = all.empty() ? all : std::vector<int>(all.begin() + 1, all.end());
    EXPECT_TRUE(m == all || (pairs[p].first == 0 && m == no_first)) << "pair " << p;
  }
  EXPECT_GT(left_out_own, left_out_other + 5);
  for (int s = 0; s < own.num_shapes(); ++s) {
    const auto& c = robot.collision_shapes()[static_cast<std::size_t>(s)];
    EXPECT_TRUE(own.built_from(s, c)) << "shape " << s;
    EXPECT_EQ(other.built_from(s, c), s == 0 || c.kind != sp::CollisionShape::Kind::Cylinder) << "shape " << s;
  }
}

// The PUMA 560 with its self pairs (the sampled matrix) and the table, the pairs apart (free maps
// wholly marked) skipped on legs and at views: legs between random configurations within the limits
// give in_collision's answer at every grid point t_k = k / n (brute force, every pair and shape
// tested exactly at each), n from the motion bounds as collides takes it; and in_collision(frames, q)
// agrees with in_collision(frames) at random configurations, within the limits (where it skips the
// pairs apart) and outside them (where it does not).
TEST(PathCollision, PumaLegsAndViewsWithThePairsApartAgreeWithBruteForce) {
  const sp::Robot robot = puma560();
  sp::Box table;
  table.center = Vector3d(0.6, 0.0, 0.325);
  table.size = Vector3d(1.0, 1.2, 0.05);
  const sp::Scene scene = far_scene(sp::Environment(std::nullopt, table, {}));
  sp::RobotCollision collision(robot, scene);
  collision.set_self_pairs(sp::self_collision_shape_pairs(collision, sp::self_collision_matrix(robot, collision)));
  const sp::PathCollision path(robot, collision);
  int apart = 0;
  for (const char a : path.pairs_apart()) apart += a;
  ASSERT_GT(apart, 3);  // measured: 8 of the 19 shape pairs
  collision.set_pairs_apart(path.pairs_apart(), robot.lower(), robot.upper());
  sp::KinematicsSolver solver(robot);
  std::mt19937_64 rng(8);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const auto random_q = [&] {
    Eigen::VectorXd q(6);
    for (int j = 0; j < 6; ++j) q[j] = robot.lower()[j] + (robot.upper()[j] - robot.lower()[j]) * unit(rng);
    return q;
  };
  std::vector<Eigen::Isometry3d> frames;
  int colliding = 0, free = 0;
  for (int leg = 0; leg < 120; ++leg) {
    const Eigen::VectorXd qa = random_q();
    // Short and long legs: towards another random configuration, a fraction of the way.
    const Eigen::VectorXd qb = qa + (leg % 3 == 0 ? 1.0 : 0.2) * (random_q() - qa);
    const Eigen::VectorXd dq = qb - qa;
    const double travel = (path.motion_bounds() * dq.cwiseAbs()).maxCoeff();
    const long n = std::max(1L, static_cast<long>(std::ceil(travel / path.options().resolution)));
    bool brute = false;
    for (long k = 0; k <= n && !brute; ++k) {
      solver.link_frames(qa + (static_cast<double>(k) / static_cast<double>(n)) * dq, frames);
      for (int s = 0; s < collision.num_shapes() && !brute; ++s) brute = collision.shape_collides(s, frames);
      for (const auto& [a, b] : collision.self_pairs()) brute = brute || collision.shapes_touch(a, b, frames);
    }
    EXPECT_EQ(path.collides(qa, qb, solver, frames), brute) << "leg " << leg;
    (brute ? colliding : free) += 1;
  }
  EXPECT_GT(colliding, 10);
  EXPECT_GT(free, 10);
  int self_hits = 0;
  for (int trial = 0; trial < 4000; ++trial) {
    Eigen::VectorXd q = random_q();
    if (trial % 4 == 0) q[2] = robot.upper()[2] + 0.3 * unit(rng);  // outside the limits: nothing skipped
    solver.link_frames(q, frames);
    const bool full = collision.in_collision(frames);
    EXPECT_EQ(collision.in_collision(frames, q), full) << "trial " << trial;
    bool touch = false;
    for (const auto& [a, b] : collision.self_pairs()) touch = touch || collision.shapes_touch(a, b, frames);
    self_hits += touch;
  }
  EXPECT_GT(self_hits, 50);  // the check has self-collisions to find
}
