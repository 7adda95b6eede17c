#include "sensorplan/scene.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <utility>
#include <vector>

#include "detail/line_of_sight.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan {

namespace {

using detail::check_point;

constexpr double kRadToDeg = 180.0 / M_PI;

// 10 bits of each coordinate, interleaved (x lowest).
std::uint32_t morton_code(const Eigen::Vector3d& unit) {
  std::uint32_t code = 0;
  for (int a = 0; a < 3; ++a) {
    const auto q = static_cast<std::uint32_t>(std::clamp(unit[a], 0.0, 1.0) * 1023.0);
    for (int b = 0; b < 10; ++b) code |= ((q >> b) & 1u) << (3 * b + a);
  }
  return code;
}

// The points' indices along a Morton curve through their bounding box (ties by index).
std::vector<int> morton_order(const std::vector<Eigen::Vector3d>& points) {
  Eigen::AlignedBox3d box;
  for (const auto& p : points) box.extend(p);
  const Eigen::Vector3d size = box.sizes().cwiseMax(1e-300);
  std::vector<std::pair<std::uint32_t, int>> keyed;
  keyed.reserve(points.size());
  for (std::size_t k = 0; k < points.size(); ++k)
    keyed.emplace_back(morton_code((points[k] - box.min()).cwiseQuotient(size)), static_cast<int>(k));
  std::sort(keyed.begin(), keyed.end());
  std::vector<int> order;
  order.reserve(points.size());
  for (const auto& [code, k] : keyed) order.push_back(k);
  return order;
}

// The least angle between the unit vector n and the directions p -> q, q in the triangle (a, b, c)
// scaled by 1 + 1e-4 about its centroid (the triangle test's barycentric margin is 1e-6): the
// convex cone of those directions, and n's angle to it (0 inside, else to its nearest face).
double angle_to_triangle(const Eigen::Vector3d& n, const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                         const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d g = (a + b + c) / 3.0;
  constexpr double kGrow = 1.0 + 1e-4;
  const Eigen::Vector3d v[3] = {g + kGrow * (a - g) - p, g + kGrow * (b - g) - p, g + kGrow * (c - g) - p};
  const double scale = 1e-9 * (1.0 + v[0].norm() + v[1].norm() + v[2].norm());
  for (const auto& x : v)
    if (x.norm() <= scale) return 0.0;  // p at a corner: no bound
  const auto angle = [&](const Eigen::Vector3d& u) { return std::atan2(n.cross(u).norm(), n.dot(u)); };
  Eigen::Matrix3d m;
  m << v[0], v[1], v[2];
  if (std::abs(m.determinant()) > 1e-12 * v[0].norm() * v[1].norm() * v[2].norm()) {
    const Eigen::Vector3d lambda = m.inverse() * n;
    if ((lambda.array() >= -1e-12).all()) return 0.0;  // n inside the cone
  }
  double best = M_PI;
  for (int e = 0; e < 3; ++e) {
    const Eigen::Vector3d& u = v[e];
    const Eigen::Vector3d& w = v[(e + 1) % 3];
    best = std::min({best, angle(u), angle(w)});
    const Eigen::Vector3d normal = u.cross(w);
    const double nn = normal.squaredNorm();
    if (!(nn > 1e-24 * u.squaredNorm() * w.squaredNorm())) continue;  // collinear: the ends decide
    const Eigen::Vector3d proj = n - (n.dot(normal) / nn) * normal;
    if (proj.norm() <= 1e-12) {
      best = std::min(best, 0.5 * M_PI);  // n normal to the sector's plane
      continue;
    }
    const double lu = proj.cross(w).dot(normal), lw = u.cross(proj).dot(normal);
    if (lu >= 0.0 && lw >= 0.0) best = std::min(best, angle(proj));  // the foot inside the sector
  }
  return best;
}

// For each feature, the cosine of a half-angle about its normal within which no line of sight to
// it can meet the mesh (the object's triangle test fails for every triangle: see clear_features);
// 2 (nothing certified) where no such angle is found below the incidence limit.
std::vector<double> clear_cone_cosines(const Mesh& mesh, const Features& features, double max_incidence_rad,
                                       double end_epsilon) {
  const auto& vs = mesh.vertices();
  const auto& fs = mesh.faces();
  const double cap = max_incidence_rad;
  // A triangle no higher than this above the feature's tangent plane cannot meet a line of sight
  // within the incidence limit: the segment stops at least end_epsilon / 2 short of the feature
  // (its end margin is 1e-6 of its length, under end_epsilon / 2 for the lengths certified), so it
  // stays above end_epsilon cos(max_incidence) / 2 over the plane.
  const double low = 0.25 * end_epsilon * std::cos(max_incidence_rad);
  std::vector<double> out(static_cast<std::size_t>(features.size()), 2.0);
  for (std::size_t j = 0; j < out.size(); ++j) {
    const Eigen::Vector3d& p = features.points[j];
    const Eigen::Vector3d& n = features.normals[j];
    double theta = cap;
    for (const auto& t : fs) {
      const Eigen::Vector3d &a = vs[static_cast<std::size_t>(t[0])], &b = vs[static_cast<std::size_t>(t[1])],
                            &c = vs[static_cast<std::size_t>(t[2])];
      if (std::max({n.dot(a - p), n.dot(b - p), n.dot(c - p)}) <= low) continue;
      theta = std::min(theta, angle_to_triangle(n, p, a, b, c));
      if (theta <= 1e-6) break;
    }
    theta -= 1e-7;  // rounding of the angles, far below
    if (theta > 0.0) out[j] = std::cos(theta);
  }
  return out;
}

}  // namespace

void VisibilityOptions::validate() const {
  if (!(max_incidence > 0.0 && max_incidence < 90.0)) {
    SENSORPLAN_THROW(InvalidArgument, "max_incidence must be in (0, 90) degrees, got ", max_incidence);
  }
  if (!(image_margin >= 0.0) || !std::isfinite(image_margin)) {
    SENSORPLAN_THROW(InvalidArgument, "image_margin must be >= 0 pixels, got ", image_margin);
  }
  if (!(end_epsilon > 0.0) || !std::isfinite(end_epsilon)) {
    SENSORPLAN_THROW(InvalidArgument, "end_epsilon must be > 0 m, got ", end_epsilon);
  }
}

Scene::Scene(Mesh object, Features features, Environment environment, VisibilityOptions options)
    : object_(std::move(object)),
      features_(std::move(features)),
      environment_(std::move(environment)),
      options_(options) {
  options_.validate();
  if (features_.size() == 0) SENSORPLAN_THROW(InvalidArgument, "scene: no features");
  cos_max_incidence_ = std::cos(options_.max_incidence / kRadToDeg);
  walk_order_ = morton_order(features_.points);
  clear_cone_cos_ = clear_cone_cosines(object_, features_, options_.max_incidence / kRadToDeg, options_.end_epsilon);
  // The segment's end margin (kSightMargin of its length) under end_epsilon / 2.
  clear_cone_reach_ = 0.5 * options_.end_epsilon / detail::kSightMargin;
  tops_settle_ = !environment_.table_height();
  std::vector<Box> boxes = environment_.obstacles();
  if (environment_.table_box()) boxes.push_back(*environment_.table_box());
  for (const Box& b : boxes) {
    tops_settle_ = tops_settle_ && b.rotation == Eigen::Matrix3d::Identity();
    box_tops_.emplace_back(b.center.z(), 0.5 * b.size.z() + detail::kSightMargin);
  }
  for (const auto& p : features_.points) feature_abs_z_max_ = std::max(feature_abs_z_max_, std::abs(p.z()));
}

// A height z such that a segment from `eye` to a feature with both ends above it is beyond the top
// face of every box (Environment::occluded's beyond_a_face, the same expressions with the feature's
// |z| at its largest: a slack at least the test's own), so that the environment does not block it;
// +inf when the environment's boxes do not allow it (a table plane, a turned box).
double Scene::environment_clear_above(const Eigen::Vector3d& eye) const {
  if (!tops_settle_) return std::numeric_limits<double>::infinity();
  double above = -std::numeric_limits<double>::infinity();
  for (const auto& [c, e] : box_tops_) {
    const double slack = 1e-9 * (1.0 + std::abs(c) + e + std::abs(eye.z()) + feature_abs_z_max_);
    above = std::max(above, c + e + slack);
  }
  return above;
}

bool Scene::occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target) const {
  return object_.occluded(origin, target, options_.end_epsilon) ||
         environment_.occluded(origin, target, options_.end_epsilon);
}

bool Scene::position_blocked(const Eigen::Vector3d& p) const {
  check_point(p, "camera position");
  return environment_.contains(p) || object_.contains(p);
}

double Scene::cos_incidence(const Eigen::Vector3d& eye, std::size_t k) const {
  const Eigen::Vector3d to_eye = (eye - features_.points[k]).normalized();
  return std::clamp(to_eye.dot(features_.normals[k]), -1.0, 1.0);
}

bool Scene::sees(const Camera& camera, std::size_t k, double cos_incidence) const {
  const Eigen::Vector3d& p = features_.points[k];
  // Cheap tests first; the line of sight (FCL) only for what survives them. An incidence within
  // max_incidence < 90 degrees also means the feature faces the camera.
  return cos_incidence >= cos_max_incidence_ && in_view(camera, static_cast<int>(k)) && !occluded(camera.position(), p);
}

void Scene::sight(const Eigen::Vector3d& eye, std::uint8_t* clear, double* incidence) const {
  std::vector<int> indices;
  std::vector<double> cosines;
  clear_features(eye, indices, cosines);
  const std::size_t m = features_.points.size();
  for (std::size_t k = 0; k < m; ++k) {
    clear[k] = 0;
    incidence[k] = incidence_from_cosine(cos_incidence(eye, k));
  }
  for (int k : indices) clear[k] = 1;
}

void Scene::incidences(const Eigen::Vector3d& eye, double* incidence) const {
  for (std::size_t k = 0; k < features_.points.size(); ++k) incidence[k] = incidence_from_cosine(cos_incidence(eye, k));
}

double Scene::incidence_from_cosine(double c) { return std::acos(c) * kRadToDeg; }

void Scene::clear_features(const Eigen::Vector3d& eye, std::vector<int>& indices, std::vector<double>& cosines,
                           const Eigen::Vector3d& axis, double cos_cone) const {
  indices.clear();
  cosines.clear();
  // Cheap tests first: the incidence (which also means facing the eye), the cone, the environment;
  // the object's lines of sight then in one batch for all that are left, taken in walk_order_ so
  // that neighbours in the batch are neighbours on the part. The buffers are the thread's own, kept
  // from call to call (no allocation once they have grown).
  const std::size_t m = features_.points.size();
  struct Buffers {
    std::vector<double> cosine;
    std::vector<std::uint8_t> clear, blocked;
    std::vector<int> candidates;
    std::vector<Eigen::Vector3d> targets;
  };
  thread_local Buffers b;
  b.cosine.resize(m);
  b.clear.assign(m, 0);
  b.candidates.resize(m);
  b.targets.resize(m);
  // Raw pointers in the loop: the byte stores to `clear` could otherwise alias the vectors' own.
  double* const cosine = b.cosine.data();
  std::uint8_t* const clear = b.clear.data();
  int* const candidates = b.candidates.data();
  Eigen::Vector3d* const targets = b.targets.data();
  std::size_t open = 0;
  // Back faces first, without the square root: a feature whose normal does not point to the eye has
  // an incidence cosine of at most rounding (< 1e-15 for a unit normal), below cos_max_incidence_.
  const bool back_faces = cos_max_incidence_ >= 1e-6;
  const double clear_above = environment_clear_above(eye);
  const bool eye_above = eye.z() > clear_above;
  for (int k : walk_order_) {
    const auto j = static_cast<std::size_t>(k);
    const Eigen::Vector3d& p = features_.points[j];
    const Eigen::Vector3d to_eye = eye - p;
    if (back_faces && !(features_.normals[j].dot(to_eye) > 0.0)) continue;
    // The incidence's, the cone's and the clear cone's distance, computed once: cos_incidence's
    // normalized() divides by this very norm (of the same squares), so c is its value bit for bit.
    const double distance = to_eye.norm();
    double c;
    if (distance > 0.0) {
      const Eigen::Vector3d unit = to_eye / distance;
      c = std::clamp(unit.dot(features_.normals[j]), -1.0, 1.0);
    } else {
      c = cos_incidence(eye, j);  // normalized() leaves a zero vector as it is: cos_incidence's own answer
    }
    if (!(c >= cos_max_incidence_)) continue;
    const Eigen::Vector3d to_p = -to_eye;  // p - eye, exactly
    if (cos_cone > -1.0 && !(to_p.dot(axis) >= cos_cone * distance)) continue;
    if (!(eye_above && p.z() > clear_above) && environment_.occluded(eye, p, options_.end_epsilon)) continue;
    cosine[j] = c;
    if (c > clear_cone_cos_[j] && distance <= clear_cone_reach_) {
      clear[j] = 1;  // inside the feature's clear cone: no walk
      continue;
    }
    candidates[open] = k;
    targets[open] = p;
    ++open;
  }
  b.blocked.resize(open);
  object_.occluded_from(eye, targets, open, options_.end_epsilon, b.blocked.data());
  for (std::size_t i = 0; i < open; ++i) clear[static_cast<std::size_t>(candidates[i])] = !b.blocked[i];
  indices.reserve(m);
  cosines.reserve(m);
  for (std::size_t k = 0; k < m; ++k) {
    if (!clear[k]) continue;
    indices.push_back(static_cast<int>(k));
    cosines.push_back(cosine[k]);
  }
}

bool Scene::sees_any(const Eigen::Vector3d& eye, const Camera& camera, const Eigen::Vector3d& axis,
                     double cos_cone) const {
  // clear_features' tests in its order, the image test before the lines of sight (the cheap first).
  for (int k : walk_order_) {
    const Eigen::Vector3d& p = features_.points[static_cast<std::size_t>(k)];
    if (!(cos_incidence(eye, static_cast<std::size_t>(k)) >= cos_max_incidence_)) continue;
    if (cos_cone > -1.0 && !((p - eye).dot(axis) >= cos_cone * (p - eye).norm())) continue;
    if (!in_view(camera, k)) continue;
    if (environment_.occluded(eye, p, options_.end_epsilon)) continue;
    std::uint8_t blocked = 0;
    object_.occluded_from(eye, &p, 1, options_.end_epsilon, &blocked);  // the batch's own walk
    if (!blocked) return true;
  }
  return false;
}

double Scene::incidence_angle(const Eigen::Vector3d& eye, int feature) const {
  check_point(eye, "eye");
  return incidence_from_cosine(cos_incidence(eye, feature_index(feature)));
}

void Scene::visibility(const Camera& camera, std::uint8_t* visible, double* incidence) const {
  const Eigen::Vector3d eye = camera.position();
  for (std::size_t k = 0; k < features_.points.size(); ++k) {
    const double c = cos_incidence(eye, k);
    incidence[k] = incidence_from_cosine(c);
    visible[k] = sees(camera, k, c);
  }
}

bool Scene::visible(const Camera& camera, int feature) const {
  const std::size_t k = feature_index(feature);
  return sees(camera, k, cos_incidence(camera.position(), k));
}

std::size_t Scene::feature_index(int feature) const {
  if (feature < 0 || feature >= features_.size()) {
    SENSORPLAN_THROW(InvalidArgument, "feature index ", feature, " out of range [0, ", features_.size(), ")");
  }
  return static_cast<std::size_t>(feature);
}

VisibilityMatrix Scene::visibility(const std::vector<Camera>& cameras, int threads) const {
  VisibilityMatrix out;
  out.cameras = static_cast<int>(cameras.size());
  out.features = features_.size();
  const auto m = static_cast<std::size_t>(out.features);
  out.visible.assign(cameras.size() * m, 0);
  out.incidence.assign(cameras.size() * m, 0.0);
  parallel_for(static_cast<long>(cameras.size()), threads, [&](long i, int) {
    const auto row = static_cast<std::size_t>(i) * m;
    visibility(cameras[static_cast<std::size_t>(i)], out.visible.data() + row, out.incidence.data() + row);
  });
  return out;
}

}  // namespace sensorplan
