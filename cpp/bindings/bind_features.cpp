// Python bindings of features.hpp: Features, as (N, 3) arrays of points and normals.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <string>

#include "bindings.hpp"
#include "geometry_args.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/features.hpp"
#include "sensorplan/mesh.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace sensorplan::bindings {

void register_features(py::module_& m) {
  py::class_<Features>(m, "Features", "Target features: points on the object with outward unit normals.")
      .def(py::init([](const DoubleArray& points, const DoubleArray& normals) {
             return Features(rows3<Eigen::Vector3d>(points, "points"), rows3<Eigen::Vector3d>(normals, "normals"));
           }),
           "points"_a, "normals"_a)
      .def_static(
          "load", [](const std::filesystem::path& path) { return Features::load_csv(path.string()); }, "path"_a)
      .def_static(
          "sample",
          [](const Mesh& mesh, int count, double min_spacing, std::uint64_t seed,
             const std::vector<bool>& exclude_faces) {
            const std::vector<std::uint8_t> excluded(exclude_faces.begin(), exclude_faces.end());
            return Features::sample(mesh, count, min_spacing, seed, excluded);
          },
          "mesh"_a, "count"_a, "min_spacing"_a, "seed"_a, "exclude_faces"_a = std::vector<bool>{},
          "`count` points area-weighted on the mesh, at least `min_spacing` m apart, with their faces'\n"
          "normals; the same for the same seed. `exclude_faces` (one flag per face, or empty) leaves faces\n"
          "out. ValueError if the spacing cannot be met.")
      .def_property_readonly("points", [](const Features& f) { return points_array(f.points); })
      .def_property_readonly("normals", [](const Features& f) { return points_array(f.normals); })
      .def(
          "transformed",
          [](const Features& f, const Eigen::Matrix4d& pose) { return f.transformed(rigid_pose(pose, "pose")); },
          "pose"_a)
      .def("__len__", &Features::size)
      .def("__repr__", [](const Features& f) { return "Features(" + std::to_string(f.size()) + ")"; });
  m.def(
      "contact_faces",
      [](const Mesh& mesh, const Environment& environment, double tolerance) {
        const std::vector<std::uint8_t> c = contact_faces(mesh, environment, tolerance);
        py::array_t<bool> out(static_cast<py::ssize_t>(c.size()));
        auto o = out.mutable_unchecked<1>();
        for (std::size_t f = 0; f < c.size(); ++f) o(static_cast<py::ssize_t>(f)) = c[f] != 0;
        return out;
      },
      "mesh"_a, "environment"_a, "tolerance"_a = kContactTolerance,
      "Per face of `mesh` (world frame): whether it rests on the table or an obstacle (every vertex within\n"
      "`tolerance` m of the solid and the outward normal pointing into it; features.hpp).");
}

}  // namespace sensorplan::bindings
