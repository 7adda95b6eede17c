// Scene tests: mesh validation and loading, features, line of sight against a brute-force
// segment-triangle test, visibility cases built by hand, robot collision with hand-built shapes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <random>
#include <string>

#include "sensorplan/errors.hpp"
#include "sensorplan/scene.hpp"

namespace sp = sensorplan;
using Eigen::Vector3d;
using Eigen::Vector3i;

namespace {

const std::string kBracket = std::string(SENSORPLAN_DATA_DIR) + "/objects/bracket.obj";
const std::string kBracketFeatures = std::string(SENSORPLAN_DATA_DIR) + "/objects/bracket_features.csv";
constexpr double kEndEpsilon = 1e-4;
// Segments closer than this to the surface may be reported blocked by an exact test's "clear": the
// line of sight's margin (1e-6 m, scene.cpp) with room for rounding.
constexpr double kGrazingTolerance = 1e-5;

std::string temp_file(const std::string& name, const std::string& content) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << content;
  return path;
}

// A closed box, outward normals, appended to the arrays.
void add_box(const Vector3d& lo, const Vector3d& hi, std::vector<Vector3d>& v, std::vector<Vector3i>& f) {
  const int b = static_cast<int>(v.size());
  for (int k = 0; k < 8; ++k) v.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    f.emplace_back(b + q[0], b + q[1], b + q[2]);
    f.emplace_back(b + q[0], b + q[2], b + q[3]);
  }
}

sp::Mesh box_mesh(const Vector3d& lo, const Vector3d& hi) {
  std::vector<Vector3d> v;
  std::vector<Vector3i> f;
  add_box(lo, hi, v, f);
  return sp::Mesh(v, f);
}

// A geodesic sphere: the convex mesh of the line-of-sight test (20 * 4^levels triangles).
sp::Mesh sphere_mesh(double radius, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Vector3i> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4}, {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                             {3, 8, 9},  {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},  {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    std::vector<Vector3i> next;
    for (const auto& tri : f) {
      int mid[3];
      for (int e = 0; e < 3; ++e) {
        v.push_back((v[tri[e]] + v[tri[(e + 1) % 3]]) / 2.0);
        mid[e] = static_cast<int>(v.size()) - 1;
      }
      next.emplace_back(tri[0], mid[0], mid[2]);
      next.emplace_back(tri[1], mid[1], mid[0]);
      next.emplace_back(tri[2], mid[2], mid[1]);
      next.emplace_back(mid[0], mid[1], mid[2]);
    }
    f = next;
  }
  for (auto& p : v) p = radius * p.normalized();
  return sp::Mesh(v, f, "sphere");
}

// ----- brute force references (Ericson, Real-Time Collision Detection, ch. 5), written for the test

// The segment [p, q] crosses triangle abc (closed), by signed volumes.
bool segment_crosses_triangle(const Vector3d& p, const Vector3d& q, const Vector3d& a, const Vector3d& b,
                              const Vector3d& c) {
  auto vol = [](const Vector3d& w, const Vector3d& x, const Vector3d& y, const Vector3d& z) {
    return (x - w).cross(y - w).dot(z - w);
  };
  const double vp = vol(a, b, c, p), vq = vol(a, b, c, q);
  if ((vp > 0 && vq > 0) || (vp < 0 && vq < 0)) return false;
  if (vp == 0.0 && vq == 0.0) return false;  // coplanar: a measure-zero case for random segments
  const double s1 = vol(p, q, a, b), s2 = vol(p, q, b, c), s3 = vol(p, q, c, a);
  return (s1 >= 0 && s2 >= 0 && s3 >= 0) || (s1 <= 0 && s2 <= 0 && s3 <= 0);
}

Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double segment_segment_distance(const Vector3d& p1, const Vector3d& q1, const Vector3d& p2, const Vector3d& q2) {
  const Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r), c = d1.dot(r), b = d1.dot(d2);
  const double denom = a * e - b * b;
  double s = denom > 1e-300 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  double t = (b * s + f) / e;
  if (t < 0.0) {
    t = 0.0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1.0) {
    t = 1.0;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
  return ((p1 + d1 * s) - (p2 + d2 * t)).norm();
}

double segment_triangle_distance(const Vector3d& p, const Vector3d& q, const Vector3d& a, const Vector3d& b,
                                 const Vector3d& c) {
  if (segment_crosses_triangle(p, q, a, b, c)) return 0.0;
  return std::min({(p - closest_on_triangle(p, a, b, c)).norm(), (q - closest_on_triangle(q, a, b, c)).norm(),
                   segment_segment_distance(p, q, a, b), segment_segment_distance(p, q, b, c),
                   segment_segment_distance(p, q, c, a)});
}

struct BruteForce {
  const sp::Mesh& mesh;
  // The segment the library tests: origin -> target without the last end_epsilon.
  static Vector3d shortened(const Vector3d& o, const Vector3d& t) { return t - kEndEpsilon * (t - o).normalized(); }
  bool crosses(const Vector3d& o, const Vector3d& t) const {
    const Vector3d e = shortened(o, t);
    for (const auto& f : mesh.faces()) {
      if (segment_crosses_triangle(o, e, mesh.vertices()[f[0]], mesh.vertices()[f[1]], mesh.vertices()[f[2]])) return true;
    }
    return false;
  }
  double distance(const Vector3d& o, const Vector3d& t) const {
    const Vector3d e = shortened(o, t);
    double d = INFINITY;
    for (const auto& f : mesh.faces()) {
      d = std::min(d, segment_triangle_distance(o, e, mesh.vertices()[f[0]], mesh.vertices()[f[1]], mesh.vertices()[f[2]]));
    }
    return d;
  }
};

Vector3d random_surface_point(const sp::Mesh& mesh, std::mt19937_64& rng) {
  std::uniform_int_distribution<int> face(0, mesh.num_triangles() - 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const Vector3i& t = mesh.faces()[static_cast<std::size_t>(face(rng))];
  double r1 = u(rng), r2 = u(rng);
  if (r1 + r2 > 1.0) r1 = 1.0 - r1, r2 = 1.0 - r2;
  const auto& v = mesh.vertices();
  return v[t[0]] + r1 * (v[t[1]] - v[t[0]]) + r2 * (v[t[2]] - v[t[0]]);
}

// 10,000 segments: half from outside to points on the surface (the visibility case), half between
// random points around the mesh (through it, near it, past it).
void check_line_of_sight(const sp::Mesh& mesh, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const Eigen::AlignedBox3d box = mesh.bounds();
  const Vector3d centre = box.center(), half = 0.75 * box.sizes();
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto around = [&] { return Vector3d(centre + half.cwiseProduct(Vector3d(u(rng), u(rng), u(rng)))); };
  const BruteForce brute{mesh};
  int blocked = 0, false_negatives = 0, false_positives = 0;
  for (int i = 0; i < 10000; ++i) {
    const Vector3d origin = around();
    const Vector3d target = i % 2 == 0 ? random_surface_point(mesh, rng) : around();
    const bool fcl = mesh.occluded(origin, target, kEndEpsilon);
    const bool exact = brute.crosses(origin, target);
    blocked += exact;
    if (exact && !fcl) ++false_negatives;
    if (fcl && !exact) {
      ++false_positives;
      EXPECT_LT(brute.distance(origin, target), kGrazingTolerance) << "segment " << i;
    }
  }
  EXPECT_EQ(false_negatives, 0);
  EXPECT_LE(false_positives, 5);  // grazing within the margin only: none in 10,000 here
  // Both outcomes are well represented, so the comparison means something.
  EXPECT_GT(blocked, 2000);
  EXPECT_LT(blocked, 8000);
}

template <typename F>
void expect_throw_containing(F&& f, const std::string& needle) {
  try {
    f();
    ADD_FAILURE() << "no exception; expected one mentioning '" << needle << "'";
  } catch (const sp::Error& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

}  // namespace

// ------------------------------------------------------------------------------------------------ Mesh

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
  const std::string obj = temp_file("tet.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n");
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
    for (int k = 0; k < 3; ++k) stl += "vertex " + std::to_string(c[3 * k]) + " " + std::to_string(c[3 * k + 1]) + " " + std::to_string(c[3 * k + 2]) + "\n";
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid t\n";
  const sp::Mesh b = sp::Mesh::load(temp_file("tet.stl", stl), Vector3d(2, 2, 2));
  EXPECT_EQ(b.num_triangles(), 4);
  EXPECT_NEAR(b.surface_area(), 4.0 * a.surface_area(), 1e-9);
  EXPECT_TRUE(b.bounds().max().isApprox(Vector3d(2, 2, 2)));
}

TEST(Mesh, LoadsPlyAndColladaZUpInMillimetres) {
  const sp::Mesh ply = sp::Mesh::load(temp_file("tri.ply",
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

// ---------------------------------------------------------------------------------------- features

TEST(Features, ReadsCsvWithHeaderAndComments) {
  const auto path = temp_file("f.csv", "x,y,z,nx,ny,nz\n# a comment\n1,2,3,0,0,2\n\n4, 5, 6, 0, -3, 0\n");
  const auto f = sp::Features::load_csv(path);
  ASSERT_EQ(f.size(), 2);
  EXPECT_TRUE(f.points[1].isApprox(Vector3d(4, 5, 6)));
  EXPECT_TRUE(f.normals[0].isApprox(Vector3d(0, 0, 1)));   // normalised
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

// ------------------------------------------------------------------------------------- environment

TEST(Environment, TableAndObstaclesBlockAndContain) {
  sp::Box wall;
  wall.center = Vector3d(0, 0, 1);
  wall.size = Vector3d(0.1, 2, 2);
  const sp::Environment env(0.0, std::nullopt, {wall});
  EXPECT_TRUE(env.contains(Vector3d(0, 0, -0.01)));
  EXPECT_TRUE(env.contains(Vector3d(0.04, 0.9, 1.9)));
  EXPECT_FALSE(env.contains(Vector3d(0.06, 0, 1)));
  EXPECT_TRUE(env.occluded(Vector3d(-1, 0, 1), Vector3d(1, 0, 1), kEndEpsilon));         // through the wall
  EXPECT_FALSE(env.occluded(Vector3d(-1, 0, 2.5), Vector3d(1, 0, 2.5), kEndEpsilon));    // over it
  EXPECT_TRUE(env.occluded(Vector3d(1, 0, 0.5), Vector3d(2, 0, -0.5), kEndEpsilon));     // into the table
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

// -------------------------------------------------------------------------------------- visibility

namespace {
// A slab 0.2 x 0.2 x 0.05 with a wall on top (x in [0.02, 0.04], up to z = 0.15).
sp::Mesh slab_and_wall() {
  std::vector<Vector3d> v;
  std::vector<Vector3i> f;
  add_box(Vector3d(-0.1, -0.1, 0), Vector3d(0.1, 0.1, 0.05), v, f);
  add_box(Vector3d(0.02, -0.1, 0.05), Vector3d(0.04, 0.1, 0.15), v, f);
  return sp::Mesh(v, f, "slab and wall");
}

sp::Camera camera_at(const Vector3d& eye, const Vector3d& look_at) {
  const Vector3d z = (look_at - eye).normalized();
  Vector3d x = z.cross(Vector3d::UnitZ()).normalized();
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << x, z.cross(x), z;
  pose.translation() = eye;
  return sp::Camera(sp::Intrinsics{}, pose);  // 640 x 480, f = 800 px: half field of view 21.8 deg
}
}  // namespace

TEST(Visibility, HandBuiltCases) {
  const Vector3d top(0, 0, 0.05), beyond_wall(0.07, 0, 0.05);
  sp::Features features({top, beyond_wall, top}, {Vector3d::UnitZ(), Vector3d::UnitZ(), Vector3d::UnitX()});
  const sp::Scene scene(slab_and_wall(), features);
  const Vector3d eye(-0.5, 0, 0.3);
  const sp::Camera cam = camera_at(eye, top);
  // Incidence of the top feature: the ray to the eye (-0.5, 0, 0.25) against +z.
  EXPECT_NEAR(scene.incidence_angle(eye, 0), std::atan2(0.5, 0.25) * 180 / M_PI, 1e-9);
  EXPECT_TRUE(scene.visible(cam, 0));   // visible
  EXPECT_FALSE(scene.visible(cam, 1));  // hidden by the wall: the ray crosses x = 0.04 at z = 0.06
  EXPECT_FALSE(scene.visible(cam, 2));  // back-facing: normal +x, eye toward -x (incidence 153 deg)
  EXPECT_NEAR(scene.incidence_angle(eye, 2), 180 - std::atan2(0.25, 0.5) * 180 / M_PI, 1e-9);
  // The same camera turned around: the features are behind it.
  EXPECT_FALSE(scene.visible(camera_at(eye, eye + (eye - top)), 0));
  // Turned 30 degrees to the side (beyond the 21.8 degree half field of view): outside the image.
  const Vector3d d = (top - eye).normalized();
  const Eigen::AngleAxisd yaw(30.0 * M_PI / 180.0, Vector3d::UnitZ());
  EXPECT_FALSE(scene.visible(camera_at(eye, eye + yaw * d), 0));
  // Grazing: the eye 5 degrees above the slab's top plane (incidence 85 > 80).
  const Vector3d low = top + 0.6 * Vector3d(-std::cos(5 * M_PI / 180), 0, std::sin(5 * M_PI / 180));
  EXPECT_NEAR(scene.incidence_angle(low, 0), 85.0, 1e-9);
  EXPECT_FALSE(scene.visible(camera_at(low, top), 0));
  sp::VisibilityOptions wide;
  wide.max_incidence = 86.0;
  EXPECT_TRUE(sp::Scene(slab_and_wall(), features, {}, wide).visible(camera_at(low, top), 0));
}

TEST(Visibility, ImageMarginExcludesPointsNearTheBorder) {
  const Vector3d p(0, 0, 0.05);
  const sp::Features features({p}, {Vector3d::UnitZ()});
  // Straight above, turned so that p projects 10 px inside the left border (u = 10).
  const Vector3d eye(0, 0, 0.65);
  const double angle = std::atan(310.0 / 800.0);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = Eigen::AngleAxisd(M_PI, Vector3d::UnitX()).toRotationMatrix() *
                  Eigen::AngleAxisd(angle, Vector3d::UnitY()).toRotationMatrix();
  pose.translation() = eye;
  const sp::Camera cam(sp::Intrinsics{}, pose);
  ASSERT_NEAR(cam.project(p).x(), 10.0, 1e-6);
  sp::VisibilityOptions margin;
  margin.image_margin = 20.0;
  EXPECT_TRUE(sp::Scene(slab_and_wall(), features).visible(cam, 0));
  EXPECT_FALSE(sp::Scene(slab_and_wall(), features, {}, margin).visible(cam, 0));
}

TEST(Visibility, EnvironmentBlocksTheLineOfSight) {
  const Vector3d p(0, 0, 0.05);
  sp::Box post;
  post.center = Vector3d(-0.25, 0, 0.15);
  post.size = Vector3d(0.02, 0.02, 0.3);
  const sp::Features features({p}, {Vector3d::UnitZ()});
  const sp::Scene scene(slab_and_wall(), features, sp::Environment(0.0, std::nullopt, {post}));
  EXPECT_FALSE(scene.visible(camera_at(Vector3d(-0.5, 0, 0.3), p), 0));
  EXPECT_TRUE(scene.visible(camera_at(Vector3d(-0.5, 0.2, 0.3), p), 0));
  EXPECT_TRUE(scene.position_blocked(Vector3d(-0.5, 0, -0.1)));  // below the table
  EXPECT_TRUE(scene.position_blocked(Vector3d(0, 0, 0.02)));     // inside the object
  EXPECT_FALSE(scene.position_blocked(Vector3d(-0.5, 0, 0.3)));
}

TEST(Visibility, BatchMatchesAnIndependentEvaluation) {
  const sp::Scene scene(sp::Mesh::load(kBracket), sp::Features::load_csv(kBracketFeatures),
                        sp::Environment(0.0, std::nullopt, {}));
  const BruteForce brute{scene.object()};
  std::vector<sp::Camera> cameras;
  for (int a = 0; a < 360; a += 30) {
    for (int b = 10; b <= 80; b += 14) {
      cameras.emplace_back(sp::Intrinsics{}, sp::look_at_pose(a, b, Vector3d(0, 0, 0.08), 0.45));
    }
  }
  const sp::VisibilityMatrix serial = scene.visibility(cameras, 1);
  const sp::VisibilityMatrix parallel = scene.visibility(cameras, 2);
  EXPECT_EQ(serial.visible, parallel.visible);
  EXPECT_EQ(serial.incidence, parallel.incidence);
  const int m = scene.features().size();
  int seen = 0;
  for (std::size_t i = 0; i < cameras.size(); ++i) {
    const Eigen::Isometry3d world_to_cam = cameras[i].pose().inverse();
    const Vector3d eye = cameras[i].position();
    for (int j = 0; j < m; ++j) {
      const Vector3d p = scene.features().points[static_cast<std::size_t>(j)];
      const Vector3d n = scene.features().normals[static_cast<std::size_t>(j)];
      const Vector3d pc = world_to_cam * p;
      const double u = 800 * pc.x() / pc.z() + 320, v = 800 * pc.y() / pc.z() + 240;
      const double incidence = std::acos(n.dot((eye - p).normalized())) * 180 / M_PI;
      const bool expected = pc.z() > 0 && u >= 0 && u <= 640 && v >= 0 && v <= 480 && incidence <= 80 &&
                            !brute.crosses(eye, p);
      const std::size_t k = i * static_cast<std::size_t>(m) + static_cast<std::size_t>(j);
      EXPECT_NEAR(serial.incidence[k], incidence, 1e-9);
      seen += serial.visible[k];
      if (static_cast<bool>(serial.visible[k]) != expected) {
        // Only a grazing line of sight may disagree, and only toward "blocked".
        EXPECT_TRUE(expected) << "camera " << i << " feature " << j;
        EXPECT_LT(brute.distance(eye, p), kGrazingTolerance) << "camera " << i << " feature " << j;
      }
    }
  }
  EXPECT_GT(seen, 0);
}

TEST(Visibility, RejectsBadOptions) {
  const sp::Features features({Vector3d::Zero()}, {Vector3d::UnitZ()});
  sp::VisibilityOptions o;
  o.max_incidence = 90.0;
  EXPECT_THROW(sp::Scene(slab_and_wall(), features, {}, o), sp::InvalidArgument);
  o = {};
  o.image_margin = -1;
  EXPECT_THROW(sp::Scene(slab_and_wall(), features, {}, o), sp::InvalidArgument);
  EXPECT_THROW(sp::Scene(slab_and_wall(), sp::Features{}), sp::InvalidArgument);
  EXPECT_THROW(sp::Features({Vector3d::Zero()}, {Vector3d::Zero()}), sp::InvalidArgument);
}

// ---------------------------------------------------------------------------------- robot collision

namespace {
sp::CollisionShape shape(sp::CollisionShape::Kind kind, const Vector3d& size, int link, const Vector3d& offset = Vector3d::Zero()) {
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
  EXPECT_TRUE(robot.in_collision({base, at(Vector3d(-0.5, 0, -0.05))}));  // half below the table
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
