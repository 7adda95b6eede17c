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
