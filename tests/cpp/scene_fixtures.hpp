// Fixtures of the scene's tests (test_mesh.cpp, test_features.cpp, test_environment.cpp,
// test_scene.cpp, test_robot_collision.cpp): meshes built by hand, the bundled bracket, and
// brute-force references of the line of sight.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "sensorplan/errors.hpp"
#include "sensorplan/mesh.hpp"

namespace scene_fixtures {

namespace sp = sensorplan;
using Eigen::Vector3d;
using Eigen::Vector3i;

inline const std::string kBracket = std::string(SENSORPLAN_DATA_DIR) + "/objects/bracket.obj";
inline const std::string kBracketFeatures = std::string(SENSORPLAN_DATA_DIR) + "/objects/bracket_features.csv";
constexpr double kEndEpsilon = 1e-4;
// Segments closer than this to the surface may be reported blocked by an exact test's "clear": the
// line of sight's margin (1e-6 m, cpp/src/detail/line_of_sight.hpp) with room for rounding.
constexpr double kGrazingTolerance = 1e-5;

inline std::string temp_file(const std::string& name, const std::string& content) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << content;
  return path;
}

// A closed box, outward normals, appended to the arrays.
inline void add_box(const Vector3d& lo, const Vector3d& hi, std::vector<Vector3d>& v, std::vector<Vector3i>& f) {
  const int b = static_cast<int>(v.size());
  for (int k = 0; k < 8; ++k) v.emplace_back(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    f.emplace_back(b + q[0], b + q[1], b + q[2]);
    f.emplace_back(b + q[0], b + q[2], b + q[3]);
  }
}

inline sp::Mesh box_mesh(const Vector3d& lo, const Vector3d& hi) {
  std::vector<Vector3d> v;
  std::vector<Vector3i> f;
  add_box(lo, hi, v, f);
  return sp::Mesh(v, f);
}

// A geodesic sphere: the convex mesh of the line-of-sight test (20 * 4^levels triangles).
inline sp::Mesh sphere_mesh(double radius, int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<Vector3i> f = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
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
inline bool segment_crosses_triangle(const Vector3d& p, const Vector3d& q, const Vector3d& a, const Vector3d& b,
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

inline Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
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

inline double segment_segment_distance(const Vector3d& p1, const Vector3d& q1, const Vector3d& p2, const Vector3d& q2) {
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

inline double segment_triangle_distance(const Vector3d& p, const Vector3d& q, const Vector3d& a, const Vector3d& b,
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
      if (segment_crosses_triangle(o, e, mesh.vertices()[f[0]], mesh.vertices()[f[1]], mesh.vertices()[f[2]]))
        return true;
    }
    return false;
  }
  double distance(const Vector3d& o, const Vector3d& t) const {
    const Vector3d e = shortened(o, t);
    double d = INFINITY;
    for (const auto& f : mesh.faces()) {
      d = std::min(
          d, segment_triangle_distance(o, e, mesh.vertices()[f[0]], mesh.vertices()[f[1]], mesh.vertices()[f[2]]));
    }
    return d;
  }
};

inline Vector3d random_surface_point(const sp::Mesh& mesh, std::mt19937_64& rng) {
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
inline void check_line_of_sight(const sp::Mesh& mesh, std::uint64_t seed) {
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

// URDF text of a link with one collision sphere, and of a revolute joint about z (limits +-pi), for
// the small arms of the self-collision and pair-map tests.
inline std::string sphere_link(const std::string& name, double radius, const std::string& xyz) {
  return "<link name='" + name + "'><collision><origin xyz='" + xyz + "'/><geometry><sphere radius='" +
         std::to_string(radius) + "'/></geometry></collision></link>";
}
inline std::string revolute_z_joint(const std::string& name, const std::string& parent, const std::string& child,
                                    const std::string& xyz) {
  return "<joint name='" + name + "' type='revolute'><parent link='" + parent + "'/><child link='" + child +
         "'/><origin xyz='" + xyz +
         "'/><axis xyz='0 0 1'/><limit lower='-3.141592653589793' upper='3.141592653589793' effort='1' "
         "velocity='1'/></joint>";
}

}  // namespace scene_fixtures
