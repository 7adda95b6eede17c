// Python side of uncertainty.hpp: sp.NoiseModel, sp.image_noise, sp.incidence_angle,
// sp.point_covariance, sp.accuracy, sp.triangulate.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>
#include <vector>

#include "array_args.hpp"
#include "bindings.hpp"
#include "sensorplan/uncertainty.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

std::vector<const Camera*> camera_list(const std::vector<const Camera*>& cameras) {
  for (const Camera* camera : cameras) {
    if (camera == nullptr) SENSORPLAN_THROW(InvalidArgument, "cameras must be sensorplan.Camera objects, got None");
  }
  if (cameras.size() < 2) {
    SENSORPLAN_THROW(InvalidArgument, "insufficient views: a point needs at least 2 observing cameras, got ",
                     cameras.size());
  }
  return cameras;
}

py::object image_noise_py(const py::handle& x, double alpha, double beta, double gamma) {
  const NoiseModel model{alpha, beta, gamma};
  model.validate();
  const DoubleArray array = as_double_array(x, "incidence_deg");
  if (array.ndim() == 0) return py::float_(image_noise(*array.data(), model));
  std::vector<py::ssize_t> shape(array.shape(), array.shape() + array.ndim());
  py::array_t<double> out(shape);
  for (py::ssize_t i = 0; i < array.size(); ++i) out.mutable_data()[i] = image_noise(array.data()[i], model);
  return std::move(out);
}

Eigen::Matrix3d point_covariance_py(const std::vector<const Camera*>& cameras, const py::handle& point,
                                    const py::handle& normal, const std::optional<NoiseModel>& noise) {
  const std::vector<const Camera*> views = camera_list(cameras);
  const Eigen::Vector3d p = fixed_matrix<3, 1>(point, "point");
  const Eigen::Vector3d n = fixed_matrix<3, 1>(normal, "normal");
  std::vector<Observation> observations;
  for (const Camera* camera : views) observations.push_back({camera, incidence_angle(camera->position(), p, n)});
  return point_covariance(observations, p, noise.value_or(NoiseModel{}));
}

double accuracy_py(const py::handle& covariances, const std::string& metric) {
  const DoubleArray array = as_double_array(covariances, "covariances");
  const bool single = array.ndim() == 2 && array.shape(0) == 3 && array.shape(1) == 3;
  if (!single && !(array.ndim() == 3 && array.shape(1) == 3 && array.shape(2) == 3)) {
    SENSORPLAN_THROW(InvalidArgument, "covariances must have shape (3, 3) or (M, 3, 3)");
  }
  std::vector<Eigen::Matrix3d> list(single ? 1 : array.shape(0));
  for (std::size_t i = 0; i < list.size(); ++i) {
    list[i] = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(array.data() + 9 * i);
  }
  return accuracy(list, accuracy_metric_from_name(metric));
}

py::array_t<double> triangulate_py(const std::vector<const Camera*>& cameras, const py::handle& pixels,
                                   const std::optional<std::vector<double>>& variances, int threads) {
  const std::vector<const Camera*> views = camera_list(cameras);
  const py::ssize_t n = static_cast<py::ssize_t>(views.size());
  const DoubleArray array = as_double_array(pixels, "pixels");
  const bool single = array.ndim() == 2 && array.shape(0) == n && array.shape(1) == 2;
  if (!single && !(array.ndim() == 3 && array.shape(1) == n && array.shape(2) == 2)) {
    SENSORPLAN_THROW(InvalidArgument, "pixels must have shape (n, 2) or (M, n, 2) for n = ", n, " cameras");
  }
  const double* data = array.data();
  std::vector<Eigen::Vector2d> uv(array.size() / 2);
  for (std::size_t i = 0; i < uv.size(); ++i) uv[i] = Eigen::Vector2d(data[2 * i], data[2 * i + 1]);
  const std::vector<double> var = variances.value_or(std::vector<double>{});
  // Copies, so that no other Python thread can free a camera while the GIL is released.
  std::vector<Camera> owned;
  for (const Camera* camera : views) owned.push_back(*camera);
  std::vector<const Camera*> network;
  for (const Camera& camera : owned) network.push_back(&camera);
  std::vector<Eigen::Vector3d> points;
  {
    py::gil_scoped_release release;
    points = triangulate_batch(network, uv, var, threads);
  }
  std::vector<py::ssize_t> shape{3};
  if (!single) shape.insert(shape.begin(), static_cast<py::ssize_t>(points.size()));
  py::array_t<double> out(shape);
  for (std::size_t s = 0; s < points.size(); ++s) Eigen::Map<Eigen::Vector3d>(out.mutable_data() + 3 * s) = points[s];
  return out;
}

}  // namespace

void register_uncertainty(py::module_& m) {
  const NoiseModel paper;
  py::class_<NoiseModel>(m, "NoiseModel", R"doc(
The image-noise model of Eq. 2 (Dunn & Olague 2004): the per-axis variance, in pixels^2, of an image
measurement at incidence x degrees is y = beta (exp(alpha / (90 - x)) + exp(alpha / (90 + x))) + gamma.
The defaults are the paper's fit.
)doc")
      .def(py::init([](double alpha, double beta, double gamma) {
             NoiseModel model{alpha, beta, gamma};
             model.validate();
             return model;
           }),
           py::arg("alpha") = paper.alpha, py::arg("beta") = paper.beta, py::arg("gamma") = paper.gamma)
      .def_readonly("alpha", &NoiseModel::alpha)
      .def_readonly("beta", &NoiseModel::beta)
      .def_readonly("gamma", &NoiseModel::gamma)
      .def_property_readonly("max_finite_incidence", &NoiseModel::max_finite_incidence,
                             "An incidence (degrees) below which the noise is a finite double.")
      .def(
          "__call__",
          [](const NoiseModel& model, const py::handle& x) {
            return image_noise_py(x, model.alpha, model.beta, model.gamma);
          },
          py::arg("incidence_deg"), "The variance y (pixels^2) at these incidences, like sensorplan.image_noise.")
      .def("__repr__", [](const NoiseModel& model) {
        return py::str("NoiseModel(alpha={}, beta={}, gamma={})").format(model.alpha, model.beta, model.gamma);
      });

  m.def("image_noise", &image_noise_py, py::arg("incidence_deg"), py::kw_only(), py::arg("alpha") = paper.alpha,
        py::arg("beta") = paper.beta, py::arg("gamma") = paper.gamma, R"doc(
Eq. 2: the per-axis variance (pixels^2) of an image measurement at an incidence angle in degrees.

Each observation's image covariance is Lambda_p = diag(y, y). A scalar gives a float, an array an
array of the same shape. ValueError for angles outside [0, 90), NaN, or angles so close to 90 that y
overflows a double (above NoiseModel().max_finite_incidence, 89.888 deg for the paper's alpha).
)doc");

  m.def(
      "incidence_angle",
      [](const py::handle& camera_position, const py::handle& point, const py::handle& normal) {
        return incidence_angle(fixed_matrix<3, 1>(camera_position, "camera_position"),
                               fixed_matrix<3, 1>(point, "point"), fixed_matrix<3, 1>(normal, "normal"));
      },
      py::arg("camera_position"), py::arg("point"), py::arg("normal"),
      "The angle in degrees, in [0, 180], between the ray point -> camera and the outward surface normal.");

  m.def("point_covariance", &point_covariance_py, py::arg("cameras"), py::arg("point"), py::arg("normal"),
        py::arg("noise") = py::none(), R"doc(
Eq. 1: the 3x3 covariance (m^2) of the point triangulated from these cameras.

Lambda_P = (sum_i J_i^T Lambda_p,i^-1 J_i)^-1, J_i the projection Jacobian of camera i at the point,
Lambda_p,i = diag(y_i, y_i) with y_i = noise(incidence of camera i), the incidence measured against
`normal`. Near-parallel rays give a large finite value (the information matrix A is inverted as
A + 1e-12 trace(A) I). ValueError for fewer than 2 cameras (insufficient views), an incidence of 90
degrees or more, or a point not in front of a camera.
)doc");

  m.def("accuracy", &accuracy_py, py::arg("covariances"), py::arg("metric") = "max_diagonal", R"doc(
f1: the worst accuracy metric over feature covariances (3, 3) or (M, 3, 3).

metric: "max_diagonal" (Eq. 3, the paper: the largest diagonal element), "trace" or
"max_eigenvalue" (the variance along the worst direction).
)doc");

  m.def("triangulate", &triangulate_py, py::arg("cameras"), py::arg("pixels"), py::arg("variances") = py::none(),
        py::arg("threads") = 0, R"doc(
Triangulates a feature from its pixels in n >= 2 cameras.

Linear (DLT) triangulation, then Gauss-Newton on the reprojection error weighted by
Lambda_p,i^-1 = I / variances[i] (pixels^2, default 1). pixels (n, 2) gives a point (3,); a batch
(M, n, 2) of pixel sets for the same cameras gives (M, 3), computed on `threads` threads (0: all)
without the GIL.
)doc");
}

}  // namespace sensorplan::bindings
