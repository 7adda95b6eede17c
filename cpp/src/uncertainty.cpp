#include "sensorplan/uncertainty.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>

#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan {

namespace {

constexpr double kRadToDeg = 180.0 / M_PI;
constexpr int kMaxGaussNewtonIterations = 50;
constexpr int kMaxStepHalvings = 30;
// Near the optimum the cost changes by less than its own rounding error (residuals are differences of
// pixel coordinates in the hundreds), so a Gauss-Newton step is accepted unless it raises the cost by
// more than that; a strict "must decrease" stops early, with errors ~1e-11 m.
constexpr double kCostRoundingTolerance = 1e-9;

// Eq. 2 with the range checks of image_noise, for a model already validated.
double checked_noise(double x, const NoiseModel& m) {
  if (!(x >= 0.0 && x < 90.0)) {
    SENSORPLAN_THROW(InvalidArgument, "image noise: the incidence angle must be in [0, 90) degrees, got ", x);
  }
  if (m.beta == 0.0) return m.gamma;  // avoids 0 * inf near 90 deg
  const double y = m.beta * (std::exp(m.alpha / (90.0 - x)) + std::exp(m.alpha / (90.0 + x))) + m.gamma;
  if (!std::isfinite(y)) {
    SENSORPLAN_THROW(InvalidArgument, "image noise: overflows a double at incidence ", x, " deg (finite below ",
                     m.max_finite_incidence(), " deg)");
  }
  return y;
}

// The regularised inverse of an information-like matrix: the degenerate rule of the header.
Eigen::Matrix3d regularised_inverse(const Eigen::Matrix3d& information) {
  const double scale = kInformationRegularisation * information.trace();
  const Eigen::Matrix3d inverse = (information + scale * Eigen::Matrix3d::Identity()).inverse();
  return 0.5 * (inverse + inverse.transpose());
}

void check_views(std::size_t count) {
  if (count < 2) {
    SENSORPLAN_THROW(InvalidArgument, "insufficient views: a point needs at least 2 observing cameras, got ", count);
  }
}

// Sum over cameras of w_i r_i^T r_i, the weighted squared reprojection error.
double reprojection_cost(const Camera* const* cameras, const Eigen::Vector2d* pixels, const double* weights,
                         std::size_t n, const Eigen::Vector3d& point) {
  double cost = 0.0;
  for (std::size_t i = 0; i < n; ++i) cost += weights[i] * (cameras[i]->project(point) - pixels[i]).squaredNorm();
  return cost;
}

// Linear triangulation: each view gives the two DLT equations x_n P3 - P1 = 0, y_n P3 - P2 = 0 in
// normalised image coordinates (P = [R | t] world-to-camera); with the homogeneous coordinate fixed to
// 1 they are linear in the point, solved in weighted least squares. Weighting by f / sigma puts the
// equations on the scale of pixel errors (up to depth), so the start is already close to the optimum.
Eigen::Vector3d linear_triangulation(const Camera* const* cameras, const Eigen::Vector2d* pixels, const double* weights,
                                     std::size_t n) {
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < n; ++i) {
    const Intrinsics& k = cameras[i]->intrinsics();
    const Eigen::Isometry3d world_to_camera = cameras[i]->pose().inverse(Eigen::Isometry);
    const Eigen::Matrix3d& r = world_to_camera.linear();
    const Eigen::Vector3d& t = world_to_camera.translation();
    const double xn = (pixels[i].x() - k.cx) / k.fx, yn = (pixels[i].y() - k.cy) / k.fy;
    const double w = weights[i] * k.fx * k.fy;
    const Eigen::RowVector3d rows[2] = {xn * r.row(2) - r.row(0), yn * r.row(2) - r.row(1)};
    const double offsets[2] = {xn * t.z() - t.x(), yn * t.z() - t.y()};
    for (int j = 0; j < 2; ++j) {
      normal.noalias() += w * rows[j].transpose() * rows[j];
      rhs.noalias() -= w * offsets[j] * rows[j].transpose();
    }
  }
  return regularised_inverse(normal) * rhs;
}

// Gauss-Newton on the weighted reprojection error from the linear solution; a step that raises the
// cost is halved, so a degenerate network still ends at a finite point.
Triangulation triangulate_unchecked(const Camera* const* cameras, const Eigen::Vector2d* pixels, const double* weights,
                                    std::size_t n) {
  Eigen::Vector3d point = linear_triangulation(cameras, pixels, weights, n);
  double cost = reprojection_cost(cameras, pixels, weights, n, point);
  int iterations = 0;
  while (iterations < kMaxGaussNewtonIterations) {
    ++iterations;
    Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
    Eigen::Vector3d gradient = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Matrix<double, 2, 3> jacobian = cameras[i]->projection_jacobian(point);
      const Eigen::Vector2d residual = cameras[i]->project(point) - pixels[i];
      normal.noalias() += weights[i] * jacobian.transpose() * jacobian;
      gradient.noalias() += weights[i] * jacobian.transpose() * residual;
    }
    Eigen::Vector3d step = -(regularised_inverse(normal) * gradient);
    if (!step.allFinite()) break;
    double accepted = 0.0;
    for (int h = 0; h < kMaxStepHalvings; ++h, step *= 0.5) {
      const double candidate_cost = reprojection_cost(cameras, pixels, weights, n, point + step);
      if (candidate_cost <= cost * (1.0 + kCostRoundingTolerance)) {
        point += step;
        cost = candidate_cost;
        accepted = step.norm();
        break;
      }
    }
    if (accepted <= 1e-12 * (1.0 + point.norm())) break;
  }
  return {point, cost, iterations};
}

// Checks what triangulate and triangulate_batch share; returns the weights 1 / variance.
std::vector<double> triangulation_weights(const std::vector<const Camera*>& cameras,
                                          const std::vector<double>& variances) {
  check_views(cameras.size());
  for (const Camera* camera : cameras) {
    if (camera == nullptr) SENSORPLAN_THROW(InvalidArgument, "triangulate: a camera is null");
  }
  if (!variances.empty() && variances.size() != cameras.size()) {
    SENSORPLAN_THROW(InvalidArgument, "triangulate: ", variances.size(), " variances for ", cameras.size(), " cameras");
  }
  std::vector<double> weights(cameras.size(), 1.0);
  for (std::size_t i = 0; i < variances.size(); ++i) {
    if (!(std::isfinite(variances[i]) && variances[i] > 0.0)) {
      SENSORPLAN_THROW(InvalidArgument, "triangulate: image variances must be finite and > 0, got ", variances[i]);
    }
    weights[i] = 1.0 / variances[i];
  }
  return weights;
}

void check_pixels(const std::vector<Eigen::Vector2d>& pixels) {
  for (const Eigen::Vector2d& uv : pixels) {
    if (!uv.allFinite()) SENSORPLAN_THROW(InvalidArgument, "triangulate: pixels must be finite");
  }
}

}  // namespace

void NoiseModel::validate() const {
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!non_negative(alpha)) SENSORPLAN_THROW(InvalidArgument, "noise model: alpha must be >= 0, got ", alpha);
  if (!non_negative(beta)) SENSORPLAN_THROW(InvalidArgument, "noise model: beta must be >= 0, got ", beta);
  if (!non_negative(gamma)) SENSORPLAN_THROW(InvalidArgument, "noise model: gamma must be >= 0, got ", gamma);
  // The smallest noise, at x = 0, is at least 2 beta + gamma; zero would make Lambda_p singular.
  if (!(2.0 * beta + gamma > 0.0)) SENSORPLAN_THROW(InvalidArgument, "noise model: beta and gamma are both 0");
}

double NoiseModel::max_finite_incidence() const {
  if (beta == 0.0 || alpha == 0.0) return std::nextafter(90.0, 0.0);
  // beta (e1 + e2) + gamma < max needs e1 < max / (2 max(beta, 1)) with room for e2 <= e1 and gamma.
  const double log_limit = std::log(std::numeric_limits<double>::max() / (4.0 * std::max(beta, 1.0)));
  return 90.0 - alpha / log_limit;
}

double image_noise(double incidence_deg, const NoiseModel& model) {
  model.validate();
  return checked_noise(incidence_deg, model);
}

double incidence_angle(const Eigen::Vector3d& camera_position, const Eigen::Vector3d& point,
                       const Eigen::Vector3d& normal) {
  const Eigen::Vector3d ray = camera_position - point;
  if (!ray.allFinite() || !normal.allFinite()) {
    SENSORPLAN_THROW(InvalidArgument, "incidence angle: camera, point and normal must be finite");
  }
  if (normal.squaredNorm() == 0.0) SENSORPLAN_THROW(InvalidArgument, "incidence angle: the normal is zero");
  if (ray.squaredNorm() == 0.0) SENSORPLAN_THROW(InvalidArgument, "incidence angle: the camera is at the point");
  // atan2 of |sin| and cos keeps full precision near 0 and 180 degrees, where acos does not.
  return std::atan2(ray.cross(normal).norm(), ray.dot(normal)) * kRadToDeg;
}

Eigen::Matrix3d point_information(const Observation* observations, std::size_t count, const Eigen::Vector3d& point,
                                  const NoiseModel& noise) {
  noise.validate();
  Eigen::Matrix3d information = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < count; ++i) {
    const Camera& camera = *observations[i].camera;
    const Eigen::Vector3d p_camera = camera.to_camera(point);
    if (!(p_camera.z() > 0.0)) {
      SENSORPLAN_THROW(InvalidArgument, "point covariance: the point is not in front of camera ", i);
    }
    const double variance = checked_noise(observations[i].incidence_deg, noise);  // Lambda_p = diag(y, y)
    const Eigen::Matrix<double, 2, 3> jacobian = camera.projection_jacobian_at(p_camera);
    information.noalias() += (1.0 / variance) * (jacobian.transpose() * jacobian);
  }
  return information;
}

Eigen::Matrix3d covariance_from_information(const Eigen::Matrix3d& information) {
  if (!information.allFinite() || !(information.trace() > 0.0)) {
    SENSORPLAN_THROW(InvalidArgument, "covariance: the information matrix must be finite with a positive trace");
  }
  return regularised_inverse(information);
}

Eigen::Matrix3d point_covariance(const Observation* observations, std::size_t count, const Eigen::Vector3d& point,
                                 const NoiseModel& noise) {
  check_views(count);
  if (!point.allFinite()) SENSORPLAN_THROW(InvalidArgument, "point covariance: the point must be finite");
  return covariance_from_information(point_information(observations, count, point, noise));  // Eq. 1
}

const char* accuracy_metric_name(AccuracyMetric metric) {
  switch (metric) {
    case AccuracyMetric::MaxDiagonal:
      return "max_diagonal";
    case AccuracyMetric::Trace:
      return "trace";
    case AccuracyMetric::MaxEigenvalue:
      return "max_eigenvalue";
  }
  SENSORPLAN_THROW(InvalidArgument, "accuracy: unknown metric ", static_cast<int>(metric));
}

AccuracyMetric accuracy_metric_from_name(const std::string& name) {
  for (AccuracyMetric metric : {AccuracyMetric::MaxDiagonal, AccuracyMetric::Trace, AccuracyMetric::MaxEigenvalue}) {
    if (name == accuracy_metric_name(metric)) return metric;
  }
  SENSORPLAN_THROW(InvalidArgument, "accuracy: unknown metric '", name,
                   "' (expected max_diagonal, trace or max_eigenvalue)");
}

double accuracy_metric(const Eigen::Matrix3d& covariance, AccuracyMetric metric) {
  switch (metric) {
    case AccuracyMetric::MaxDiagonal:
      return covariance.diagonal().maxCoeff();  // Eq. 3
    case AccuracyMetric::Trace:
      return covariance.trace();
    case AccuracyMetric::MaxEigenvalue: {
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
      solver.computeDirect(covariance, Eigen::EigenvaluesOnly);
      return solver.eigenvalues().maxCoeff();
    }
  }
  SENSORPLAN_THROW(InvalidArgument, "accuracy: unknown metric ", static_cast<int>(metric));
}

double accuracy(const std::vector<Eigen::Matrix3d>& covariances, AccuracyMetric metric) {
  if (covariances.empty()) SENSORPLAN_THROW(InvalidArgument, "accuracy: no feature covariances");
  double worst = -std::numeric_limits<double>::infinity();
  for (const Eigen::Matrix3d& covariance : covariances) {
    if (!covariance.allFinite()) SENSORPLAN_THROW(InvalidArgument, "accuracy: a covariance is not finite");
    worst = std::max(worst, accuracy_metric(covariance, metric));
  }
  return worst;
}

Triangulation triangulate(const std::vector<const Camera*>& cameras, const std::vector<Eigen::Vector2d>& pixels,
                          const std::vector<double>& variances) {
  const std::vector<double> weights = triangulation_weights(cameras, variances);
  if (pixels.size() != cameras.size()) {
    SENSORPLAN_THROW(InvalidArgument, "triangulate: ", pixels.size(), " pixels for ", cameras.size(), " cameras");
  }
  check_pixels(pixels);
  return triangulate_unchecked(cameras.data(), pixels.data(), weights.data(), cameras.size());
}

std::vector<Eigen::Vector3d> triangulate_batch(const std::vector<const Camera*>& cameras,
                                               const std::vector<Eigen::Vector2d>& pixels,
                                               const std::vector<double>& variances, int threads) {
  const std::vector<double> weights = triangulation_weights(cameras, variances);
  const std::size_t n = cameras.size();
  if (pixels.size() % n != 0) {
    SENSORPLAN_THROW(InvalidArgument, "triangulate: ", pixels.size(), " pixels is not a multiple of ", n, " cameras");
  }
  check_pixels(pixels);
  std::vector<Eigen::Vector3d> points(pixels.size() / n);
  parallel_for(static_cast<long>(points.size()), threads, [&](long s, int) {
    points[s] = triangulate_unchecked(cameras.data(), pixels.data() + s * n, weights.data(), n).point;
  });
  return points;
}

}  // namespace sensorplan
