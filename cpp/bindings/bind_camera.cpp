// Python side of camera.hpp: sp.Camera(K, pose, width, height), sp.Intrinsics, sp.look_at_pose,
// sp.viewing_sphere_point.
#include <pybind11/eigen.h>

#include <limits>
#include <sstream>

#include "array_args.hpp"
#include "bindings.hpp"
#include "sensorplan/camera.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Intrinsics intrinsics_from_matrix(const Eigen::Matrix3d& k, int width, int height) {
  if (k(0, 1) != 0.0 || k(1, 0) != 0.0 || k(2, 0) != 0.0 || k(2, 1) != 0.0 || k(2, 2) != 1.0) {
    SENSORPLAN_THROW(InvalidArgument, "K must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]] (no skew, last row 0 0 1)");
  }
  Intrinsics intrinsics{k(0, 0), k(1, 1), k(0, 2), k(1, 2), width, height};
  intrinsics.validate();
  return intrinsics;
}

Eigen::Isometry3d isometry_from_matrix(const Eigen::Matrix4d& m) {
  if (m.row(3) != Eigen::RowVector4d(0.0, 0.0, 0.0, 1.0)) {
    SENSORPLAN_THROW(InvalidArgument, "pose must be a 4x4 rigid transform with last row 0 0 0 1");
  }
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.matrix() = m;
  return pose;
}

Eigen::Matrix3d intrinsic_matrix(const Intrinsics& k) {
  Eigen::Matrix3d m;
  m << k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0;
  return m;
}

// Applies `f(camera, point, out)` to each row of points; rows behind the camera give NaN.
template <typename F>
py::array_t<double> per_point(const Camera& camera, const py::handle& points, std::vector<py::ssize_t> per_row, F&& f) {
  const Rows rows = rows_of(points, 3, "points");
  py::array_t<double> out = rows.output<double>(per_row);
  py::ssize_t width = 1;
  for (py::ssize_t w : per_row) width *= w;
  double* data = out.mutable_data();
  for (py::ssize_t i = 0; i < rows.count; ++i) {
    const Eigen::Vector3d p = Eigen::Map<const Eigen::Vector3d>(rows.row(i, 3));
    double* row_out = data + i * width;
    if (camera.depth(p) > 0.0) {
      f(p, row_out);
    } else {
      std::fill(row_out, row_out + width, kNaN);
    }
  }
  return out;
}

}  // namespace

void register_camera(py::module_& m) {
  py::class_<Intrinsics>(m, "Intrinsics",
                         "Pinhole intrinsics: focal lengths and principal point in pixels, image size.")
      .def(py::init([](double fx, double fy, double cx, double cy, int width, int height) {
             Intrinsics k{fx, fy, cx, cy, width, height};
             k.validate();
             return k;
           }),
           py::arg("fx") = 800.0, py::arg("fy") = 800.0, py::arg("cx") = 320.0, py::arg("cy") = 240.0,
           py::arg("width") = 640, py::arg("height") = 480)
      .def_readonly("fx", &Intrinsics::fx)
      .def_readonly("fy", &Intrinsics::fy)
      .def_readonly("cx", &Intrinsics::cx)
      .def_readonly("cy", &Intrinsics::cy)
      .def_readonly("width", &Intrinsics::width)
      .def_readonly("height", &Intrinsics::height)
      .def_property_readonly("K", &intrinsic_matrix, "The 3x3 intrinsic matrix.")
      .def("__repr__", [](const Intrinsics& k) {
        std::ostringstream out;
        out << "Intrinsics(fx=" << k.fx << ", fy=" << k.fy << ", cx=" << k.cx << ", cy=" << k.cy
            << ", width=" << k.width << ", height=" << k.height << ")";
        return out.str();
      });

  py::class_<Camera>(m, "Camera", R"doc(
A pinhole camera (no distortion) at a pose.

Parameters
----------
K : (3, 3) array
    Intrinsic matrix [[fx, 0, cx], [0, fy, cy], [0, 0, 1]], in pixels.
pose : (4, 4) array
    Camera-to-world rigid transform, OpenCV axes: z along the optical axis, x right, y down in the
    image. Translation in metres.
width, height : int
    Image size in pixels.
)doc")
      .def(py::init([](const py::handle& k, const py::handle& pose, int width, int height) {
             return Camera(intrinsics_from_matrix(fixed_matrix<3, 3>(k, "K"), width, height),
                           isometry_from_matrix(fixed_matrix<4, 4>(pose, "pose")));
           }),
           py::arg("K"), py::arg("pose"), py::arg("width"), py::arg("height"))
      .def(py::init([](const Intrinsics& intrinsics, const py::handle& pose) {
             return Camera(intrinsics, isometry_from_matrix(fixed_matrix<4, 4>(pose, "pose")));
           }),
           py::arg("intrinsics"), py::arg("pose"), "A camera from Intrinsics and a 4x4 camera-to-world pose.")
      .def_property_readonly("intrinsics", &Camera::intrinsics)
      .def_property_readonly("K", [](const Camera& c) { return intrinsic_matrix(c.intrinsics()); })
      .def_property_readonly(
          "pose", [](const Camera& c) { return Eigen::Matrix4d(c.pose().matrix()); }, "The 4x4 camera-to-world pose.")
      .def_property_readonly("width", [](const Camera& c) { return c.intrinsics().width; })
      .def_property_readonly("height", [](const Camera& c) { return c.intrinsics().height; })
      .def_property_readonly("position", &Camera::position, "The optical centre in world coordinates (3,).")
      .def_property_readonly("optical_axis", &Camera::optical_axis, "The unit viewing direction (camera z) (3,).")
      .def(
          "project",
          [](const Camera& c, const py::handle& points) {
            return per_point(c, points, {2}, [&](const Eigen::Vector3d& p, double* out) {
              Eigen::Map<Eigen::Vector2d> uv(out);
              uv = c.project(p);
            });
          },
          py::arg("points"),
          "Pixel coordinates (u, v) of world points (3,) -> (2,) or (N, 3) -> (N, 2); NaN for points "
          "not in front of the camera.")
      .def(
          "projection_jacobian",
          [](const Camera& c, const py::handle& points) {
            return per_point(c, points, {2, 3}, [&](const Eigen::Vector3d& p, double* out) {
              Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> jacobian(out);
              jacobian = c.projection_jacobian(p);
            });
          },
          py::arg("points"),
          "d(u, v)/d(point), the 2x3 Jacobian of the projection: (3,) -> (2, 3) or (N, 3) -> (N, 2, 3); "
          "NaN for points not in front of the camera.")
      .def(
          "depth",
          [](const Camera& c, const py::handle& points) -> py::object {
            const Rows rows = rows_of(points, 3, "points");
            py::array_t<double> out = rows.output<double>({});
            for (py::ssize_t i = 0; i < rows.count; ++i) {
              out.mutable_data()[i] = c.depth(Eigen::Map<const Eigen::Vector3d>(rows.row(i, 3)));
            }
            if (rows.single) return py::float_(out.data()[0]);
            return std::move(out);
          },
          py::arg("points"), "Depth along the optical axis (> 0 in front): (3,) -> float or (N, 3) -> (N,).")
      .def(
          "in_image",
          [](const Camera& c, const py::handle& pixels, double margin) -> py::object {
            const Rows rows = rows_of(pixels, 2, "pixels");
            py::array_t<bool> out = rows.output<bool>({});
            for (py::ssize_t i = 0; i < rows.count; ++i) {
              out.mutable_data()[i] = c.in_image(Eigen::Map<const Eigen::Vector2d>(rows.row(i, 2)), margin);
            }
            if (rows.single) return py::bool_(out.data()[0]);
            return std::move(out);
          },
          py::arg("pixels"), py::arg("margin") = 0.0,
          "Whether pixels lie in the image with `margin` pixels to spare: (2,) -> bool or (N, 2) -> (N,).")
      .def("__repr__", [](const Camera& c) {
        std::ostringstream out;
        const Eigen::Vector3d p = c.position(), z = c.optical_axis();
        out << "Camera(position=[" << p.x() << ", " << p.y() << ", " << p.z() << "], optical_axis=[" << z.x() << ", "
            << z.y() << ", " << z.z() << "], " << c.intrinsics().width << "x" << c.intrinsics().height << ")";
        return out.str();
      });

  m.def(
      "viewing_sphere_point",
      [](double alpha, double beta, const py::handle& center, double radius) {
        return viewing_sphere_point(alpha, beta, fixed_matrix<3, 1>(center, "center"), radius);
      },
      py::arg("alpha"), py::arg("beta"), py::arg("center"), py::arg("radius"),
      "The point of the viewing sphere at azimuth alpha (about world z, from +x) and elevation beta above "
      "the equator, both in degrees: center + radius (cos b cos a, cos b sin a, sin b).");
  m.def(
      "look_at_pose",
      [](double alpha, double beta, const py::handle& center, double radius) {
        return Eigen::Matrix4d(look_at_pose(alpha, beta, fixed_matrix<3, 1>(center, "center"), radius).matrix());
      },
      py::arg("alpha"), py::arg("beta"), py::arg("center"), py::arg("radius"),
      "The 4x4 camera-to-world pose at (alpha, beta) degrees on the viewing sphere, looking at its centre: "
      "z toward the centre, x horizontal, y = z cross x (OpenCV axes; down in the image for a camera on "
      "the equator). The roll about z is left to the inverse kinematics.");
}

}  // namespace sensorplan::bindings
