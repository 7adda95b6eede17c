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
      .def_static("sample", &Features::sample, "mesh"_a, "count"_a, "min_spacing"_a, "seed"_a,
                  "`count` points area-weighted on the mesh, at least `min_spacing` m apart, with their faces'\n"
                  "normals; the same for the same seed. ValueError if the spacing cannot be met.")
      .def_property_readonly("points", [](const Features& f) { return points_array(f.points); })
      .def_property_readonly("normals", [](const Features& f) { return points_array(f.normals); })
      .def(
          "transformed",
          [](const Features& f, const Eigen::Matrix4d& pose) { return f.transformed(rigid_pose(pose, "pose")); },
          "pose"_a)
      .def("__len__", &Features::size)
      .def("__repr__", [](const Features& f) { return "Features(" + std::to_string(f.size()) + ")"; });
}

}  // namespace sensorplan::bindings
