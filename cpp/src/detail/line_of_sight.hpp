// What the lines of sight of the mesh (mesh.cpp), the environment (environment.cpp) and the scene
// (scene.cpp) share: the check of their points, the segment left after the end margin, and a
// segment against a box, with one margin for all.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <optional>
#include <utility>

#include "sensorplan/errors.hpp"

namespace sensorplan::detail {

inline void check_point(const Eigen::Vector3d& p, const char* what) {
  if (!p.allFinite()) SENSORPLAN_THROW(InvalidArgument, what, " must be finite, got (", p.transpose(), ")");
}

// Margin of the line of sight's tests. A segment that passes within about this distance of the
// surface counts as blocked: grazing sight lines are given up rather than trusted, so rounding never
// lets a line of sight through the crack between two triangles.
constexpr double kSightMargin = 1e-6;

// The segment's origin in the frame of a box (centre, axes as columns): the part of
// segment_meets_box that segments sharing an origin share.
inline Eigen::Vector3d origin_in_box(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes,
                                     const Eigen::Vector3d& p) {
  return axes.transpose() * (p - center);
}

// Does the segment o + t d (o in the box's frame, d in the world's), t in [0, 1], meet the box (axes
// as columns, half sizes) grown by kSightMargin? Slabs in the box's frame.
inline bool segment_meets_box_from(const Eigen::Vector3d& o, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half,
                                   const Eigen::Vector3d& d) {
  const Eigen::Vector3d v = axes.transpose() * d;
  double t0 = 0.0, t1 = 1.0;
  for (int a = 0; a < 3; ++a) {
    const double e = half[a] + kSightMargin;
    if (std::abs(v[a]) < 1e-300) {
      if (std::abs(o[a]) > e) return false;
      continue;
    }
    const double ta = (-e - o[a]) / v[a], tb = (e - o[a]) / v[a];
    t0 = std::max(t0, std::min(ta, tb));
    t1 = std::min(t1, std::max(ta, tb));
    if (t0 > t1) return false;
  }
  return true;
}

// Does the segment p + t d, t in [0, 1], meet the box (centre, axes as columns, half sizes) grown by
// kSightMargin?
inline bool segment_meets_box(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half,
                              const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  return segment_meets_box_from(origin_in_box(center, axes, p), axes, half, d);
}

// Möller–Trumbore for a segment, with the triangle grown by a relative kSightMargin in its
// barycentric coordinates and the segment's ends by kSightMargin of its length.
inline bool segment_meets_triangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                                   const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return false;  // parallel: the faces around it decide
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) * inv;
  if (u < -kSightMargin || u > 1.0 + kSightMargin) return false;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < -kSightMargin || u + v > 1.0 + kSightMargin) return false;
  const double t = e2.dot(q) * inv;
  return t >= -kSightMargin && t <= 1.0 + kSightMargin;
}

// The segment origin -> target without its last end_epsilon metres, as p + t d; nullopt when
// nothing is left of it.
inline std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> sight_segment(const Eigen::Vector3d& origin,
                                                                                const Eigen::Vector3d& target,
                                                                                double end_epsilon) {
  const Eigen::Vector3d d = target - origin;
  const double length = d.norm();
  if (!(length - end_epsilon > 0.0)) return std::nullopt;
  return std::make_pair(origin, d * ((length - end_epsilon) / length));
}

}  // namespace sensorplan::detail
