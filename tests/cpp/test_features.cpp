// Features tests: the CSV reader and sampling on the mesh.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "scene_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/features.hpp"
#include "sensorplan/mesh.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using Eigen::Vector3i;
using namespace scene_fixtures;

TEST(Features, ReadsCsvWithHeaderAndComments) {
  const auto path = temp_file("f.csv", "x,y,z,nx,ny,nz\n# a comment\n1,2,3,0,0,2\n\n4, 5, 6, 0, -3, 0\n");
  const auto f = sp::Features::load_csv(path);
  ASSERT_EQ(f.size(), 2);
  EXPECT_TRUE(f.points[1].isApprox(Vector3d(4, 5, 6)));
  EXPECT_TRUE(f.normals[0].isApprox(Vector3d(0, 0, 1)));  // normalised
  EXPECT_TRUE(f.normals[1].isApprox(Vector3d(0, -1, 0)));
}

TEST(Features, CsvErrorsNameFileAndLine) {
  EXPECT_THROW(sp::Features::load_csv("/nonexistent/f.csv"), sp::FileNotFound);
  const auto bad = temp_file("bad.csv", "1,2,3,0,0,1\n1,2,3,0,0\n");
  expect_throw_containing([&] { sp::Features::load_csv(bad); }, "bad.csv:2");
  EXPECT_THROW(sp::Features::load_csv(bad), sp::ParseError);
  const auto zero = temp_file("zero.csv", "1,2,3,0,0,1\n1,2,3,0,0,0\n");
  expect_throw_containing([&] { sp::Features::load_csv(zero); }, "feature 1 has a zero normal");
  EXPECT_THROW(sp::Features::load_csv(temp_file("empty.csv", "x,y,z,nx,ny,nz\n")), sp::ParseError);
}

TEST(Features, SamplingIsDeterministicSpacedOnTheSurfaceAndAreaWeighted) {
  const sp::Mesh bracket = sp::Mesh::load(kBracket);
  const auto a = sp::Features::sample(bracket, 60, 0.015, 42);
  const auto b = sp::Features::sample(bracket, 60, 0.015, 42);
  const auto c = sp::Features::sample(bracket, 60, 0.015, 43);
  ASSERT_EQ(a.size(), 60);
  EXPECT_EQ(a.points, b.points);
  EXPECT_NE(a.points, c.points);
  for (int i = 0; i < a.size(); ++i) {
    for (int j = 0; j < i; ++j) EXPECT_GE((a.points[i] - a.points[j]).norm(), 0.015);
    // On a triangle whose normal is the feature's.
    bool on_face = false;
    for (int f = 0; f < bracket.num_triangles() && !on_face; ++f) {
      const auto& t = bracket.faces()[static_cast<std::size_t>(f)];
      const auto& v = bracket.vertices();
      on_face = (closest_on_triangle(a.points[i], v[t[0]], v[t[1]], v[t[2]]) - a.points[i]).norm() < 1e-12 &&
                bracket.face_normal(f).isApprox(a.normals[i]);
    }
    EXPECT_TRUE(on_face) << "feature " << i;
  }
  // Two triangles of areas 3/2 and 1/2: three quarters of the samples on the first.
  const sp::Mesh two({{0, 0, 0}, {3, 0, 0}, {0, 1, 0}, {10, 0, 0}, {11, 0, 0}, {10, 1, 0}}, {{0, 1, 2}, {3, 4, 5}});
  const auto s = sp::Features::sample(two, 4000, 0.0, 1);
  const auto on_first = std::count_if(s.points.begin(), s.points.end(), [](const Vector3d& p) { return p.x() < 5; });
  EXPECT_NEAR(static_cast<double>(on_first) / 4000.0, 0.75, 4.0 * std::sqrt(0.75 * 0.25 / 4000.0));
  EXPECT_THROW(sp::Features::sample(two, 100, 1.0, 1), sp::InvalidArgument);  // cannot fit
}

namespace {

// Faces flagged by contact_faces, as the set of their outward normals' axes (one per face).
std::vector<Vector3d> contact_normals(const sp::Mesh& mesh, const sp::Environment& env, double tol = 1e-4) {
  const auto flags = sp::contact_faces(mesh, env, tol);
  std::vector<Vector3d> out;
  for (int f = 0; f < mesh.num_triangles(); ++f)
    if (flags[static_cast<std::size_t>(f)]) out.push_back(mesh.face_normal(f));
  return out;
}

sp::Box box(const Vector3d& center, const Vector3d& size) {
  sp::Box b;
  b.center = center;
  b.size = size;
  return b;
}

}  // namespace

TEST(Features, ContactFacesAreTheFacesRestingOnASolidFacingIntoIt) {
  // A 0.1 m cube standing on a table box (top z = 0): its two bottom triangles, and only those.
  const sp::Mesh cube = box_mesh({0, 0, 0}, {0.1, 0.1, 0.1});
  const sp::Environment table(std::nullopt, box({0, 0, -0.025}, {1, 1, 0.05}), {});
  const auto bottom = contact_normals(cube, table);
  ASSERT_EQ(bottom.size(), 2u);
  for (const Vector3d& n : bottom) EXPECT_TRUE(n.isApprox(Vector3d(0, 0, -1)));
  // The same on a table plane; within the tolerance above it or just inside it; not 3 tolerances above.
  EXPECT_EQ(contact_normals(cube, sp::Environment(0.0, std::nullopt, {})).size(), 2u);
  EXPECT_EQ(contact_normals(box_mesh({0, 0, 0.00009}, {0.1, 0.1, 0.1}), table).size(), 2u);
  EXPECT_EQ(contact_normals(box_mesh({0, 0, -0.00005}, {0.1, 0.1, 0.1}), table).size(), 2u);
  EXPECT_TRUE(contact_normals(box_mesh({0, 0, 0.0003}, {0.1, 0.1, 0.1}), table).empty());
  // A cube hanging under a box (its top face on the box's bottom face, normal +z into the box).
  const sp::Environment shelf(std::nullopt, std::nullopt, {box({0.05, 0.05, 0.15}, {0.3, 0.3, 0.1})});
  const auto top = contact_normals(cube, shelf);
  ASSERT_EQ(top.size(), 2u);
  for (const Vector3d& n : top) EXPECT_TRUE(n.isApprox(Vector3d(0, 0, 1)));
  // An obstacle against the cube's +x side, on the table: the bottom and the +x side.
  const sp::Environment both(std::nullopt, box({0, 0, -0.025}, {1, 1, 0.05}),
                             {box({0.2, 0.05, 0.05}, {0.2, 0.5, 0.5})});
  const auto sides = contact_normals(cube, both);
  ASSERT_EQ(sides.size(), 4u);
  EXPECT_EQ(std::count_if(sides.begin(), sides.end(), [](const Vector3d& n) { return n.isApprox(Vector3d(1, 0, 0)); }),
            2);
  // A face that touches a solid only along an edge does not rest on it (a cube beside the table, touching
  // its edge), nor one that overhangs it (a cube standing half over the table's edge: its far vertices
  // are 5 cm from the table).
  const sp::Environment overhang(std::nullopt, box({-0.45, 0.05, -0.025}, {1, 1, 0.05}), {});
  EXPECT_TRUE(contact_normals(cube, overhang).empty());
  const sp::Environment beside(std::nullopt, box({-0.5, 0.05, -0.025}, {1, 1, 0.05}), {});
  EXPECT_TRUE(contact_normals(box_mesh({0, 0, 0}, {0.1, 0.1, 0.1}), beside).empty());
  // A face on the table's top but looking up (a flipped mesh) is not in contact.
  sp::Mesh flipped({{0, 0, 0}, {0.1, 0, 0}, {0, 0.1, 0}}, {{0, 1, 2}});  // normal +z, lying on z = 0
  EXPECT_TRUE(contact_normals(flipped, table).empty());
  EXPECT_THROW(sp::contact_faces(cube, table, 0.0), sp::InvalidArgument);
}

TEST(Features, SamplingLeavesOutExcludedFaces) {
  const sp::Mesh two({{0, 0, 0}, {3, 0, 0}, {0, 1, 0}, {10, 0, 0}, {11, 0, 0}, {10, 1, 0}}, {{0, 1, 2}, {3, 4, 5}});
  const auto s = sp::Features::sample(two, 500, 0.0, 1, {1, 0});
  for (const Vector3d& p : s.points) EXPECT_GE(p.x(), 10.0);
  // No exclusion (empty, or all zeros) draws exactly what the sampling always drew.
  EXPECT_EQ(sp::Features::sample(two, 50, 0.0, 3, {0, 0}).points, sp::Features::sample(two, 50, 0.0, 3).points);
  EXPECT_THROW(sp::Features::sample(two, 5, 0.0, 1, {1, 1}), sp::InvalidArgument);
  EXPECT_THROW(sp::Features::sample(two, 5, 0.0, 1, {1}), sp::InvalidArgument);
}
