#include "sensorplan/scene.hpp"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cmath>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/halfspace.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/math/bv/OBB.h>
#include <fcl/narrowphase/collision.h>
#include <fstream>
#include <map>
#include <random>
#include <sstream>

#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan {

namespace {

using Geometry = fcl::CollisionGeometry<double>;
using GeometryPtr = std::shared_ptr<const Geometry>;

constexpr double kRadToDeg = 180.0 / M_PI;
bool collide(const Geometry& a, const Eigen::Isometry3d& tf_a, const Geometry& b, const Eigen::Isometry3d& tf_b) {
  // The libccd solver: FCL's own GJK (GST_INDEP) misses contacts of thin shapes (DESIGN §3).
  fcl::CollisionRequestd request(1, false);
  request.gjk_solver_type = fcl::GST_LIBCCD;
  fcl::CollisionResultd result;
  return fcl::collide(&a, tf_a, &b, tf_b, request, result) > 0;
}

void check_point(const Eigen::Vector3d& p, const char* what) {
  if (!p.allFinite()) SENSORPLAN_THROW(InvalidArgument, what, " must be finite, got (", p.transpose(), ")");
}

// Möller–Trumbore: distance along the ray to the triangle, or a negative number when missed.
double ray_triangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
                    const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a, p = d.cross(e2);
  const double det = e1.dot(p);
  if (std::abs(det) < 1e-300) return -1.0;
  const double inv = 1.0 / det;
  const Eigen::Vector3d s = o - a;
  const double u = s.dot(p) * inv;
  if (u < 0.0 || u > 1.0) return -1.0;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = d.dot(q) * inv;
  if (v < 0.0 || u + v > 1.0) return -1.0;
  return e2.dot(q) * inv;
}

// Margin of the line of sight's tests. A segment that passes within about this distance of the
// surface counts as blocked: grazing sight lines are given up rather than trusted, so rounding never
// lets a line of sight through the crack between two triangles.
constexpr double kSightMargin = 1e-6;

// Does the segment p + t d, t in [0, 1], meet the box (centre, axes as columns, half sizes) grown by
// kSightMargin? Slabs in the box's frame.
bool segment_meets_box(const Eigen::Vector3d& center, const Eigen::Matrix3d& axes, const Eigen::Vector3d& half,
                       const Eigen::Vector3d& p, const Eigen::Vector3d& d) {
  const Eigen::Vector3d o = axes.transpose() * (p - center);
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

// The segment origin -> target without its last end_epsilon metres, as p + t d; nullopt when
// nothing is left of it.
std::optional<std::pair<Eigen::Vector3d, Eigen::Vector3d>> sight_segment(const Eigen::Vector3d& origin,
                                                                         const Eigen::Vector3d& target,
                                                                         double end_epsilon) {
  const Eigen::Vector3d d = target - origin;
  const double length = d.norm();
  if (!(length - end_epsilon > 0.0)) return std::nullopt;
  return std::make_pair(origin, d * ((length - end_epsilon) / length));
}

// Möller–Trumbore for a segment, with the triangle grown by a relative kSightMargin in its
// barycentric coordinates and the segment's ends by kSightMargin of its length.
bool segment_meets_triangle(const Eigen::Vector3d& o, const Eigen::Vector3d& d, const Eigen::Vector3d& a,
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

// Does the segment p + t d, t in [0, 1], cross a triangle of the mesh? A walk down FCL's own
// bounding-volume tree with a slab test per box and an exact test per leaf triangle. FCL offers no
// segment query; standing the segment in as a thin capsule spent ~80% of the planner's line-of-sight
// time in FCL's 15-axis box-box tests (perf), where a segment needs only three slabs.
bool segment_crosses(const fcl::BVHModel<fcl::OBBd>& bvh, const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<Eigen::Vector3i>& faces, const Eigen::Vector3d& p, const Eigen::Vector3d& d,
                     int node_index = 0) {
  const fcl::BVNode<fcl::OBBd>& node = bvh.getBV(node_index);
  if (!segment_meets_box(node.bv.To, node.bv.axis, node.bv.extent, p, d)) return false;
  if (node.isLeaf()) {
    const Eigen::Vector3i& t = faces[static_cast<std::size_t>(node.primitiveId())];
    return segment_meets_triangle(p, d, vertices[t[0]], vertices[t[1]], vertices[t[2]]);
  }
  return segment_crosses(bvh, vertices, faces, p, d, node.leftChild()) ||
         segment_crosses(bvh, vertices, faces, p, d, node.rightChild());
}

template <typename Shape>
GeometryPtr make_shape(Shape shape) {
  auto g = std::make_shared<Shape>(std::move(shape));
  g->computeLocalAABB();
  return g;
}

// Uniform double in [0, 1) from the top 53 bits, the same on every platform (unlike
// std::uniform_real_distribution, whose algorithm is implementation-defined).
double unit_uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

// ---------------------------------------------------------------------------------------------- Mesh

struct Mesh::Data {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  int dropped = 0;
  std::string source;
  Eigen::AlignedBox3d bounds;
  std::shared_ptr<const fcl::BVHModel<fcl::OBBd>> bvh;
};

namespace {

// The faces that are triangles: indices in range (else an error), degenerate ones dropped and counted.
std::vector<Eigen::Vector3i> proper_faces(const std::vector<Eigen::Vector3d>& vertices,
                                          const std::vector<Eigen::Vector3i>& faces, const std::string& source,
                                          int& dropped) {
  const int nv = static_cast<int>(vertices.size());
  std::vector<Eigen::Vector3i> kept;
  kept.reserve(faces.size());
  for (std::size_t f = 0; f < faces.size(); ++f) {
    const Eigen::Vector3i& t = faces[f];
    if ((t.array() < 0).any() || (t.array() >= nv).any()) {
      SENSORPLAN_THROW(InvalidArgument, source, ": triangle ", f, " has a vertex index out of range [0, ", nv,
                       "): (", t.transpose(), ")");
    }
    const Eigen::Vector3d &a = vertices[t[0]], &b = vertices[t[1]], &c = vertices[t[2]];
    const double longest = std::max({(b - a).squaredNorm(), (c - b).squaredNorm(), (a - c).squaredNorm()});
    // Degenerate when the sine of the smallest angle is negligible: such slivers make FCL's
    // narrow phase ~100x slower (DESIGN §3) and carry no surface.
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2] || !((b - a).cross(c - a).norm() > 1e-10 * longest)) {
      ++dropped;
      continue;
    }
    kept.push_back(t);
  }
  return kept;
}

std::shared_ptr<const fcl::BVHModel<fcl::OBBd>> build_bvh(const std::vector<Eigen::Vector3d>& vertices,
                                          const std::vector<Eigen::Vector3i>& faces) {
  auto bvh = std::make_shared<fcl::BVHModel<fcl::OBBd>>();
  std::vector<fcl::Triangle> triangles;
  triangles.reserve(faces.size());
  for (const auto& t : faces) triangles.emplace_back(t[0], t[1], t[2]);
  bvh->beginModel(static_cast<int>(triangles.size()), static_cast<int>(vertices.size()));
  bvh->addSubModel(vertices, triangles);
  bvh->endModel();
  bvh->computeLocalAABB();
  return bvh;
}

}  // namespace

Mesh::Mesh(std::vector<Eigen::Vector3d> vertices, std::vector<Eigen::Vector3i> faces, const std::string& source) {
  if (vertices.empty() || faces.empty()) {
    SENSORPLAN_THROW(InvalidArgument, source, ": the mesh is empty (", vertices.size(), " vertices, ", faces.size(),
                     " triangles)");
  }
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    if (!vertices[i].allFinite()) {
      SENSORPLAN_THROW(InvalidArgument, source, ": vertex ", i, " is not finite (", vertices[i].transpose(), ")");
    }
  }
  auto data = std::make_shared<Data>();
  data->source = source;
  data->faces = proper_faces(vertices, faces, source, data->dropped);
  if (data->faces.empty()) {
    SENSORPLAN_THROW(InvalidArgument, source, ": all ", faces.size(), " triangles are degenerate");
  }
  data->vertices = std::move(vertices);
  data->bounds.setEmpty();
  for (const auto& v : data->vertices) data->bounds.extend(v);
  data->bvh = build_bvh(data->vertices, data->faces);
  data_ = std::move(data);
}

Mesh Mesh::load(const std::string& path, const Eigen::Vector3d& scale) {
  if (!std::ifstream(path).good()) SENSORPLAN_THROW(FileNotFound, "mesh file not found or unreadable: ", path);
  if (!scale.allFinite() || (scale.array() == 0.0).any()) {
    SENSORPLAN_THROW(InvalidArgument, path, ": mesh scale must be finite and non-zero, got (", scale.transpose(), ")");
  }
  Assimp::Importer importer;
  // Points and lines are dropped; node transforms (DAE) are baked into the vertices.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // assimp turns Z-up COLLADA files to Y-up by default; robot meshes (URDF, ROS) are Z-up as written.
  // The file's unit (<unit meter=...>) is still applied.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  const aiScene* scene = importer.ReadFile(
      path, aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType |
                aiProcess_PreTransformVertices);
  if (scene == nullptr) SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: ", importer.GetErrorString());
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const int base = static_cast<int>(vertices.size());
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      vertices.emplace_back(scale.cwiseProduct(Eigen::Vector3d(v.x, v.y, v.z)));
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      faces.emplace_back(base + static_cast<int>(face.mIndices[0]), base + static_cast<int>(face.mIndices[1]),
                         base + static_cast<int>(face.mIndices[2]));
    }
  }
  Mesh mesh(std::move(vertices), std::move(faces), path);
  // A negative scale mirrors the mesh; flip the winding so normals stay outward.
  if (scale.prod() < 0.0) {
    std::vector<Eigen::Vector3i> flipped = mesh.faces();
    for (auto& t : flipped) std::swap(t[1], t[2]);
    return Mesh(mesh.vertices(), std::move(flipped), path);
  }
  return mesh;
}

const std::vector<Eigen::Vector3d>& Mesh::vertices() const { return data_->vertices; }
const std::vector<Eigen::Vector3i>& Mesh::faces() const { return data_->faces; }
int Mesh::dropped_degenerate() const { return data_->dropped; }
const std::string& Mesh::source() const { return data_->source; }
Eigen::AlignedBox3d Mesh::bounds() const { return data_->bounds; }
std::shared_ptr<const Geometry> Mesh::collision_geometry() const { return data_->bvh; }

Eigen::Vector3d Mesh::face_normal(int face) const {
  const Eigen::Vector3i& t = data_->faces.at(static_cast<std::size_t>(face));
  const auto& v = data_->vertices;
  return (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]).normalized();
}

double Mesh::face_area(int face) const {
  const Eigen::Vector3i& t = data_->faces.at(static_cast<std::size_t>(face));
  const auto& v = data_->vertices;
  return 0.5 * (v[t[1]] - v[t[0]]).cross(v[t[2]] - v[t[0]]).norm();
}

double Mesh::surface_area() const {
  double area = 0.0;
  for (int f = 0; f < num_triangles(); ++f) area += face_area(f);
  return area;
}

Mesh Mesh::transformed(const Eigen::Isometry3d& pose) const {
  if (!pose.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "mesh pose must be finite");
  std::vector<Eigen::Vector3d> moved;
  moved.reserve(data_->vertices.size());
  for (const auto& v : data_->vertices) moved.push_back(pose * v);
  return Mesh(std::move(moved), data_->faces, data_->source);
}

bool Mesh::occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double end_epsilon) const {
  check_point(origin, "line of sight origin");
  check_point(target, "line of sight target");
  // Cheap rejection: a segment whose box misses the mesh's box cannot cross it.
  Eigen::AlignedBox3d segment_box(origin.cwiseMin(target), origin.cwiseMax(target));
  if (!segment_box.intersects(data_->bounds)) return false;
  const auto sight = sight_segment(origin, target, end_epsilon);
  return sight && segment_crosses(*data_->bvh, data_->vertices, data_->faces, sight->first, sight->second);
}

bool Mesh::contains(const Eigen::Vector3d& point) const {
  check_point(point, "point");
  if (!data_->bounds.contains(point)) return false;
  // Directions far from the axes and from each other: an axis-aligned part's edges and vertices are
  // hit exactly only by accident, and a vote of three rays outvotes such an accident.
  static const Eigen::Vector3d directions[3] = {Eigen::Vector3d(0.5741, 0.4313, 0.6960).normalized(),
                                                Eigen::Vector3d(-0.3172, 0.8537, -0.4130).normalized(),
                                                Eigen::Vector3d(0.7071, -0.5523, -0.4418).normalized()};
  int inside_votes = 0;
  for (const auto& d : directions) {
    int crossings = 0;
    for (const auto& t : data_->faces) {
      if (ray_triangle(point, d, data_->vertices[t[0]], data_->vertices[t[1]], data_->vertices[t[2]]) > 0.0) ++crossings;
    }
    inside_votes += crossings % 2;
  }
  return inside_votes >= 2;
}

// ------------------------------------------------------------------------------------------ Features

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

Features Features::sample(const Mesh& mesh, int count, double min_spacing, std::uint64_t seed) {
  if (count <= 0) SENSORPLAN_THROW(InvalidArgument, "feature count must be > 0, got ", count);
  if (!(min_spacing >= 0.0) || !std::isfinite(min_spacing)) {
    SENSORPLAN_THROW(InvalidArgument, "feature min_spacing must be >= 0, got ", min_spacing);
  }
  std::vector<double> cumulative(static_cast<std::size_t>(mesh.num_triangles()));
  double total = 0.0;
  for (int f = 0; f < mesh.num_triangles(); ++f) cumulative[static_cast<std::size_t>(f)] = total += mesh.face_area(f);
  std::mt19937_64 rng(seed);
  std::vector<Eigen::Vector3d> points, normals;
  const long max_tries = 1000L * count;
  for (long attempt = 0; attempt < max_tries && static_cast<int>(points.size()) < count; ++attempt) {
    const double pick = unit_uniform(rng) * total;
    const int f = static_cast<int>(std::upper_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin());
    const int face = std::min(f, mesh.num_triangles() - 1);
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

// --------------------------------------------------------------------------------------- Environment

bool Box::contains(const Eigen::Vector3d& p) const {
  const Eigen::Vector3d local = rotation.transpose() * (p - center);
  return (local.cwiseAbs().array() <= 0.5 * size.array()).all();
}

namespace {
void check_box(const Box& box, const std::string& name) {
  if (!box.center.allFinite() || !box.size.allFinite() || !(box.size.array() > 0.0).all()) {
    SENSORPLAN_THROW(InvalidArgument, name, ": box centre must be finite and sizes > 0, got centre (",
                     box.center.transpose(), "), size (", box.size.transpose(), ")");
  }
  const Eigen::Matrix3d& R = box.rotation;
  if (!R.allFinite() || !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0.0) {
    SENSORPLAN_THROW(InvalidArgument, name, ": box rotation is not a rotation matrix");
  }
}

Environment::Solid box_solid(const Box& box, bool is_table, const std::string& name) {
  check_box(box, name);
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() = box.rotation;
  pose.translation() = box.center;
  return {make_shape(fcl::Boxd(box.size)), pose, is_table, name};
}
}  // namespace

Environment::Environment(std::optional<double> table_height, std::optional<Box> table_box, std::vector<Box> obstacles)
    : table_height_(table_height), table_box_(std::move(table_box)), obstacles_(std::move(obstacles)) {
  if (table_height_ && table_box_) SENSORPLAN_THROW(InvalidArgument, "environment: a table plane or a table box, not both");
  if (table_height_) {
    if (!std::isfinite(*table_height_)) SENSORPLAN_THROW(InvalidArgument, "environment: table height must be finite");
    // FCL's half space is {x : n.x <= d}: the solid below the table top.
    solids_.push_back({make_shape(fcl::Halfspaced(Eigen::Vector3d::UnitZ(), *table_height_)),
                       Eigen::Isometry3d::Identity(), true, "table"});
  }
  if (table_box_) solids_.push_back(box_solid(*table_box_, true, "table"));
  for (std::size_t k = 0; k < obstacles_.size(); ++k) {
    solids_.push_back(box_solid(obstacles_[k], false, "obstacle " + std::to_string(k)));
  }
}

bool Environment::contains(const Eigen::Vector3d& p) const {
  if (table_height_ && p.z() < *table_height_) return true;
  if (table_box_ && table_box_->contains(p)) return true;
  return std::any_of(obstacles_.begin(), obstacles_.end(), [&](const Box& b) { return b.contains(p); });
}

bool Environment::occluded(const Eigen::Vector3d& origin, const Eigen::Vector3d& target, double end_epsilon) const {
  const auto sight = sight_segment(origin, target, end_epsilon);
  if (!sight) return false;
  const auto& [p, d] = *sight;
  // Exact tests of the segment against the plane and the boxes, with the same margin as the mesh's.
  if (table_height_ && std::min(p.z(), p.z() + d.z()) < *table_height_ + kSightMargin) return true;
  const auto crosses = [&](const Box& b) { return segment_meets_box(b.center, b.rotation, 0.5 * b.size, p, d); };
  return (table_box_ && crosses(*table_box_)) || std::any_of(obstacles_.begin(), obstacles_.end(), crosses);
}

// --------------------------------------------------------------------------------------------- Scene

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
  for (std::size_t k = 0; k < features_.points.size(); ++k) {
    const double c = cos_incidence(eye, k);
    incidence[k] = std::acos(c) * kRadToDeg;
    clear[k] = c >= cos_max_incidence_ && !occluded(eye, features_.points[k]);
  }
}

double Scene::incidence_angle(const Eigen::Vector3d& eye, int feature) const {
  check_point(eye, "eye");
  return std::acos(cos_incidence(eye, feature_index(feature))) * kRadToDeg;
}

void Scene::visibility(const Camera& camera, std::uint8_t* visible, double* incidence) const {
  const Eigen::Vector3d eye = camera.position();
  for (std::size_t k = 0; k < features_.points.size(); ++k) {
    const double c = cos_incidence(eye, k);
    incidence[k] = std::acos(c) * kRadToDeg;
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

// ------------------------------------------------------------------------------------ RobotCollision

namespace {
GeometryPtr shape_geometry(const CollisionShape& s, std::map<std::string, GeometryPtr>& mesh_cache) {
  const auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  const auto bad = [&](const char* what) {
    SENSORPLAN_THROW(InvalidArgument, "collision shape of link '", s.link_name, "': ", what, ", got (",
                     s.size.transpose(), ")");
  };
  switch (s.kind) {
    case CollisionShape::Kind::Box:
      if (!(positive(s.size.x()) && positive(s.size.y()) && positive(s.size.z()))) bad("box sizes must be > 0");
      return make_shape(fcl::Boxd(s.size));
    case CollisionShape::Kind::Cylinder:
      if (!(positive(s.size.x()) && positive(s.size.y()))) bad("cylinder radius and length must be > 0");
      return make_shape(fcl::Cylinderd(s.size.x(), s.size.y()));
    case CollisionShape::Kind::Sphere:
      if (!positive(s.size.x())) bad("sphere radius must be > 0");
      return make_shape(fcl::Sphered(s.size.x()));
    case CollisionShape::Kind::Mesh: {
      std::ostringstream key;
      key.precision(17);
      key << s.mesh_path << '|' << s.size.transpose();
      auto& cached = mesh_cache[key.str()];
      if (!cached) cached = Mesh::load(s.mesh_path, s.size).collision_geometry();
      return cached;
    }
  }
  bad("unknown kind");
  return nullptr;
}
}  // namespace

RobotCollision::RobotCollision(const std::vector<CollisionShape>& shapes, int num_links, const Scene& scene,
                               const Eigen::Isometry3d& base_pose, const RobotCollisionOptions& options)
    : num_links_(num_links), base_pose_(base_pose), object_(scene.object()), environment_(scene.environment()) {
  if (num_links <= 0) SENSORPLAN_THROW(InvalidArgument, "robot collision: num_links must be > 0, got ", num_links);
  if (!base_pose.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "robot base pose must be finite");
  std::map<std::string, GeometryPtr> mesh_cache;
  for (const auto& s : shapes) {
    if (s.link < 0 || s.link >= num_links) {
      SENSORPLAN_THROW(InvalidArgument, "collision shape of link '", s.link_name, "': link index ", s.link,
                       " out of range [0, ", num_links, ")");
    }
    if (!s.origin.matrix().allFinite()) {
      SENSORPLAN_THROW(InvalidArgument, "collision shape of link '", s.link_name, "': origin must be finite");
    }
    const bool may_touch = std::find(options.table_contact_links.begin(), options.table_contact_links.end(),
                                     s.link) != options.table_contact_links.end();
    shapes_.push_back({shape_geometry(s, mesh_cache), s.origin, s.link, may_touch, s.link_name});
  }
}

RobotCollision::RobotCollision(const Robot& robot, const Scene& scene, const Eigen::Isometry3d& base_pose,
                               const RobotCollisionOptions& options)
    : RobotCollision(robot.collision_shapes(), static_cast<int>(robot.link_names().size()), scene, base_pose,
                     options) {}

std::optional<RobotContact> RobotCollision::first_contact(const std::vector<Eigen::Isometry3d>& link_frames) const {
  if (static_cast<int>(link_frames.size()) != num_links_) {
    SENSORPLAN_THROW(InvalidArgument, "robot collision: expected ", num_links_, " link frames, got ",
                     link_frames.size());
  }
  const Geometry& object = *object_.collision_geometry();
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const Shape& s = shapes_[k];
    const Eigen::Isometry3d pose = base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin;
    if (collide(*s.geometry, pose, object, Eigen::Isometry3d::Identity())) {
      return RobotContact{static_cast<int>(k), s.link_name, "object"};
    }
    for (const auto& solid : environment_.solids()) {
      if (solid.is_table && s.may_touch_table) continue;
      if (collide(*s.geometry, pose, *solid.geometry, solid.pose)) {
        return RobotContact{static_cast<int>(k), s.link_name, solid.name};
      }
    }
  }
  // FCL reports surface crossings only: a shape wholly inside the object touches none of its
  // triangles. Its origin inside the object's box is rare, so the parity test costs little overall.
  for (std::size_t k = 0; k < shapes_.size(); ++k) {
    const Shape& s = shapes_[k];
    const Eigen::Vector3d centre = base_pose_ * link_frames[static_cast<std::size_t>(s.link)] * s.origin.translation();
    if (object_.contains(centre)) return RobotContact{static_cast<int>(k), s.link_name, "object"};
  }
  return std::nullopt;
}

bool RobotCollision::in_collision(const std::vector<Eigen::Isometry3d>& link_frames) const {
  return first_contact(link_frames).has_value();
}

}  // namespace sensorplan
