#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <new>
#include <string>
#include <vector>

#include "sensorplan/errors.hpp"
#include "sensorplan/uncertainty.hpp"

namespace sp = sensorplan;

// Counts heap allocations in this test binary, to check that the hot path makes none. GCC 12 warns
// about malloc/free inside replacement operators once it inlines them (a false positive: both
// operators are replaced together), hence the pragma.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace {

// Cameras on a sphere around `point`, looking at it; viewpoints (alpha, beta) in degrees.
struct Network {
  std::vector<sp::Camera> cameras;
  std::vector<sp::Observation> observations;  // point at the cameras above

  Network(const std::vector<Eigen::Vector2d>& viewpoints, const Eigen::Vector3d& point, double radius,
          const Eigen::Vector3d& normal) {
    for (const Eigen::Vector2d& v : viewpoints) {
      cameras.emplace_back(sp::Intrinsics{}, sp::look_at_pose(v.x(), v.y(), point, radius));
    }
    for (const sp::Camera& c : cameras) {
      observations.push_back({&c, sp::incidence_angle(c.position(), point, normal)});
    }
  }
  std::vector<const sp::Camera*> pointers() const {
    std::vector<const sp::Camera*> out;
    for (const sp::Camera& c : cameras) out.push_back(&c);
    return out;
  }
};

const Eigen::Vector3d kPoint(0.1, -0.2, 0.3);
const Eigen::Vector3d kNormal = Eigen::Vector3d(0.2, 0.1, 1.0).normalized();
const std::vector<Eigen::Vector2d> kViews = {{0, 40}, {100, 55}, {220, 35}, {300, 70}};

double relative_error(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return (a - b).norm() / b.norm(); }

}  // namespace

TEST(ImageNoise, PublishedValues) {
  // The paper's curve as published (DESIGN.md), to its printed digits.
  EXPECT_NEAR(sp::image_noise(0.0), 0.014355, 5e-7);
  EXPECT_NEAR(sp::image_noise(30.0), 0.015494, 5e-7);
  EXPECT_NEAR(sp::image_noise(60.0), 0.028920, 5e-7);
  EXPECT_NEAR(sp::image_noise(80.0), 3.8149, 5e-5);
  // And to relative 1e-5 against Eq. 2 evaluated independently in Python (math.exp, double).
  const double independent[4][2] = {
      {0.0, 0.014354570499965686}, {30.0, 0.01549422540665252}, {60.0, 0.028919885009847}, {80.0, 3.8149260979481543}};
  for (const auto& [x, y] : independent) EXPECT_NEAR(sp::image_noise(x), y, 1e-5 * y) << x;
}

TEST(ImageNoise, ParametersAreConfigurable) {
  // alpha = 0: y = 2 beta + gamma at every angle.
  const sp::NoiseModel flat{0.0, 0.5, 0.25};
  EXPECT_DOUBLE_EQ(sp::image_noise(0.0, flat), 1.25);
  EXPECT_DOUBLE_EQ(sp::image_noise(70.0, flat), 1.25);
  // beta = 0: y = gamma, even where the exponential overflows.
  EXPECT_DOUBLE_EQ(sp::image_noise(89.99, sp::NoiseModel{79.74, 0.0, 0.3}), 0.3);
  EXPECT_THROW(sp::image_noise(10.0, sp::NoiseModel{-1.0, 1e-3, 8e-3}), sp::InvalidArgument);
  EXPECT_THROW(sp::image_noise(10.0, sp::NoiseModel{79.74, -1e-3, 8e-3}), sp::InvalidArgument);
  EXPECT_THROW(sp::image_noise(10.0, sp::NoiseModel{79.74, 1e-3, NAN}), sp::InvalidArgument);
  EXPECT_THROW(sp::image_noise(10.0, sp::NoiseModel{79.74, 0.0, 0.0}), sp::InvalidArgument);
}

TEST(ImageNoise, OutOfRangeAnglesAreErrors) {
  for (double x : {90.0, 90.5, 180.0, -1e-9, -10.0, std::numeric_limits<double>::quiet_NaN(),
                   std::numeric_limits<double>::infinity()}) {
    EXPECT_THROW(sp::image_noise(x), sp::InvalidArgument) << x;
  }
  // Between 89.888 and 90 the exponential overflows: an error, never inf.
  const double limit = sp::NoiseModel{}.max_finite_incidence();
  EXPECT_NEAR(limit, 90.0 - 79.74 / std::log(std::numeric_limits<double>::max() / 4.0), 1e-12);
  EXPECT_TRUE(std::isfinite(sp::image_noise(limit)));
  EXPECT_THROW(sp::image_noise(89.95), sp::InvalidArgument);
}

TEST(IncidenceAngle, AgreesWithTheDotProduct) {
  const Eigen::Vector3d p(1, 2, 3), n(0, 0, 2);  // the normal need not be unit
  EXPECT_NEAR(sp::incidence_angle(p + Eigen::Vector3d(0, 0, 5), p, n), 0.0, 1e-12);
  EXPECT_NEAR(sp::incidence_angle(p + Eigen::Vector3d(1, 0, 1), p, n), 45.0, 1e-12);
  EXPECT_NEAR(sp::incidence_angle(p + Eigen::Vector3d(0, 3, 0), p, n), 90.0, 1e-12);
  EXPECT_NEAR(sp::incidence_angle(p + Eigen::Vector3d(0, 0, -1), p, n), 180.0, 1e-12);
  const Eigen::Vector3d c(-0.3, 0.7, 4.0);
  const double expected = std::acos((c - p).normalized().dot(n.normalized())) * 180.0 / M_PI;
  EXPECT_NEAR(sp::incidence_angle(c, p, n), expected, 1e-10);
  EXPECT_THROW(sp::incidence_angle(c, p, Eigen::Vector3d::Zero()), sp::InvalidArgument);
  EXPECT_THROW(sp::incidence_angle(p, p, n), sp::InvalidArgument);
}

TEST(Triangulation, RecoversThePointFromExactPixels) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  std::vector<Eigen::Vector2d> pixels;
  for (const sp::Camera& c : net.cameras) pixels.push_back(c.project(kPoint));
  const sp::Triangulation t = sp::triangulate(net.pointers(), pixels, {0.1, 0.2, 0.3, 0.4});
  EXPECT_LT((t.point - kPoint).norm(), 1e-10);
  EXPECT_LT(t.cost, 1e-12);
}

TEST(Triangulation, MinimisesTheWeightedReprojectionError) {
  // With perturbed pixels the result is a stationary point of the weighted cost: its gradient
  // sum_i w_i J_i^T r_i vanishes (checked by brute-force cost differences).
  const Network net(kViews, kPoint, 1.2, kNormal);
  const std::vector<double> var = {0.02, 0.5, 0.1, 1.0};
  std::vector<Eigen::Vector2d> pixels;
  for (std::size_t i = 0; i < net.cameras.size(); ++i) {
    pixels.push_back(net.cameras[i].project(kPoint) +
                     Eigen::Vector2d(0.7 * (i % 2 ? 1 : -1), 0.4 * static_cast<double>(i)));
  }
  const Eigen::Vector3d x = sp::triangulate(net.pointers(), pixels, var).point;
  auto cost = [&](const Eigen::Vector3d& q) {
    double c = 0;
    for (std::size_t i = 0; i < pixels.size(); ++i) c += (net.cameras[i].project(q) - pixels[i]).squaredNorm() / var[i];
    return c;
  };
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d h = 1e-6 * Eigen::Vector3d::Unit(j);
    EXPECT_GE(cost(x + h), cost(x) - 1e-9);
    EXPECT_GE(cost(x - h), cost(x) - 1e-9);
  }
}

TEST(Triangulation, ParallelRaysGiveAFinitePointOnTheRay) {
  const Eigen::Vector3d p(0.0, 0.0, 0.0);
  const sp::Camera near(sp::Intrinsics{}, sp::look_at_pose(30.0, 40.0, p, 1.0));
  const sp::Camera far(sp::Intrinsics{}, sp::look_at_pose(30.0, 40.0, p, 2.0));
  const Eigen::Vector2d centre(320.0, 240.0);
  const sp::Triangulation t = sp::triangulate({&near, &far}, {centre, centre});
  ASSERT_TRUE(t.point.allFinite());
  // Any point of the common ray explains both pixels exactly.
  EXPECT_LT(t.cost, 1e-12);
  EXPECT_NEAR(near.optical_axis().cross(t.point - near.position()).norm(), 0.0, 1e-9);
}

TEST(Triangulation, RejectsBadInput) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  const std::vector<const sp::Camera*> cams = net.pointers();
  const std::vector<Eigen::Vector2d> pixels(4, Eigen::Vector2d(320, 240));
  EXPECT_THROW(sp::triangulate({cams[0]}, {pixels[0]}), sp::InvalidArgument);
  EXPECT_THROW(sp::triangulate(cams, {pixels[0], pixels[1]}), sp::InvalidArgument);
  EXPECT_THROW(sp::triangulate(cams, pixels, {1.0, 1.0}), sp::InvalidArgument);
  EXPECT_THROW(sp::triangulate(cams, pixels, {1.0, 1.0, 0.0, 1.0}), sp::InvalidArgument);
  std::vector<Eigen::Vector2d> bad = pixels;
  bad[2].x() = NAN;
  EXPECT_THROW(sp::triangulate(cams, bad), sp::InvalidArgument);
}

TEST(Triangulation, BatchMatchesSingleCallsForAnyThreadCount) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  std::vector<Eigen::Vector2d> pixels;
  for (int s = 0; s < 50; ++s) {
    for (const sp::Camera& c : net.cameras) pixels.push_back(c.project(kPoint) + Eigen::Vector2d(0.01 * s, -0.02 * s));
  }
  const auto one = sp::triangulate_batch(net.pointers(), pixels, {}, 1);
  const auto two = sp::triangulate_batch(net.pointers(), pixels, {}, 2);
  ASSERT_EQ(one.size(), 50u);
  for (std::size_t s = 0; s < one.size(); ++s) {
    const std::vector<Eigen::Vector2d> set(pixels.begin() + 4 * s, pixels.begin() + 4 * (s + 1));
    EXPECT_EQ(one[s], sp::triangulate(net.pointers(), set).point);
    EXPECT_EQ(one[s], two[s]);
  }
}

TEST(PointCovariance, EqualsEquation1ForTheTriangulation) {
  // Eq. 1 directly: the Jacobian G of the triangulation with respect to all pixels, by central
  // differences of the actual estimator, then Lambda_P = G Lambda_p G^T.
  const Network net(kViews, kPoint, 1.2, kNormal);
  const std::size_t n = net.cameras.size();
  std::vector<double> var;
  std::vector<Eigen::Vector2d> pixels;
  for (const sp::Observation& o : net.observations) {
    var.push_back(sp::image_noise(o.incidence_deg));
    pixels.push_back(o.camera->project(kPoint));
  }
  Eigen::MatrixXd g(3, 2 * n);
  const double h = 1e-3;
  for (std::size_t k = 0; k < 2 * n; ++k) {
    std::vector<Eigen::Vector2d> plus = pixels, minus = pixels;
    plus[k / 2][k % 2] += h;
    minus[k / 2][k % 2] -= h;
    g.col(k) = (sp::triangulate(net.pointers(), plus, var).point - sp::triangulate(net.pointers(), minus, var).point) /
               (2 * h);
  }
  Eigen::VectorXd lambda_p(2 * n);
  for (std::size_t k = 0; k < 2 * n; ++k) lambda_p(k) = var[k / 2];
  const Eigen::Matrix3d eq1 = g * lambda_p.asDiagonal() * g.transpose();
  EXPECT_LT(relative_error(sp::point_covariance(net.observations, kPoint), eq1), 1e-7);
}

TEST(PointCovariance, MakesNoHeapAllocation) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  const long before = allocations.load();
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 100; ++i) sum += sp::point_covariance(net.observations.data(), net.observations.size(), kPoint);
  EXPECT_EQ(allocations.load(), before);
  EXPECT_TRUE(sum.allFinite());
}

TEST(PointCovariance, InsufficientViewsAreReportedNotNumbers) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  for (std::size_t count : {0u, 1u}) {
    try {
      sp::point_covariance(net.observations.data(), count, kPoint);
      FAIL() << "no error for " << count << " views";
    } catch (const sp::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find("insufficient views"), std::string::npos);
    }
  }
}

TEST(PointCovariance, RejectsPointsBehindACameraAndGrazingViews) {
  Network net(kViews, kPoint, 1.2, kNormal);
  EXPECT_THROW(sp::point_covariance(net.observations, kPoint - 5.0 * net.cameras[0].optical_axis()),
               sp::InvalidArgument);
  net.observations[1].incidence_deg = 90.0;
  EXPECT_THROW(sp::point_covariance(net.observations, kPoint), sp::InvalidArgument);
}

TEST(PointCovariance, KCopiesDivideByK) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  const Eigen::Matrix3d once = sp::point_covariance(net.observations, kPoint);
  for (int k : {2, 3, 5}) {
    std::vector<sp::Observation> copies;
    for (int c = 0; c < k; ++c) copies.insert(copies.end(), net.observations.begin(), net.observations.end());
    EXPECT_LT(relative_error(sp::point_covariance(copies, kPoint), once / k), 1e-10) << k;
  }
}

TEST(PointCovariance, TwiceTheDistanceFourTimesTheCovariance) {
  // Same viewing directions (so the same incidences and noise), radius doubled: J scales by 1/2.
  const Network near(kViews, kPoint, 0.8, kNormal), far(kViews, kPoint, 1.6, kNormal);
  EXPECT_LT(relative_error(sp::point_covariance(far.observations, kPoint),
                           4.0 * sp::point_covariance(near.observations, kPoint)),
            1e-9);
}

TEST(PointCovariance, RotatingTheSceneRotatesTheCovariance) {
  const Network net(kViews, kPoint, 1.2, kNormal);
  const Eigen::Matrix3d before = sp::point_covariance(net.observations, kPoint);
  const Eigen::Isometry3d motion =
      Eigen::Translation3d(0.4, -1.0, 2.0) * Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, -2, 0.5).normalized());
  std::vector<sp::Camera> moved;
  for (const sp::Camera& c : net.cameras) moved.emplace_back(c.intrinsics(), motion * c.pose());
  std::vector<sp::Observation> obs;
  for (std::size_t i = 0; i < moved.size(); ++i) obs.push_back({&moved[i], net.observations[i].incidence_deg});
  const Eigen::Matrix3d r = motion.linear();
  EXPECT_LT(relative_error(sp::point_covariance(obs, motion * kPoint), r * before * r.transpose()), 1e-9);
}

TEST(PointCovariance, DegenerateRaysGiveLargeFiniteMonotoneValues) {
  // Two cameras looking at the point along the same line of sight from `baseline` apart sideways.
  const Eigen::Vector3d p(0.0, 0.0, 0.0), n(0.0, 0.0, 1.0);
  const sp::Camera first(sp::Intrinsics{}, sp::look_at_pose(0.0, 60.0, p, 1.0));
  auto worst_variance = [&](double baseline, double second_radius) {
    Eigen::Isometry3d pose = sp::look_at_pose(0.0, 60.0, p, second_radius);
    pose.translation() += baseline * pose.linear().col(0);
    const sp::Camera second(sp::Intrinsics{}, pose);
    const std::vector<sp::Observation> obs = {{&first, sp::incidence_angle(first.position(), p, n)},
                                              {&second, sp::incidence_angle(second.position(), p, n)}};
    const Eigen::Matrix3d cov = sp::point_covariance(obs, p);
    EXPECT_TRUE(cov.allFinite()) << baseline;
    EXPECT_TRUE(cov.isApprox(cov.transpose(), 0.0)) << baseline;
    return sp::accuracy_metric(cov, sp::AccuracyMetric::MaxEigenvalue);
  };
  const double good = worst_variance(1.0, 1.0);
  const double same_ray = worst_variance(0.0, 2.0);  // exactly the same ray, twice as far
  const double tiny = worst_variance(1e-9, 2.0);
  EXPECT_GT(tiny, 1e6 * good);
  EXPECT_GE(same_ray, tiny * (1 - 1e-6));
  // The ceiling of the rule: 1 / (epsilon trace(A)) along the ray (the 3x3 inverse at condition
  // 1e12 is accurate to ~1e-5).
  const std::vector<sp::Observation> obs = {{&first, sp::incidence_angle(first.position(), p, n)},
                                            {&first, sp::incidence_angle(first.position(), p, n)}};
  const double ceiling = 1.0 / (sp::kInformationRegularisation * sp::point_information(obs.data(), 2, p).trace());
  EXPECT_NEAR(sp::accuracy_metric(sp::point_covariance(obs, p), sp::AccuracyMetric::MaxEigenvalue), ceiling,
              1e-4 * ceiling);
  // Shrinking the baseline never makes the point look better.
  double previous = 0.0;
  for (double baseline = 1.0; baseline >= 1e-10; baseline /= 10.0) {
    const double value = worst_variance(baseline, 2.0);
    EXPECT_GE(value, previous * (1 - 1e-9)) << baseline;
    previous = value;
  }
}

TEST(Accuracy, MetricsOfAKnownCovariance) {
  // Eigenvalues 1, 2, 3 in a rotated frame: the diagonal is computed by hand below.
  const Eigen::Matrix3d r = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  const Eigen::Matrix3d cov = r * Eigen::Vector3d(1, 2, 3).asDiagonal() * r.transpose();
  // Rotating diag(1, 2) by 45 deg about z gives 1.5 on both xy diagonal entries; z keeps 3.
  EXPECT_NEAR(sp::accuracy_metric(cov, sp::AccuracyMetric::MaxDiagonal), 3.0, 1e-12);
  EXPECT_NEAR(sp::accuracy_metric(cov, sp::AccuracyMetric::Trace), 6.0, 1e-12);
  EXPECT_NEAR(sp::accuracy_metric(cov, sp::AccuracyMetric::MaxEigenvalue), 3.0, 1e-12);
  const Eigen::Matrix3d flat = r * Eigen::Vector3d(4, 0.5, 0.5).asDiagonal() * r.transpose();
  EXPECT_NEAR(sp::accuracy_metric(flat, sp::AccuracyMetric::MaxDiagonal), 2.25, 1e-12);  // (4 + 0.5) / 2
  EXPECT_NEAR(sp::accuracy_metric(flat, sp::AccuracyMetric::MaxEigenvalue), 4.0, 1e-12);
  // f1 is the worst feature.
  EXPECT_NEAR(sp::accuracy({cov, flat}), 3.0, 1e-12);
  EXPECT_NEAR(sp::accuracy({cov, flat}, sp::AccuracyMetric::MaxEigenvalue), 4.0, 1e-12);
  EXPECT_THROW(sp::accuracy({}), sp::InvalidArgument);
}

TEST(Accuracy, MetricNamesRoundTrip) {
  for (auto m : {sp::AccuracyMetric::MaxDiagonal, sp::AccuracyMetric::Trace, sp::AccuracyMetric::MaxEigenvalue}) {
    EXPECT_EQ(sp::accuracy_metric_from_name(sp::accuracy_metric_name(m)), m);
  }
  EXPECT_EQ(sp::accuracy_metric_from_name("max_diagonal"), sp::AccuracyMetric::MaxDiagonal);
  EXPECT_THROW(sp::accuracy_metric_from_name("determinant"), sp::InvalidArgument);
}
