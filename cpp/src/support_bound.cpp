#include "sensorplan/support_bound.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sensorplan {

namespace {

// The point of s farthest along u (a support point).
Eigen::Vector3d support_point(const PosedSupport& s, const Eigen::Vector3d& u) {
  const Eigen::Vector3d& h = s.shape->half;
  switch (s.shape->kind) {
    case SupportShape::Kind::Sphere:
      return s.centre + h.x() * u;
    case SupportShape::Kind::Box: {
      Eigen::Vector3d p = s.centre;
      for (int i = 0; i < 3; ++i) p += (s.axes.col(i).dot(u) >= 0.0 ? h[i] : -h[i]) * s.axes.col(i);
      return p;
    }
    case SupportShape::Kind::Cylinder: {
      const Eigen::Vector3d a = s.axes.col(2);
      const double ua = a.dot(u);
      const Eigen::Vector3d radial = u - ua * a;
      const double rn = radial.norm();
      Eigen::Vector3d p = s.centre + (ua >= 0.0 ? h.y() : -h.y()) * a;
      if (rn > 1e-12) p += (h.x() / rn) * radial;
      return p;
    }
  }
  return s.centre;
}

// The axes a shape's separating directions are built from: a box's three, a cylinder's one.
int shape_axes(const PosedSupport& s, Eigen::Vector3d out[3]) {
  switch (s.shape->kind) {
    case SupportShape::Kind::Sphere:
      return 0;
    case SupportShape::Kind::Box:
      for (int i = 0; i < 3; ++i) out[i] = s.axes.col(i);
      return 3;
    case SupportShape::Kind::Cylinder:
      out[0] = s.axes.col(2);
      return 1;
  }
  return 0;
}

}  // namespace

double support(const PosedSupport& s, const Eigen::Vector3d& u) {
  const Eigen::Vector3d& h = s.shape->half;
  switch (s.shape->kind) {
    case SupportShape::Kind::Sphere:
      return h.x() * u.norm();
    case SupportShape::Kind::Box:
      return h.x() * std::abs(s.axes.col(0).dot(u)) + h.y() * std::abs(s.axes.col(1).dot(u)) +
             h.z() * std::abs(s.axes.col(2).dot(u));
    case SupportShape::Kind::Cylinder: {
      const double ua = s.axes.col(2).dot(u);
      return h.y() * std::abs(ua) + h.x() * std::sqrt(std::max(0.0, u.squaredNorm() - ua * ua));
    }
  }
  return 0.0;
}

double support_distance_bound(const PosedSupport& a, const PosedSupport& b, const Eigen::Vector3d& hint) {
  const Eigen::Vector3d d = b.centre - a.centre;
  double best = -std::numeric_limits<double>::infinity();
  Eigen::Vector3d best_u = Eigen::Vector3d::UnitZ();
  // The gap along v (any length): both shapes are symmetric about their centres, so the sign of v
  // does not matter.
  const auto gap = [&](const Eigen::Vector3d& v) {
    const double n = v.norm();
    if (!(n > 1e-12)) return;
    const Eigen::Vector3d u = v / n;
    const double g = std::abs(u.dot(d)) - support(a, u) - support(b, u);
    if (g > best) {
      best = g;
      best_u = u.dot(d) >= 0.0 ? u : Eigen::Vector3d(-u);
    }
  };
  gap(hint);
  gap(d);
  Eigen::Vector3d ax[3], bx[3];
  const int na = shape_axes(a, ax), nb = shape_axes(b, bx);
  for (int i = 0; i < na; ++i) gap(ax[i]);
  for (int j = 0; j < nb; ++j) gap(bx[j]);
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < nb; ++j) gap(ax[i].cross(bx[j]));
  // A cylinder seen side on: the centres' offset normal to its axis.
  if (a.shape->kind == SupportShape::Kind::Cylinder) gap(d - d.dot(ax[0]) * ax[0]);
  if (b.shape->kind == SupportShape::Kind::Cylinder) gap(d - d.dot(bx[0]) * bx[0]);
  // From the best direction u, towards the support points that face each other along it (a's
  // farthest along u, b's farthest back): their offset is the next direction tried.
  for (int step = 0; step < 3; ++step) {
    const Eigen::Vector3d u = best_u;
    gap(support_point(b, -u) - support_point(a, u));
    if (best_u == u) break;  // no better direction found
  }
  return best;
}

}  // namespace sensorplan
