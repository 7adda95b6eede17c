// The batch line of sight (cpp/src/detail/sight_tree.hpp, Mesh::occluded_from) against the
// reference, one walk down FCL's tree per segment (Mesh::occluded): the same answer for every
// segment, grazing ones included (along faces, through edges and vertices, at the margin's distance
// from the surface, parallel to the axes), and with Scene::clear_features against one test per
// feature on the paper's scene.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "scene_fixtures.hpp"
#include "sensorplan/camera.hpp"
#include "sensorplan/scene.hpp"

namespace {

using namespace scene_fixtures;

struct Tally {
  long segments = 0, blocked = 0, differing = 0;
  long margin_blocked = 0;  // blocked by the reference with no exact crossing: decided by the margin
};

// Every target from one origin, in one batch, against the reference; the brute force says which
// answers only the margin decided.
void compare(const sp::Mesh& mesh, const Vector3d& origin, const std::vector<Vector3d>& targets, Tally& tally) {
  std::vector<std::uint8_t> batch(targets.size(), 7);
  mesh.occluded_from(origin, targets.data(), targets.size(), kEndEpsilon, batch.data());
  const BruteForce brute{mesh};
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const bool reference = mesh.occluded(origin, targets[k], kEndEpsilon);
    ASSERT_LE(batch[k], 1);
    tally.differing += (batch[k] != 0) != reference;
    EXPECT_EQ(batch[k] != 0, reference) << "origin (" << origin.transpose() << ") target (" << targets[k].transpose()
                                        << ")";
    tally.blocked += reference;
    if (reference && (targets[k] - origin).norm() > kEndEpsilon && !brute.crosses(origin, targets[k]))
      ++tally.margin_blocked;
    ++tally.segments;
  }
}

// Points on the surface where sight lines graze: vertices, edge midpoints, and points of faces, each
// also pushed off the surface along its face's normal by about the margin (1e-6 m), both ways.
std::vector<Vector3d> grazing_points(const sp::Mesh& mesh, std::mt19937_64& rng, int count) {
  std::uniform_int_distribution<int> face(0, mesh.num_triangles() - 1);
  std::uniform_int_distribution<int> kind(0, 2);
  const double offsets[] = {0.0, 5e-7, -5e-7, 1e-6, -1e-6, 2e-6, -2e-6, 1e-5};
  std::uniform_int_distribution<int> offset(0, 7);
  std::vector<Vector3d> points;
  const auto& v = mesh.vertices();
  for (int i = 0; i < count; ++i) {
    const int f = face(rng);
    const Vector3i& t = mesh.faces()[static_cast<std::size_t>(f)];
    const int which = kind(rng);
    const Vector3d p = which == 0   ? v[t[i % 3]]
                       : which == 1 ? Vector3d(0.5 * (v[t[i % 3]] + v[t[(i + 1) % 3]]))
                                    : random_surface_point(mesh, rng);
    points.push_back(p + offsets[offset(rng)] * mesh.face_normal(f));
  }
  return points;
}

// Origins in the plane of a face (off it by 0 to 2 margins) with targets in the same plane: sight
// lines along the face, parallel to an axis when the face is axis-aligned.
void along_faces(const sp::Mesh& mesh, std::mt19937_64& rng, Tally& tally) {
  std::uniform_int_distribution<int> face(0, mesh.num_triangles() - 1);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double offsets[] = {0.0, 5e-7, 1e-6, 1.5e-6, 2e-6, -1e-6};
  const double size = mesh.bounds().sizes().norm();
  for (int o = 0; o < 60; ++o) {
    const int f = face(rng);
    const Vector3i& t = mesh.faces()[static_cast<std::size_t>(f)];
    const Vector3d n = mesh.face_normal(f), a = mesh.vertices()[t[0]];
    const Vector3d e1 = (mesh.vertices()[t[1]] - a).normalized(), e2 = n.cross(e1);
    const double lift = offsets[o % 6];
    const Vector3d origin = a + lift * n + size * (u(rng) * e1 + u(rng) * e2);
    std::vector<Vector3d> targets;
    for (int k = 0; k < 80; ++k) targets.push_back(a + lift * n + size * (u(rng) * e1 + u(rng) * e2));
    compare(mesh, origin, targets, tally);
  }
}

void check_against_reference(const sp::Mesh& mesh, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Eigen::AlignedBox3d box = mesh.bounds();
  const Vector3d centre = box.center(), half = 0.75 * box.sizes();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Tally tally;
  // Origins around the mesh, on a sphere about it (the viewing sphere's case), and far away (the
  // reference's walk alone decides those).
  for (int o = 0; o < 120; ++o) {
    const Vector3d direction = Vector3d(u(rng), u(rng), u(rng)).normalized();
    const Vector3d origin = o % 3 == 0   ? Vector3d(centre + half.cwiseProduct(Vector3d(u(rng), u(rng), u(rng))))
                            : o % 3 == 1 ? Vector3d(centre + 3.0 * box.sizes().norm() * direction)
                                         : Vector3d(centre + 1e4 * direction);
    std::vector<Vector3d> targets = grazing_points(mesh, rng, 150);
    for (int k = 0; k < 50; ++k) targets.push_back(random_surface_point(mesh, rng));
    compare(mesh, origin, targets, tally);
  }
  // Origins at the mesh's own grazing points (sight lines leaving the surface along it).
  for (const Vector3d& origin : grazing_points(mesh, rng, 40))
    compare(mesh, origin, grazing_points(mesh, rng, 60), tally);
  along_faces(mesh, rng, tally);
  EXPECT_EQ(tally.differing, 0);
  // The comparison means something: both answers are common, and some were the margin's to decide.
  EXPECT_GT(tally.blocked, tally.segments / 10);
  EXPECT_LT(tally.blocked, tally.segments - tally.segments / 10);
  EXPECT_GT(tally.margin_blocked, 10);
}

// Scene::clear_features from eye against one test per feature (facing within cos_max, then
// Scene::occluded); counts the facing and the clear features.
void expect_clear_features(const sp::Scene& scene, const Vector3d& eye, double cos_max, long& clear, long& facing) {
  std::vector<int> indices;
  std::vector<double> cosines;
  scene.clear_features(eye, indices, cosines);
  std::vector<int> expected;
  for (int k = 0; k < scene.features().size(); ++k) {
    const Vector3d& p = scene.features().points[static_cast<std::size_t>(k)];
    const Vector3d& n = scene.features().normals[static_cast<std::size_t>(k)];
    if ((eye - p).normalized().dot(n) < cos_max) continue;
    ++facing;
    if (!scene.occluded(eye, p)) expected.push_back(k);
  }
  ASSERT_EQ(indices, expected) << "eye " << eye.transpose();
  clear += static_cast<long>(indices.size());
}

TEST(SightTree, MatchesTheReferenceWalkOnTheBracketIncludingGrazingSegments) {
  check_against_reference(sp::Mesh::load(kBracket), 31);
}

TEST(SightTree, MatchesTheReferenceWalkOnTheBracketTurnedOffTheAxes) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = (Eigen::AngleAxisd(0.3, Vector3d::UnitZ()) * Eigen::AngleAxisd(0.2, Vector3d::UnitX())).matrix();
  pose.translation() = Vector3d(0.6, -0.1, 0.35);
  check_against_reference(sp::Mesh::load(kBracket).transformed(pose), 32);
}

TEST(SightTree, MatchesTheReferenceWalkOnASphereAndABox) {
  check_against_reference(sphere_mesh(0.1, 4), 33);
  check_against_reference(box_mesh(Vector3d(0, 0, 0), Vector3d(1, 2, 0.5)), 34);
}

// A mesh of one triangle: the box tree is a single leaf, decided by the reference's tests alone.
TEST(SightTree, MatchesTheReferenceWalkOnASingleTriangle) {
  const sp::Mesh triangle({Vector3d(0, 0, 0), Vector3d(1, 0, 0), Vector3d(0, 1, 0)}, {Vector3i(0, 1, 2)});
  std::mt19937_64 rng(36);
  std::uniform_real_distribution<double> u(-1.0, 2.0);
  Tally tally;
  for (int o = 0; o < 50; ++o) {
    const Vector3d origin(u(rng), u(rng), o % 5 == 0 ? 0.0 : u(rng));
    std::vector<Vector3d> targets;
    for (int k = 0; k < 100; ++k) targets.push_back(Vector3d(u(rng), u(rng), k % 3 == 0 ? -origin.z() : u(rng)));
    compare(triangle, origin, targets, tally);
  }
  EXPECT_EQ(tally.differing, 0);
  EXPECT_GT(tally.blocked, tally.segments / 20);
}

// The paper's scene with 1,000 features sampled on the bracket: the features Scene::clear_features
// finds clear from positions of the viewing sphere are exactly those facing the eye within
// max_incidence whose lines of sight neither the table nor the object blocks, one test each.
TEST(SightTree, ClearFeaturesMatchOneTestPerFeatureOnThePaperScene) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(M_PI, Vector3d::UnitZ()).toRotationMatrix();
  pose.translation() = Vector3d(0.6, 0.0, 0.35);
  const sp::Mesh mesh = sp::Mesh::load(kBracket).transformed(pose);
  sp::Box table;
  table.center = Vector3d(0.6, 0.0, 0.325);
  table.size = Vector3d(1.0, 1.2, 0.05);
  const sp::Scene scene(mesh, sp::Features::sample(mesh, 1000, 0.003, 1), sp::Environment(std::nullopt, table, {}));
  const double cos_max = std::cos(scene.options().max_incidence * M_PI / 180.0);
  std::mt19937_64 rng(35);
  std::uniform_real_distribution<double> azimuth(-180.0, 180.0), elevation(0.0, 90.0);
  long clear = 0, facing = 0;
  for (int i = 0; i < 60; ++i) {
    const Vector3d eye = sp::viewing_sphere_point(azimuth(rng), elevation(rng), mesh.bounds().center(), 0.45);
    expect_clear_features(scene, eye, cos_max, clear, facing);
    if (::testing::Test::HasFatalFailure()) return;
  }
  EXPECT_GT(clear, facing / 4);
  EXPECT_LT(clear, facing);  // some facing features are hidden by the object or the table
}

// The batch goes down the box tree in packets of 32 segments: batches of every size up to three
// packets (full, partial and single packets) and orders mixing near and far targets give the
// reference's answers.
TEST(SightTree, BatchesOfEverySizeMatchTheReference) {
  const sp::Mesh mesh = sp::Mesh::load(kBracket);
  std::mt19937_64 rng(37);
  const Vector3d centre = mesh.bounds().center();
  const double size = mesh.bounds().sizes().norm();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Tally tally;
  for (int o = 0; o < 12; ++o) {
    const Vector3d origin = centre + (o % 2 ? 0.4 : 2.0) * size * Vector3d(u(rng), u(rng), u(rng)).normalized();
    for (int count = 1; count <= 97; ++count) {
      std::vector<Vector3d> targets;
      for (int k = 0; k < count; ++k)
        targets.push_back(k % 7 == 3 ? Vector3d(centre + 1e3 * Vector3d(u(rng), u(rng), u(rng)))  // out of reach
                                     : random_surface_point(mesh, rng));
      compare(mesh, origin, targets, tally);
    }
  }
  EXPECT_EQ(tally.differing, 0);
  EXPECT_GT(tally.blocked, tally.segments / 10);
  EXPECT_LT(tally.blocked, tally.segments - tally.segments / 10);
}

// clear_features settles the lines of sight that pass above every environment box without the
// environment's test: against one test per feature with the table, boxes beside and over the part,
// features a hair below and above the table's top (within and beyond the test's slack), eyes below
// the top, and the environments where it must not (a table plane, a turned box).
TEST(SightTree, ClearFeaturesMatchOneTestPerFeatureAmongBoxes) {
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.translation() = Vector3d(0.6, 0.0, 0.35);
  const sp::Mesh mesh = sp::Mesh::load(kBracket).transformed(pose);
  sp::Features sampled = sp::Features::sample(mesh, 300, 0.004, 2);
  std::vector<Vector3d> points = sampled.points, normals = sampled.normals;
  const double top = 0.35;
  for (double lift : {-1e-3, -1e-6, -1e-9, 0.0, 1e-12, 1e-10, 5e-10, 1e-9, 2e-9, 5e-9, 1e-8, 1e-6, 1.5e-6, 1e-3}) {
    for (const Vector3d& xy : {Vector3d(0.45, 0.1, 0.0), Vector3d(0.75, -0.12, 0.0), Vector3d(0.6, 0.2, 0.0)}) {
      points.push_back(Vector3d(xy.x(), xy.y(), top + lift));
      normals.push_back(Vector3d(0.1, -0.2, 1.0).normalized());
    }
  }
  const sp::Features features(points, normals);
  sp::Box table;
  table.center = Vector3d(0.6, 0.0, 0.325);
  table.size = Vector3d(1.0, 1.2, 0.05);
  sp::Box beside, over, turned;
  beside.center = Vector3d(0.6, 0.35, 0.45);
  beside.size = Vector3d(0.3, 0.05, 0.2);
  over.center = Vector3d(0.75, 0.0, 0.62);
  over.size = Vector3d(0.1, 0.1, 0.02);
  turned = beside;
  turned.rotation = Eigen::AngleAxisd(0.3, Vector3d::UnitZ()).toRotationMatrix();
  const std::vector<sp::Environment> environments = {
      sp::Environment(std::nullopt, table, {}), sp::Environment(std::nullopt, table, {beside, over}),
      sp::Environment(std::nullopt, std::nullopt, {over}), sp::Environment(std::nullopt, table, {turned}),
      sp::Environment(top, std::nullopt, {beside})};
  std::mt19937_64 rng(38);
  std::uniform_real_distribution<double> azimuth(-180.0, 180.0), elevation(-10.0, 90.0);
  long clear = 0, facing = 0;
  for (const sp::Environment& environment : environments) {
    const sp::Scene scene(mesh, features, environment);
    const double cos_max = std::cos(scene.options().max_incidence * M_PI / 180.0);
    for (int i = 0; i < 40; ++i) {
      const Vector3d eye = sp::viewing_sphere_point(azimuth(rng), elevation(rng), mesh.bounds().center(), 0.45);
      expect_clear_features(scene, eye, cos_max, clear, facing);
      if (::testing::Test::HasFatalFailure()) return;
    }
  }
  EXPECT_GT(clear, facing / 4);
  EXPECT_LT(clear, facing);
}

}  // namespace
