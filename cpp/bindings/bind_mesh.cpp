// Python bindings of mesh.hpp: Mesh. Arrays in and out are numpy (points (N, 3), poses (4, 4)); batch
// calls release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <string>

#include "bindings.hpp"
#include "geometry_args.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/mesh.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace sensorplan::bindings {

void register_mesh(py::module_& m) {
  py::class_<Mesh>(m, "Mesh", "A triangle mesh with its FCL bounding-volume hierarchy (metres).")
      .def(py::init([](const DoubleArray& vertices, const IndexArray& faces, const std::string& source) {
             return Mesh(rows3<Eigen::Vector3d>(vertices, "vertices"), rows3<Eigen::Vector3i>(faces, "faces"), source);
           }),
           "vertices"_a, "faces"_a, "source"_a = "<arrays>")
      .def_static(
          "load",
          [](const std::filesystem::path& path, const Eigen::Vector3d& scale) {
            return Mesh::load(path.string(), scale);
          },
          "path"_a, "scale"_a = Eigen::Vector3d(Eigen::Vector3d::Ones()),
          "Read a mesh file (STL, OBJ, PLY, DAE, ... via assimp), in metres; `scale` multiplies the coordinates.\n"
          "Raises FileNotFoundError, or ValueError naming the file.")
      .def_property_readonly("vertices", [](const Mesh& s) { return points_array(s.vertices()); })
      .def_property_readonly(
          "faces",
          [](const Mesh& s) {
            py::array_t<long long> out({static_cast<py::ssize_t>(s.num_triangles()), py::ssize_t{3}});
            auto w = out.mutable_unchecked<2>();
            for (int f = 0; f < s.num_triangles(); ++f) {
              for (int k = 0; k < 3; ++k) w(f, k) = s.faces()[static_cast<std::size_t>(f)][k];
            }
            return out;
          })
      .def_property_readonly("face_normals",
                             [](const Mesh& s) {
                               std::vector<Eigen::Vector3d> n;
                               for (int f = 0; f < s.num_triangles(); ++f) n.push_back(s.face_normal(f));
                               return points_array(n);
                             })
      .def_property_readonly("num_triangles", &Mesh::num_triangles)
      .def_property_readonly("dropped_degenerate", &Mesh::dropped_degenerate)
      .def_property_readonly("source", &Mesh::source)
      .def_property_readonly("surface_area", &Mesh::surface_area)
      .def_property_readonly("bounds", [](const Mesh& s) { return points_array({s.bounds().min(), s.bounds().max()}); })
      .def(
          "transformed",
          [](const Mesh& s, const Eigen::Matrix4d& pose) { return s.transformed(rigid_pose(pose, "pose")); }, "pose"_a)
      .def(
          "occluded",
          [](const Mesh& s, const DoubleArray& origins, const DoubleArray& targets, double end_epsilon, int threads) {
            return per_segment(origins, targets, threads, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& t) {
              return s.occluded(o, t, end_epsilon);
            });
          },
          "origins"_a, "targets"_a, "end_epsilon"_a = 1e-4, "threads"_a = 0,
          "(N,) bool: the segment origins[i] -> targets[i] crosses the mesh, its last `end_epsilon` metres at\n"
          "the target excluded (a target on the surface does not block itself). In parallel, without the GIL.")
      .def(
          "contains",
          [](const Mesh& s, const DoubleArray& points) {
            return per_point(points, [&](const Eigen::Vector3d& p) { return s.contains(p); });
          },
          "points"_a, "(N,) bool: the point is inside the closed surface (ray parity).")
      .def("__repr__", [](const Mesh& s) {
        std::ostringstream out;
        out << "Mesh('" << s.source() << "', " << s.vertices().size() << " vertices, " << s.num_triangles()
            << " triangles)";
        return out.str();
      });
}

}  // namespace sensorplan::bindings
