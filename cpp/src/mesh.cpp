#include "sensorplan/mesh.hpp"

#include <assimp/config.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBB.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <sstream>
#include <string>

#include "detail/child_process.hpp"
#include "detail/line_of_sight.hpp"
#include "detail/sight_tree.hpp"
#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

using detail::check_point;
using detail::sight_segment;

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

}  // namespace

struct Mesh::Data {
  std::vector<Eigen::Vector3d> vertices;
  std::vector<Eigen::Vector3i> faces;
  int dropped = 0;
  std::string source;
  Eigen::AlignedBox3d bounds;
  std::shared_ptr<const fcl::BVHModel<fcl::OBBd>> bvh;
  std::unique_ptr<const detail::SightTree> sight;  // lines of sight through bvh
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
      SENSORPLAN_THROW(InvalidArgument, source, ": triangle ", f, " has a vertex index out of range [0, ", nv, "): (",
                       t.transpose(), ")");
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
  data->sight = std::make_unique<const detail::SightTree>(data->bvh, data->vertices, data->faces);
  data_ = std::move(data);
}

namespace {

// The primitive types a mesh's faces really have (a loader may claim others); a face of no vertex is
// refused.
void recount_primitive_types(aiMesh& mesh, const std::string& path) {
  unsigned types = 0;
  for (unsigned f = 0; f < mesh.mNumFaces; ++f) {
    const unsigned n = mesh.mFaces[f].mNumIndices;
    if (n == 0 || mesh.mFaces[f].mIndices == nullptr)
      SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: face ", f, " has no vertex");
    for (unsigned i = 0; i < n; ++i)
      if (mesh.mFaces[f].mIndices[i] >= mesh.mNumVertices)
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: face ", f, " names vertex ",
                         mesh.mFaces[f].mIndices[i], " of ", mesh.mNumVertices);
    types |= n == 1   ? aiPrimitiveType_POINT
             : n == 2 ? aiPrimitiveType_LINE
             : n == 3 ? aiPrimitiveType_TRIANGLE
                      : aiPrimitiveType_POLYGON;
  }
  mesh.mPrimitiveTypes = types;
}

// assimp 5.2 hangs, or grows its memory without bound, on some damaged files (found by
// benchmarks/fuzz_campaign.py): a PLY header with no end_header line, a COLLADA index or number list
// with a byte that is no part of a number. Such files are refused before assimp sees them.
void refuse_what_hangs_assimp(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  if (ext != ".ply" && ext != ".dae") return;
  std::ifstream in(path, std::ios::binary);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (ext == ".ply") {
    // end_header must be a line of its own (assimp hangs on one that ends another line).
    const size_t end_line = text.find("\nend_header");
    const size_t end = end_line == std::string::npos ? end_line : end_line + 1;
    const size_t body = end == std::string::npos ? end : text.find_first_not_of('\r', end + 10);
    if (end == std::string::npos || end > (1u << 16) || body == std::string::npos || text[body] != '\n')
      SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a PLY header with no end_header line");
    for (size_t i = 0; i < end; ++i) {
      const auto c = static_cast<unsigned char>(text[i]);
      if (c > 126 || (c < 32 && c != '\n' && c != '\r' && c != '\t'))
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a byte that is not text in the PLY header");
    }
    // Every header line is one of the PLY keywords', and an element is declared once: assimp writes
    // the faces of a second "element face" past the array it sized for the first (a heap overflow).
    std::vector<std::string> elements;
    for (size_t at = 0, line = 1; at < end; ++line) {
      const size_t eol = std::min(text.find('\n', at), end);
      std::string head = text.substr(at, eol - at);
      at = eol + 1;
      const size_t first = head.find_first_not_of(" \t\r");
      if (first == std::string::npos) continue;
      head = head.substr(first);
      const std::string word = head.substr(0, head.find_first_of(" \t\r"));
      if (line == 1
              ? word != "ply"
              : word != "format" && word != "comment" && word != "obj_info" && word != "element" && word != "property")
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: PLY header line ", line,
                         " is not a header line (\"", head.substr(0, 40), "\")");
      if (word == "element") {
        std::istringstream fields(head);
        std::string name;
        fields >> name >> name;
        if (std::find(elements.begin(), elements.end(), name) != elements.end())
          SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: PLY element \"", name.substr(0, 40),
                           "\" declared twice (header line ", line, ")");
        elements.push_back(name);
      }
    }
    if (text.find("format ascii") > end) return;  // binary
    // ASCII: numbers only, and integers (list lengths, indices) that fit an int: assimp loops over a
    // list length as large as it reads.
    size_t start = body + 1;
    for (size_t i = body + 1; i <= text.size(); ++i) {
      const auto c = i < text.size() ? static_cast<unsigned char>(text[i]) : ' ';
      if (std::isspace(c)) {
        const std::string token = text.substr(start, i - start);
        const size_t digits = token.find_first_not_of("+-");
        const bool integer = !token.empty() && digits <= 1 && digits < token.size() &&
                             token.find_first_not_of("0123456789", digits) == std::string::npos;
        if (integer && (token.size() > 10 || std::stoll(token) > std::numeric_limits<int>::max() ||
                        std::stoll(token) < std::numeric_limits<int>::min()))
          SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: PLY integer ", token.substr(0, 30),
                           " out of range (byte ", start, ")");
        start = i + 1;
      } else if (!(std::isdigit(c) || c == '.' || c == '-' || c == '+' || c == 'e' || c == 'E')) {
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: byte ", i, " (code ", static_cast<int>(c),
                         ") is no part of a number in an ASCII PLY");
      }
    }
    return;
  }
  // assimp asserts (an abort: Debian builds it with its assertions on) that the primitives it read
  // are the `count` of their element: a <triangles> or <polylist> has one <p> list holding all of
  // them, a <polygons> one <p> per polygon. The count is required (COLLADA 1.4 schema).
  for (const char* tag : {"<triangles", "<polylist", "<polygons"}) {
    const size_t len = std::strlen(tag);
    for (size_t at = text.find(tag); at != std::string::npos; at = text.find(tag, at + 1)) {
      if (at + len < text.size() && std::isalnum(static_cast<unsigned char>(text[at + len]))) continue;
      const size_t open = text.find('>', at);
      const size_t close = text.find(std::string("</") + (tag + 1), at);
      const std::string head = text.substr(at, open == std::string::npos ? open : open - at);
      const std::string inside = text.substr(at, close == std::string::npos ? close : close - at);
      const size_t q = head.find(" count=\"");
      const std::string count = q == std::string::npos ? "" : head.substr(q + 8, head.find('"', q + 8) - (q + 8));
      if (count.empty() || count.size() > 9 || count.find_first_not_of("0123456789") != std::string::npos)
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a COLLADA <", tag + 1,
                         "> element without a count=\"N\" (byte ", at, ")");
      long lists = 0;
      for (size_t p = inside.find("<p"); p != std::string::npos; p = inside.find("<p", p + 1)) {
        const char next = p + 2 < inside.size() ? inside[p + 2] : '\0';
        if (next == '>' || next == '/' || std::isspace(static_cast<unsigned char>(next))) ++lists;
      }
      const long primitives = std::stol(count);
      const bool polygons = std::string(tag) == "<polygons";
      if (polygons ? lists != primitives : primitives > 0 && lists != 1)
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a COLLADA <", tag + 1, " count=\"", count,
                         "\"> element with ", lists, " <p> lists (",
                         polygons ? "one per polygon" : "one holds all its primitives", ")");
    }
  }
  // Index lists (<p>, <vcount>, <int_array>) hold integers; <float_array> numbers, as many as its
  // count says (assimp reads past the array without a count, and loops on a non-integer index).
  for (const char* tag : {"<p>", "<p ", "<vcount", "<float_array", "<int_array"}) {
    const bool floats = std::string(tag) == "<float_array";
    for (size_t at = text.find(tag); at != std::string::npos; at = text.find(tag, at + 1)) {
      const size_t open = text.find('>', at);
      const size_t close = open == std::string::npos ? open : text.find('<', open);
      if (close == std::string::npos)
        SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: an unclosed ", tag, " element");
      long tokens = 0;
      for (size_t i = open + 1; i < close; ++i) {
        const auto c = static_cast<unsigned char>(text[i]);
        const bool space = std::isspace(c) != 0;
        if (!(std::isdigit(c) || space || c == '-' || (floats && (c == '.' || c == '+' || c == 'e' || c == 'E'))))
          SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: byte ", i, " (code ", static_cast<int>(c),
                           ") is no part of ", floats ? "a number" : "an integer", " in a COLLADA list");
        if (!space && (i == open + 1 || std::isspace(static_cast<unsigned char>(text[i - 1])))) ++tokens;
      }
      if (floats) {
        const std::string head = text.substr(at, open - at);
        const size_t q = head.find(" count=\"");
        const std::string stated = q == std::string::npos ? "" : head.substr(q + 8, head.find('"', q + 8) - (q + 8));
        if (stated != std::to_string(tokens))
          SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a COLLADA float_array of ", tokens,
                           " numbers without a count=\"", tokens, "\"");
      }
    }
  }
}

}  // namespace

namespace {

// What assimp read: the triangles of every mesh of the file, node transforms applied, as flat
// arrays (x y z per vertex, three indices per triangle) in a string, the bytes a child process
// sends back: the vertex count (8 bytes), the coordinates (doubles), the triangle count, the indices.
std::string read_with_assimp(const std::string& path) {
  Assimp::Importer importer;
  // Points and lines are dropped; node transforms (DAE) are baked into the vertices.
  importer.SetPropertyInteger(AI_CONFIG_PP_SBP_REMOVE, aiPrimitiveType_POINT | aiPrimitiveType_LINE);
  // assimp turns Z-up COLLADA files to Y-up by default; robot meshes (URDF, ROS) are Z-up as written.
  // The file's unit (<unit meter=...>) is still applied.
  importer.SetPropertyBool(AI_CONFIG_IMPORT_COLLADA_IGNORE_UP_DIRECTION, true);
  // Read and validate first, post-process after: Debian's assimp is built with its assertions on, and
  // a damaged file whose meshes claim polygons they do not have (PLY) aborts the process in
  // Triangulate. The primitive types are recomputed from the faces before the post-processing
  // (found by benchmarks/fuzz_campaign.py).
  const aiScene* scene = importer.ReadFile(path, aiProcess_ValidateDataStructure);
  if (scene != nullptr) {
    for (unsigned m = 0; m < scene->mNumMeshes; ++m) recount_primitive_types(*scene->mMeshes[m], path);
    scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                         aiProcess_SortByPType | aiProcess_PreTransformVertices);
  }
  if (scene == nullptr) SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: ", importer.GetErrorString());
  std::vector<double> xyz;
  std::vector<std::int32_t> triangles;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const auto base = static_cast<std::int32_t>(xyz.size() / 3);
    for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
      const aiVector3D& v = mesh->mVertices[i];
      xyz.insert(xyz.end(), {v.x, v.y, v.z});
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;
      for (int k = 0; k < 3; ++k) triangles.push_back(base + static_cast<std::int32_t>(face.mIndices[k]));
    }
  }
  std::string out;
  const auto put = [&out](const void* data, std::size_t bytes) { out.append(static_cast<const char*>(data), bytes); };
  const std::uint64_t nv = xyz.size() / 3, nf = triangles.size() / 3;
  out.reserve(16 + xyz.size() * sizeof(double) + triangles.size() * sizeof(std::int32_t));
  put(&nv, sizeof nv);
  put(xyz.data(), xyz.size() * sizeof(double));
  put(&nf, sizeof nf);
  put(triangles.data(), triangles.size() * sizeof(std::int32_t));
  return out;
}

// assimp's parsers run in a child process: one that dies on a damaged file (an assertion, a heap
// overflow: benchmarks/fuzz_campaign.py found both in assimp 5.2's PLY and COLLADA readers, past
// every check above) takes the child down, not the interpreter, and the load is refused.
std::string read_isolated(const std::string& path) {
  const detail::ChildOutcome o = detail::run_in_child([&path] { return read_with_assimp(path); });
  switch (o.status) {
    case detail::ChildOutcome::Status::Ok:
      return o.text;
    case detail::ChildOutcome::Status::Threw:
      if (o.kind == 'P') throw ParseError(o.text, __FILE__, __LINE__);
      SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: ", o.text);
    case detail::ChildOutcome::Status::Died:
      break;
  }
  SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: assimp's reader died on it in its process (", o.text,
                   ")");
}

}  // namespace

Mesh Mesh::load(const std::string& path, const Eigen::Vector3d& scale) {
  if (!std::ifstream(path).good()) SENSORPLAN_THROW(FileNotFound, "mesh file not found or unreadable: ", path);
  if (!scale.allFinite() || (scale.array() == 0.0).any()) {
    SENSORPLAN_THROW(InvalidArgument, path, ": mesh scale must be finite and non-zero, got (", scale.transpose(), ")");
  }
  refuse_what_hangs_assimp(path);
  const std::string arrays = read_isolated(path);
  std::uint64_t nv = 0, nf = 0;
  std::size_t at = 0;
  const auto get = [&](void* data, std::size_t bytes) {
    if (arrays.size() - at < bytes) SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a short reply");
    std::memcpy(data, arrays.data() + at, bytes);
    at += bytes;
  };
  get(&nv, sizeof nv);
  if (nv > (arrays.size() - at) / (3 * sizeof(double)))
    SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a short reply");
  std::vector<Eigen::Vector3d> vertices(nv);
  for (auto& v : vertices) {
    double c[3];
    get(c, sizeof c);
    v = scale.cwiseProduct(Eigen::Vector3d(c[0], c[1], c[2]));
  }
  get(&nf, sizeof nf);
  if (nf > (arrays.size() - at) / (3 * sizeof(std::int32_t)))
    SENSORPLAN_THROW(ParseError, path, ": cannot read the mesh: a short reply");
  std::vector<Eigen::Vector3i> faces(nf);
  for (auto& f : faces) {
    std::int32_t t[3];
    get(t, sizeof t);
    f = Eigen::Vector3i(t[0], t[1], t[2]);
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
std::shared_ptr<const fcl::CollisionGeometry<double>> Mesh::collision_geometry() const { return data_->bvh; }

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
  return sight && data_->sight->crosses(sight->first, sight->second);
}

void Mesh::occluded_from(const Eigen::Vector3d& origin, const Eigen::Vector3d* targets, std::size_t count,
                         double end_epsilon, std::uint8_t* blocked) const {
  check_point(origin, "line of sight origin");
  // The thread's own buffers, kept from call to call (the scene calls this once a camera position);
  // cross_from reads only the directions of the segments listed in `open`.
  thread_local std::vector<Eigen::Vector3d> directions;
  thread_local std::vector<int> open;
  if (directions.size() < count) directions.resize(count);
  open.clear();
  for (std::size_t k = 0; k < count; ++k) {
    check_point(targets[k], "line of sight target");
    blocked[k] = 0;
    // As occluded(): a segment whose box misses the mesh's box cannot cross it.
    const Eigen::AlignedBox3d segment_box(origin.cwiseMin(targets[k]), origin.cwiseMax(targets[k]));
    if (!segment_box.intersects(data_->bounds)) continue;
    const auto sight = sight_segment(origin, targets[k], end_epsilon);
    if (!sight) continue;
    directions[k] = sight->second;
    open.push_back(static_cast<int>(k));
  }
  data_->sight->cross_from(origin, directions.data(), open.data(), open.size(), blocked);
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
      if (ray_triangle(point, d, data_->vertices[t[0]], data_->vertices[t[1]], data_->vertices[t[2]]) > 0.0)
        ++crossings;
    }
    inside_votes += crossings % 2;
  }
  return inside_votes >= 2;
}

}  // namespace sensorplan
