// Python bindings of environment.hpp: Box and Environment.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "geometry_args.hpp"
#include "sensorplan/environment.hpp"
#include "sensorplan/errors.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace sensorplan::bindings {

namespace {

std::optional<Box> optional_box(const py::object& b) {
  if (b.is_none()) return std::nullopt;
  return b.cast<Box>();
}

}  // namespace

void register_environment(py::module_& m) {
  py::class_<Box>(m, "Box", "An oriented box: centre, full side lengths, rotation (box to world).")
      .def(py::init([](const Eigen::Vector3d& center, const Eigen::Vector3d& size, const Eigen::Matrix3d& rotation) {
             return Box{center, size, rotation};
           }),
           "center"_a, "size"_a, "rotation"_a = Eigen::Matrix3d(Eigen::Matrix3d::Identity()))
      .def_readonly("center", &Box::center)
      .def_readonly("size", &Box::size)
      .def_readonly("rotation", &Box::rotation);

  py::class_<Environment>(m, "Environment", "A table (plane z = table_height, or a box) and box obstacles.")
      .def(py::init([](std::optional<double> table_height, const py::object& table_box, std::vector<Box> obstacles) {
             return Environment(table_height, optional_box(table_box), std::move(obstacles));
           }),
           "table_height"_a = py::none(), "table_box"_a = py::none(), "obstacles"_a = std::vector<Box>{})
      .def_property_readonly("table_height", &Environment::table_height)
      .def_property_readonly("table_box", &Environment::table_box)
      .def_property_readonly("obstacles", &Environment::obstacles)
      .def(
          "contains",
          [](const Environment& e, const DoubleArray& points) {
            return per_point(points, [&](const Eigen::Vector3d& p) { return e.contains(p); });
          },
          "points"_a)
      .def(
          "occluded",
          [](const Environment& e, const DoubleArray& origins, const DoubleArray& targets, double end_epsilon) {
            return per_segment(origins, targets, 1, [&](const Eigen::Vector3d& o, const Eigen::Vector3d& t) {
              return e.occluded(o, t, end_epsilon);
            });
          },
          "origins"_a, "targets"_a, "end_epsilon"_a = 1e-4);
}

}  // namespace sensorplan::bindings
