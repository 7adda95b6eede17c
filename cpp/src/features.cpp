#include "sensorplan/features.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

// Uniform double in [0, 1) from the top 53 bits, the same on every platform (unlike
// std::uniform_real_distribution, whose algorithm is implementation-defined).
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

Features::Features(std::vector<Eigen::Vector3d> points_in, std::vector<Eigen::Vector3d> normals_in,
                   const std::string& source)
    : points(std::move(points_in)), normals(std::move(normals_in)) {
  if (points.size() != normals.size()) {
    SENSORPLAN_THROW(InvalidArgument, source, ": ", points.size(), " feature points but ", normals.size(), " normals");
  }
  for (std::size_t j = 0; j < points.size(); ++j) {
    if (!points[j].allFinite() || !normals[j].allFinite()) {
      SENSORPLAN_THROW(InvalidArgument, source, ": feature ", j, " is not finite");
    }
    const double length = normals[j].norm();
    if (!(length > 1e-12)) SENSORPLAN_THROW(InvalidArgument, source, ": feature ", j, " has a zero normal");
    normals[j] /= length;
  }
}

Features Features::transformed(const Eigen::Isometry3d& pose) const {
  if (!pose.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "feature pose must be finite");
  Features out = *this;
  for (std::size_t j = 0; j < points.size(); ++j) {
    out.points[j] = pose * points[j];
    out.normals[j] = pose.linear() * normals[j];
  }
  return out;
}

Features Features::load_csv(const std::string& path) {
  std::ifstream in(path);
  if (!in.good()) SENSORPLAN_THROW(FileNotFound, "features file not found or unreadable: ", path);
  std::vector<Eigen::Vector3d> points, normals;
  std::string line;
  bool seen_row = false;
  for (int number = 1; std::getline(in, line); ++number) {
    const auto first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream fields(line);
    double x[6];
    int n = 0;
    while (n < 6 && fields >> x[n]) ++n;
    std::string rest;
    const bool parsed = n == 6 && !(fields >> rest);
    if (!parsed) {
      if (!seen_row && n == 0) {  // the header line
        seen_row = true;
        continue;
      }
      SENSORPLAN_THROW(ParseError, path, ":", number, ": expected 6 numbers x,y,z,nx,ny,nz");
    }
    seen_row = true;
    points.emplace_back(x[0], x[1], x[2]);
    normals.emplace_back(x[3], x[4], x[5]);
  }
  if (points.empty()) SENSORPLAN_THROW(ParseError, path, ": no features");
  try {
    return Features(std::move(points), std::move(normals), path);
  } catch (const InvalidArgument& e) {
    throw ParseError(e.what(), __FILE__, __LINE__);
  }
}

Features Features::sample(const Mesh& mesh, int count, double min_spacing, std::uint64_t seed,
                          const std::vector<std::uint8_t>& excluded) {
  if (count <= 0) SENSORPLAN_THROW(InvalidArgument, "feature count must be > 0, got ", count);
  if (!(min_spacing >= 0.0) || !std::isfinite(min_spacing)) {
    SENSORPLAN_THROW(InvalidArgument, "feature min_spacing must be >= 0, got ", min_spacing);
  }
  if (!excluded.empty() && excluded.size() != static_cast<std::size_t>(mesh.num_triangles())) {
    SENSORPLAN_THROW(InvalidArgument, mesh.source(), ": excluded faces: ", excluded.size(), " flags for ",
                     mesh.num_triangles(), " faces");
  }
  std::vector<double> cumulative(static_cast<std::size_t>(mesh.num_triangles()));
  double total = 0.0;
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const bool out = !excluded.empty() && excluded[static_cast<std::size_t>(f)];
    cumulative[static_cast<std::size_t>(f)] = total += out ? 0.0 : mesh.face_area(f);
  }
  if (!(total > 0.0)) SENSORPLAN_THROW(InvalidArgument, mesh.source(), ": no face left to sample features on");
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Vector3d> points, normals;
  const long max_tries = 1000L * count;
  for (long attempt = 0; attempt < max_tries && static_cast<int>(points.size()) < count; ++attempt) {
    const double pick = unit_uniform(rng) * total;
    const int f = static_cast<int>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    int face = std::min(f, mesh.num_triangles() - 1);
    // (a pick on the boundary of an excluded face's zero-width interval lands on the next face with area)
    while (!excluded.empty() && excluded[static_cast<std::size_t>(face)] && face + 1 < mesh.num_triangles()) ++face;
    while (!excluded.empty() && excluded[static_cast<std::size_t>(face)] && face > 0) --face;
    // Uniform on the triangle: sqrt of the first variate (Osada et al. 2002).
    const double r1 = std::sqrt(unit_uniform(rng)), r2 = unit_uniform(rng);
    const Eigen::Vector3i& t = mesh.faces()[static_cast<std::size_t>(face)];
    const auto& v = mesh.vertices();
    const Eigen::Vector3d p = (1.0 - r1) * v[t[0]] + r1 * (1.0 - r2) * v[t[1]] + r1 * r2 * v[t[2]];
    const bool too_close = std::any_of(points.begin(), points.end(),
                                       [&](const Eigen::Vector3d& q) { return (q - p).norm() < min_spacing; });
    if (too_close) continue;
    points.push_back(p);
    normals.push_back(mesh.face_normal(face));
  }
  if (static_cast<int>(points.size()) < count) {
    SENSORPLAN_THROW(InvalidArgument, mesh.source(), ": only ", points.size(), " of ", count,
                     " features fit at a spacing of ", min_spacing, " m");
  }
  return Features(std::move(points), std::move(normals), mesh.source());
}

namespace {

// Distance from p to the solid box (0 inside).
double box_distance(const Box& box, const Eigen::Vector3d& p) {
  const Eigen::Vector3d local = box.rotation.transpose() * (p - box.center);
  return (local.cwiseAbs() - 0.5 * box.size).cwiseMax(0.0).norm();
}

}  // namespace

std::vector<std::uint8_t> contact_faces(const Mesh& mesh, const Environment& environment, double tolerance) {
  if (!(std::isfinite(tolerance) && tolerance > 0.0))
    SENSORPLAN_THROW(InvalidArgument, "contact tolerance must be > 0, got ", tolerance);
  std::vector<const Box*> boxes;
  if (environment.table_box()) boxes.push_back(&*environment.table_box());
  for (const Box& b : environment.obstacles()) boxes.push_back(&b);
  const auto& v = mesh.vertices();
  std::vector<std::uint8_t> out(static_cast<std::size_t>(mesh.num_triangles()), 0);
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Eigen::Vector3i& t = mesh.faces()[static_cast<std::size_t>(f)];
    const Eigen::Vector3d& a = v[t[0]];
    const Eigen::Vector3d& b = v[t[1]];
    const Eigen::Vector3d& c = v[t[2]];
    const Eigen::Vector3d inward = (a + b + c) / 3.0 + 2.0 * tolerance * mesh.face_normal(f);
    bool contact = false;
    if (const auto& h = environment.table_height()) {  // the solid z < h
      const double top = *h + tolerance;
      contact = a.z() <= top && b.z() <= top && c.z() <= top && inward.z() < *h;
    }
    for (std::size_t k = 0; k < boxes.size() && !contact; ++k) {
      const Box& box = *boxes[k];
      contact = box_distance(box, a) <= tolerance && box_distance(box, b) <= tolerance &&
                box_distance(box, c) <= tolerance && box.contains(inward);
    }
    out[static_cast<std::size_t>(f)] = contact ? 1 : 0;
  }
  return out;
}

}  // namespace sensorplan
