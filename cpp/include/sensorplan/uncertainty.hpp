// Reconstruction uncertainty: the paper's image-noise model, triangulation and first-order
// covariance propagation, and the accuracy objective f1 (Dunn & Olague 2004, §3.1, Eq. 1-3).
//
// Units. Incidence angles in degrees (the unit of the paper's fit, Eq. 2). Image noise y is a
// variance in pixels^2, per image axis: each observation has the 2x2 image covariance
// Lambda_p = diag(y, y) (the paper fits one curve "in each of image axes"; we take the axes as
// independent and equally noisy). Points in metres, so a point covariance Lambda_P is in m^2 and
// f1 (Eq. 3) in m^2.
//
// Covariance. For the weighted least-squares triangulation P = argmin sum_i r_i^T Lambda_p,i^-1 r_i
// (r_i the reprojection error in camera i), Eq. 1 with f = that estimator reduces to
//   Lambda_P = A^-1,   A = sum_i J_i^T Lambda_p,i^-1 J_i   (the information matrix),
// J_i the 2x3 Jacobian of camera i's projection at the point.
//
// Degenerate rule. Near-parallel rays make A (nearly) singular along the common ray. Instead of
// inverting A we invert
//   A + epsilon * trace(A) * I,   epsilon = kInformationRegularisation = 1e-12.
// This is always finite (trace(A) > 0 for any valid observation), it is monotone (a smaller
// information matrix in the Loewner order gives a larger covariance, so worse geometry never looks
// better), and it scales like A, so the laws of the exact covariance hold exactly: k copies of a
// network divide it by k, a rigid motion of the scene rotates it. A singular A (all rays
// identical) gives the ceiling 1 / (epsilon * trace(A)) along the ray. For well-conditioned
// geometry the relative change is at most 3 epsilon cond(A), i.e. below 1e-7 for cond(A) < 3e4.
// Fewer than two observations are insufficient (the point is not determined at all): that is an
// error, never a number; callers check data sufficiency first (DESIGN.md §1).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <string>
#include <vector>

#include "sensorplan/camera.hpp"

namespace sensorplan {

// Eq. 2's parameters; the defaults are the paper's best fit.
struct NoiseModel {
  double alpha = 79.74;
  double beta = 1.31e-3;
  double gamma = 8e-3;

  void validate() const;  // throws InvalidArgument naming the bad parameter
  // The largest incidence (degrees) whose noise is a finite double: exp(alpha / (90 - x)) overflows
  // above it (89.888 deg for the paper's alpha). Scenario validation bounds max_incidence by it.
  double max_finite_incidence() const;
};

// Eq. 2: y = beta (exp(alpha / (90 - x)) + exp(alpha / (90 + x))) + gamma, the per-axis variance of
// an image measurement (pixels^2) at incidence x in degrees. Throws InvalidArgument for x outside
// [0, 90), NaN, or an x so close to 90 that y overflows.
double image_noise(double incidence_deg, const NoiseModel& model = {});

// The incidence angle (degrees, in [0, 180]) between the ray point -> camera and the outward surface
// normal; below 90 the surface faces the camera. Throws for a zero normal or a camera at the point.
double incidence_angle(const Eigen::Vector3d& camera_position, const Eigen::Vector3d& point,
                       const Eigen::Vector3d& normal);

// One camera seeing a feature, at the incidence angle of that view.
struct Observation {
  const Camera* camera;
  double incidence_deg;
};

constexpr double kInformationRegularisation = 1e-12;

// A = sum_i J_i^T Lambda_p,i^-1 J_i (see the header comment). Throws InvalidArgument if the point
// is not in front of a camera or an incidence is out of range.
Eigen::Matrix3d point_information(const Observation* observations, std::size_t count, const Eigen::Vector3d& point,
                                  const NoiseModel& noise = {});

// The degenerate rule: (A + epsilon trace(A) I)^-1, symmetric, finite for any finite A != 0.
Eigen::Matrix3d covariance_from_information(const Eigen::Matrix3d& information);

// Eq. 1: the 3x3 covariance (m^2) of the point triangulated from these observations. Throws
// InvalidArgument "insufficient views" for fewer than 2 observations. No heap allocation.
Eigen::Matrix3d point_covariance(const Observation* observations, std::size_t count, const Eigen::Vector3d& point,
                                 const NoiseModel& noise = {});
inline Eigen::Matrix3d point_covariance(const std::vector<Observation>& observations, const Eigen::Vector3d& point,
                                        const NoiseModel& noise = {}) {
  return point_covariance(observations.data(), observations.size(), point, noise);
}

// How one covariance is scored. MaxDiagonal is the paper's (Eq. 3); Trace (the mean squared error
// of the point, summed over axes) and MaxEigenvalue (the variance along the worst direction,
// independent of the world axes) go beyond it.
enum class AccuracyMetric { MaxDiagonal, Trace, MaxEigenvalue };

// The metric's name in scenario files and Python: "max_diagonal", "trace", "max_eigenvalue".
const char* accuracy_metric_name(AccuracyMetric metric);
AccuracyMetric accuracy_metric_from_name(const std::string& name);  // throws for an unknown name

double accuracy_metric(const Eigen::Matrix3d& covariance, AccuracyMetric metric);

// f1: the worst metric over all features' covariances (Eq. 3 for MaxDiagonal). Throws for none.
double accuracy(const std::vector<Eigen::Matrix3d>& covariances, AccuracyMetric metric = AccuracyMetric::MaxDiagonal);

// A triangulated point and its weighted squared reprojection error sum_i r_i^T Lambda_p,i^-1 r_i.
struct Triangulation {
  Eigen::Vector3d point;
  double cost;
  int iterations;  // Gauss-Newton iterations taken
};

// Triangulates one feature from its pixels in >= 2 cameras: linear (DLT) triangulation in
// normalised image coordinates, then Gauss-Newton refinement of the reprojection error weighted by
// Lambda_p,i^-1 = I / variances[i] (pixels^2; empty = all 1). Its normal equations use the
// degenerate rule above, so near-parallel rays give a finite point. Throws InvalidArgument for
// fewer than 2 views, mismatched sizes, non-finite pixels or non-positive variances.
Triangulation triangulate(const std::vector<const Camera*>& cameras, const std::vector<Eigen::Vector2d>& pixels,
                          const std::vector<double>& variances = {});

// Triangulates `sets` pixel sets of one camera network: pixels[s * n + i] is the pixel of set s in
// camera i (n = cameras.size()). Sets are independent and run on `threads` threads (<= 0: all);
// the result does not depend on the thread count.
std::vector<Eigen::Vector3d> triangulate_batch(const std::vector<const Camera*>& cameras,
                                               const std::vector<Eigen::Vector2d>& pixels,
                                               const std::vector<double>& variances = {}, int threads = 0);

}  // namespace sensorplan
