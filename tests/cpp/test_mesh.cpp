// Mesh tests: validation and loading, containment, line of sight against a brute-force
// segment-triangle test.
#include <gtest/gtest.h>

#include <random>
#include <string>

#include "scene_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/mesh.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using Eigen::Vector3i;
using namespace scene_fixtures;

TEST(Mesh, RejectsBadArrays) {
  std::vector<Vector3d> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  EXPECT_THROW(sp::Mesh({}, {}), sp::InvalidArgument);
  EXPECT_THROW(sp::Mesh(v, {}), sp::InvalidArgument);
  EXPECT_THROW(sp::Mesh(v, {{0, 1, 3}}), sp::InvalidArgument);
  EXPECT_THROW(sp::Mesh(v, {{-1, 1, 2}}), sp::InvalidArgument);
  auto nan = v;
  nan[1].y() = NAN;
  expect_throw_containing([&] { sp::Mesh(nan, {{0, 1, 2}}, "part.stl"); }, "part.stl: vertex 1");
  // Only degenerate triangles left: an error, not an empty mesh.
  EXPECT_THROW(sp::Mesh(v, {{0, 0, 1}}), sp::InvalidArgument);
}

TEST(Mesh, DropsDegenerateTrianglesAndCountsThem) {
  std::vector<Vector3d> v = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}};
  // (0,1,3) is collinear; (1,1,2) repeats a vertex.
  const sp::Mesh mesh(v, {{0, 1, 2}, {0, 1, 3}, {1, 1, 2}});
  EXPECT_EQ(mesh.num_triangles(), 1);
  EXPECT_EQ(mesh.dropped_degenerate(), 2);
  EXPECT_DOUBLE_EQ(mesh.surface_area(), 0.5);
  EXPECT_TRUE(mesh.face_normal(0).isApprox(Vector3d::UnitZ()));
}

TEST(Mesh, LoadsObjAndStlWithTheSameGeometry) {
  const std::string obj =
      temp_file("tet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
  const sp::Mesh a = sp::Mesh::load(obj);
  EXPECT_EQ(a.num_triangles(), 4);
  EXPECT_EQ(a.source(), obj);
  // Surface of the unit corner tetrahedron: three right triangles and one equilateral of side sqrt 2.
  EXPECT_NEAR(a.surface_area(), 1.5 + std::sqrt(3.0) / 2.0, 1e-12);
  std::string stl = "solid t\n";
  const char* tris[4] = {"0 0 0  0 1 0  1 0 0", "0 0 0  1 0 0  0 0 1", "0 0 0  0 0 1  0 1 0", "1 0 0  0 1 0  0 0 1"};
  for (const char* t : tris) {
    std::istringstream in(t);
    double c[9];
    for (double& x : c) in >> x;
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int k = 0; k < 3; ++k)
      stl += "vertex " + std::to_string(c[3 * k]) + " " + std::to_string(c[3 * k + 1]) + " " +
             std::to_string(c[3 * k + 2]) + "\n";
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid t\n";
  const sp::Mesh b = sp::Mesh::load(temp_file("tet.stl", stl), Vector3d(2, 2, 2));
  EXPECT_EQ(b.num_triangles(), 4);
  EXPECT_NEAR(b.surface_area(), 4.0 * a.surface_area(), 1e-9);
  EXPECT_TRUE(b.bounds().max().isApprox(Vector3d(2, 2, 2)));
}

TEST(Mesh, LoadsPlyAndColladaZUpInMillimetres) {
  const sp::Mesh ply = sp::Mesh::load(
      temp_file("tri.ply",
                "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
                "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n2 0 0\n0 1 0\n3 0 1 2\n"));
  EXPECT_EQ(ply.num_triangles(), 1);
  EXPECT_NEAR(ply.surface_area(), 1.0, 1e-12);
  // A right triangle in the z = 100 mm plane, Z up: read in metres, not turned to Y up.
  const std::string dae = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimeter" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 100 200 0 100 0 300 100</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n">
    <instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";
  const sp::Mesh collada = sp::Mesh::load(temp_file("tri.dae", dae));
  ASSERT_EQ(collada.num_triangles(), 1);
  EXPECT_TRUE(collada.bounds().min().isApprox(Vector3d(0, 0, 0.1), 1e-6)) << collada.bounds().min().transpose();
  EXPECT_TRUE(collada.bounds().max().isApprox(Vector3d(0.2, 0.3, 0.1), 1e-6)) << collada.bounds().max().transpose();
}

TEST(Mesh, LoadErrorsNameTheFile) {
  expect_throw_containing([] { sp::Mesh::load("/nonexistent/part.stl"); }, "/nonexistent/part.stl");
  EXPECT_THROW(sp::Mesh::load("/nonexistent/part.stl"), sp::FileNotFound);
  const std::string garbage = temp_file("garbage.ply", "this is not a mesh\n");
  EXPECT_THROW(sp::Mesh::load(garbage), sp::ParseError);
  expect_throw_containing([&] { sp::Mesh::load(garbage); }, "garbage.ply");
}

TEST(Mesh, ContainsMatchesTheBoxAndTheBracket) {
  const sp::Mesh box = box_mesh(Vector3d(-1, -2, -3), Vector3d(1, 2, 3));
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-4.0, 4.0);
  for (int i = 0; i < 2000; ++i) {
    const Vector3d p(u(rng), u(rng), u(rng));
    const bool inside = std::abs(p.x()) < 1 && std::abs(p.y()) < 2 && std::abs(p.z()) < 3;
    EXPECT_EQ(box.contains(p), inside) << p.transpose();
  }
  // The bracket (scripts/make_reference_object.py): upright x < -0.064 up to z = 0.16, base plate up
  // to z = 0.04 with a pocket x in [-0.032, 0.008], |y| < 0.024 down to z = 0.016, step up to 0.02.
  const sp::Mesh bracket = sp::Mesh::load(kBracket);
  EXPECT_TRUE(bracket.contains(Vector3d(-0.08, 0.0, 0.12)));    // in the upright
  EXPECT_TRUE(bracket.contains(Vector3d(0.016, 0.0, 0.024)));   // in the base plate
  EXPECT_FALSE(bracket.contains(Vector3d(-0.016, 0.0, 0.03)));  // in the pocket
  EXPECT_FALSE(bracket.contains(Vector3d(0.064, 0.0, 0.032)));  // above the step
  EXPECT_FALSE(bracket.contains(Vector3d(0.0, 0.0, 0.12)));     // in the L's bounding box, clear of it
}

// ------------------------------------------------------------------------------------- line of sight

TEST(LineOfSight, AgreesWithBruteForceOnAConvexMesh) { check_line_of_sight(sphere_mesh(0.1, 4), 11); }

TEST(LineOfSight, AgreesWithBruteForceOnTheNonConvexBracket) { check_line_of_sight(sp::Mesh::load(kBracket), 12); }

TEST(LineOfSight, ExcludesTheTargetEndAndRejectsNaN) {
  const sp::Mesh box = box_mesh(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  // A point on the top face, seen from above: its own face does not block it; from below it does.
  EXPECT_FALSE(box.occluded(Vector3d(0.5, 0.5, 3), Vector3d(0.5, 0.5, 1)));
  EXPECT_TRUE(box.occluded(Vector3d(0.5, 0.5, -3), Vector3d(0.5, 0.5, 1)));
  EXPECT_FALSE(box.occluded(Vector3d(2, 2, 2), Vector3d(2, 2, 2)));
  EXPECT_THROW(box.occluded(Vector3d(NAN, 0, 0), Vector3d(0, 0, 0)), sp::InvalidArgument);
}

// occluded_from walks the tree once for many segments from one origin: the same answers as one walk
// per segment, and as the brute-force test, from origins around and inside the mesh's box.
TEST(LineOfSight, BatchFromOneOriginMatchesOneWalkPerSegmentAndBruteForce) {
  for (const sp::Mesh& mesh : {sp::Mesh::load(kBracket), sphere_mesh(0.1, 4)}) {
    std::mt19937_64 rng(21);
    const Eigen::AlignedBox3d box = mesh.bounds();
    const Vector3d centre = box.center(), half = 0.75 * box.sizes();
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    auto around = [&] { return Vector3d(centre + half.cwiseProduct(Vector3d(u(rng), u(rng), u(rng)))); };
    const BruteForce brute{mesh};
    int blocked = 0, total = 0;
    for (int o = 0; o < 40; ++o) {
      const Vector3d origin =
          o % 4 == 0 ? around() : Vector3d(centre + 3.0 * half.cwiseProduct(Vector3d(u(rng), u(rng), u(rng))));
      std::vector<Vector3d> targets;
      for (int k = 0; k < 250; ++k) targets.push_back(k % 2 == 0 ? random_surface_point(mesh, rng) : around());
      std::vector<std::uint8_t> batch(targets.size(), 7);
      mesh.occluded_from(origin, targets.data(), targets.size(), kEndEpsilon, batch.data());
      for (std::size_t k = 0; k < targets.size(); ++k) {
        ASSERT_EQ(batch[k] != 0, mesh.occluded(origin, targets[k], kEndEpsilon)) << "origin " << o << " target " << k;
        if (batch[k] != brute.crosses(origin, targets[k])) {
          EXPECT_LT(brute.distance(origin, targets[k]), kGrazingTolerance);
        }
        blocked += batch[k];
        ++total;
      }
    }
    EXPECT_GT(blocked, total / 10);
    EXPECT_LT(blocked, total - total / 10);
  }
  const sp::Mesh box = box_mesh(Vector3d(0, 0, 0), Vector3d(1, 1, 1));
  const Vector3d nan_target(NAN, 0, 0);
  std::uint8_t out = 0;
  EXPECT_THROW(box.occluded_from(Vector3d(NAN, 0, 0), &nan_target, 0, kEndEpsilon, &out), sp::InvalidArgument);
  EXPECT_THROW(box.occluded_from(Vector3d(2, 2, 2), &nan_target, 1, kEndEpsilon, &out), sp::InvalidArgument);
}
