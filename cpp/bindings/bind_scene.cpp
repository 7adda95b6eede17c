// Python bindings of scene.hpp: Scene, its visibility of features from cameras (poses (n, 4, 4),
// camera matrices (3, 3)); batch calls release the GIL.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <vector>

#include "bindings.hpp"
#include "geometry_args.hpp"
#include "sensorplan/camera.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/scene.hpp"

namespace py = pybind11;
using namespace py::literals;

namespace sensorplan::bindings {

namespace {

Intrinsics intrinsics_from(const Eigen::Matrix3d& K, int width, int height) {
  if (K(0, 1) != 0.0 || K(1, 0) != 0.0 || K(2, 0) != 0.0 || K(2, 1) != 0.0 || K(2, 2) != 1.0) {
    SENSORPLAN_THROW(InvalidArgument, "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]");
  }
  Intrinsics in{K(0, 0), K(1, 1), K(0, 2), K(1, 2), width, height};
  in.validate();
  return in;
}

std::vector<Camera> cameras_from(const DoubleArray& poses, const Intrinsics& intrinsics) {
  if (poses.ndim() != 3 || poses.shape(1) != 4 || poses.shape(2) != 4) {
    SENSORPLAN_THROW(InvalidArgument, "camera poses must have shape (n, 4, 4), got ndim ", poses.ndim());
  }
  std::vector<Camera> cameras;
  auto r = poses.unchecked<3>();
  for (py::ssize_t i = 0; i < poses.shape(0); ++i) {
    Eigen::Matrix4d m;
    for (int a = 0; a < 4; ++a) {
      for (int b = 0; b < 4; ++b) m(a, b) = r(i, a, b);
    }
    cameras.emplace_back(intrinsics, rigid_pose(m, "camera pose"));
  }
  return cameras;
}

// The (n, m) visibility matrix and incidence angles, computed without the GIL.
py::tuple visibility_arrays(const Scene& scene, const std::vector<Camera>& cameras, int threads) {
  VisibilityMatrix v;
  {
    py::gil_scoped_release release;
    v = scene.visibility(cameras, threads);
  }
  const std::vector<py::ssize_t> shape = {v.cameras, v.features};
  py::array_t<double> incidence(shape);
  std::copy(v.incidence.begin(), v.incidence.end(), incidence.mutable_data());
  return py::make_tuple(bool_array(v.visible, shape), incidence);
}

}  // namespace

void register_scene(py::module_& m) {
  py::class_<Scene>(m, "Scene", "The object, its features and the environment: visibility (paper §4.2).")
      .def(py::init([](Mesh object, Features features, const py::object& environment, double max_incidence,
                       double image_margin, double end_epsilon) {
             VisibilityOptions options{max_incidence, image_margin, end_epsilon};
             Environment env = environment.is_none() ? Environment() : environment.cast<Environment>();
             return Scene(std::move(object), std::move(features), std::move(env), options);
           }),
           "object"_a, "features"_a, "environment"_a = py::none(), "max_incidence"_a = 80.0, "image_margin"_a = 0.0,
           "end_epsilon"_a = 1e-4)
      .def_property_readonly("object", &Scene::object)
      .def_property_readonly("features", &Scene::features)
      .def_property_readonly("environment", &Scene::environment)
      .def_property_readonly("max_incidence", [](const Scene& s) { return s.options().max_incidence; })
      .def_property_readonly("image_margin", [](const Scene& s) { return s.options().image_margin; })
      .def_property_readonly("end_epsilon", [](const Scene& s) { return s.options().end_epsilon; })
      .def(
          "visibility",
          [](const Scene& s, const DoubleArray& poses, const Eigen::Matrix3d& K, int width, int height, int threads) {
            return visibility_arrays(s, cameras_from(poses, intrinsics_from(K, width, height)), threads);
          },
          "poses"_a, "K"_a, "width"_a, "height"_a, "threads"_a = 0,
          "Visibility of every feature from n cameras given by their (n, 4, 4) camera-to-world poses (OpenCV\n"
          "axes), camera matrix K (3, 3) and image size: a tuple of the (n, m) bool visibility matrix and\n"
          "the (n, m) incidence angles in degrees. Visible: incidence <= max_incidence, in front of the\n"
          "camera, inside the image with image_margin pixels to spare, line of sight clear of the object and\n"
          "the environment. In parallel, without the GIL.")
      .def(
          "visibility",
          [](const Scene& s, const std::vector<const Camera*>& cameras, int threads) {
            std::vector<Camera> owned;
            for (const Camera* camera : cameras) {
              if (camera == nullptr)
                SENSORPLAN_THROW(InvalidArgument, "cameras must be sensorplan.Camera objects, got None");
              owned.push_back(*camera);
            }
            return visibility_arrays(s, owned, threads);
          },
          "cameras"_a, "threads"_a = 0, "The same for a list of sensorplan.Camera.")
      .def(
          "occluded",
          [](const Scene& s, const DoubleArray& origins, const DoubleArray& targets, int threads) {
            return per_segment(origins, targets, threads,
                               [&](const Eigen::Vector3d& o, const Eigen::Vector3d& t) { return s.occluded(o, t); });
          },
          "origins"_a, "targets"_a, "threads"_a = 0,
          "(N,) bool: the segment is blocked by the object or the environment (target end excluded).")
      .def(
          "position_blocked",
          [](const Scene& s, const DoubleArray& points) {
            return per_point(points, [&](const Eigen::Vector3d& p) { return s.position_blocked(p); });
          },
          "points"_a, "(N,) bool: a camera cannot be there (inside the object, below the table, in an obstacle).");
}

}  // namespace sensorplan::bindings
