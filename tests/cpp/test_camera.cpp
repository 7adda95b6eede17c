#include <gtest/gtest.h>

#include <cmath>

#include "sensorplan/camera.hpp"
#include "sensorplan/errors.hpp"

namespace sp = sensorplan;

namespace {

// A camera at (1, 2, 3), rotated 30 degrees about world z then 20 about its x, with distinct fx, fy.
sp::Camera test_camera() {
  sp::Intrinsics k;
  k.fx = 700.0;
  k.fy = 650.0;
  k.cx = 310.0;
  k.cy = 250.0;
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() =
      (Eigen::AngleAxisd(M_PI / 6, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(M_PI / 9, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  pose.translation() = Eigen::Vector3d(1.0, 2.0, 3.0);
  return sp::Camera(k, pose);
}

}  // namespace

TEST(Camera, ProjectionMatchesHandComputation) {
  // Identity rotation at the origin: u = fx X / Z + cx, v = fy Y / Z + cy, by hand.
  sp::Intrinsics k;  // 800, 800, 320, 240
  const sp::Camera camera(k, Eigen::Isometry3d::Identity());
  const Eigen::Vector2d uv = camera.project(Eigen::Vector3d(0.1, -0.2, 2.0));
  EXPECT_NEAR(uv.x(), 800.0 * 0.05 + 320.0, 1e-12);  // 360
  EXPECT_NEAR(uv.y(), 800.0 * -0.1 + 240.0, 1e-12);  // 160

  // A camera at (1, 0, 0) looking along world +x (axes x_c = (0, 0, -1), y_c = (0, 1, 0),
  // z_c = (1, 0, 0)): the point (3, 0.5, 0.25) is at camera coordinates (-0.25, 0.5, 2).
  Eigen::Isometry3d pose = Eigen::Isometry3d::Identity();
  pose.linear() << 0, 0, 1, 0, 1, 0, -1, 0, 0;
  pose.translation() = Eigen::Vector3d(1.0, 0.0, 0.0);
  const sp::Camera turned(k, pose);
  const Eigen::Vector2d uv2 = turned.project(Eigen::Vector3d(3.0, 0.5, 0.25));
  EXPECT_NEAR(uv2.x(), 800.0 * -0.125 + 320.0, 1e-12);
  EXPECT_NEAR(uv2.y(), 800.0 * 0.25 + 240.0, 1e-12);
  EXPECT_NEAR(turned.depth(Eigen::Vector3d(3.0, 0.5, 0.25)), 2.0, 1e-12);
}

TEST(Camera, JacobianMatchesCentralDifferences) {
  const sp::Camera camera = test_camera();
  const Eigen::Vector3d p = camera.pose() * Eigen::Vector3d(0.2, -0.1, 1.5);
  const Eigen::Matrix<double, 2, 3> analytic = camera.projection_jacobian(p);
  const double h = 1e-6;
  for (int j = 0; j < 3; ++j) {
    const Eigen::Vector3d dp = h * Eigen::Vector3d::Unit(j);
    const Eigen::Vector2d numeric = (camera.project(p + dp) - camera.project(p - dp)) / (2.0 * h);
    EXPECT_NEAR((analytic.col(j) - numeric).norm(), 0.0, 1e-6 * analytic.norm()) << "column " << j;
  }
}

TEST(Camera, InImageUsesMargins) {
  const sp::Camera camera(sp::Intrinsics{}, Eigen::Isometry3d::Identity());
  EXPECT_TRUE(camera.in_image({0.0, 0.0}));
  EXPECT_TRUE(camera.in_image({640.0, 480.0}));
  EXPECT_FALSE(camera.in_image({640.5, 10.0}));
  EXPECT_FALSE(camera.in_image({5.0, 5.0}, 10.0));
  EXPECT_TRUE(camera.in_image({15.0, 15.0}, 10.0));
}

TEST(Camera, RejectsBadIntrinsicsAndPoses) {
  sp::Intrinsics k;
  k.fx = 0.0;
  EXPECT_THROW(sp::Camera(k, Eigen::Isometry3d::Identity()), sp::InvalidArgument);
  Eigen::Isometry3d reflection = Eigen::Isometry3d::Identity();
  reflection.linear().col(2) *= -1.0;
  EXPECT_THROW(sp::Camera(sp::Intrinsics{}, reflection), sp::InvalidArgument);
}

TEST(ViewingSphere, PointsAtAnalyticPositions) {
  const Eigen::Vector3d c(0.5, -0.25, 1.0);
  const double r = 2.0;
  EXPECT_TRUE(sp::viewing_sphere_point(0, 0, c, r).isApprox(c + Eigen::Vector3d(2, 0, 0), 1e-12));
  EXPECT_TRUE(sp::viewing_sphere_point(90, 0, c, r).isApprox(c + Eigen::Vector3d(0, 2, 0), 1e-12));
  EXPECT_TRUE(sp::viewing_sphere_point(180, 0, c, r).isApprox(c + Eigen::Vector3d(-2, 0, 0), 1e-12));
  EXPECT_TRUE(sp::viewing_sphere_point(37, 90, c, r).isApprox(c + Eigen::Vector3d(0, 0, 2), 1e-12));
  // alpha = 45, beta = 30: (cos 30 cos 45, cos 30 sin 45, sin 30) r = (sqrt(6)/4, sqrt(6)/4, 1/2) * 2.
  const Eigen::Vector3d expected = c + Eigen::Vector3d(std::sqrt(6.0) / 2, std::sqrt(6.0) / 2, 1.0);
  EXPECT_TRUE(sp::viewing_sphere_point(45, 30, c, r).isApprox(expected, 1e-12));
}

TEST(LookAt, FrameIsOrthonormalAndLooksAtTheCentre) {
  const Eigen::Vector3d c(0.1, 0.2, 0.3);
  for (double alpha : {-170.0, -45.0, 0.0, 33.0, 120.0, 359.0}) {
    for (double beta : {-89.0, -30.0, 0.0, 10.0, 60.0, 90.0}) {
      const Eigen::Isometry3d pose = sp::look_at_pose(alpha, beta, c, 1.5);
      const Eigen::Matrix3d r = pose.linear();
      EXPECT_TRUE((r.transpose() * r).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
      EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
      EXPECT_TRUE(pose.translation().isApprox(sp::viewing_sphere_point(alpha, beta, c, 1.5), 1e-12));
      const Eigen::Vector3d to_centre = (c - pose.translation()).normalized();
      EXPECT_NEAR(r.col(2).dot(to_centre), 1.0, 1e-12) << alpha << ", " << beta;
      // The centre projects to the principal point.
      const sp::Camera camera(sp::Intrinsics{}, pose);
      EXPECT_TRUE(camera.project(c).isApprox(Eigen::Vector2d(320, 240), 1e-9));
    }
  }
}

TEST(LookAt, EquatorialCameraHasImageYDown) {
  // On the equator the image y axis (OpenCV: down) is world -z, and x is horizontal.
  for (double alpha : {0.0, 90.0, 200.0}) {
    const Eigen::Isometry3d pose = sp::look_at_pose(alpha, 0.0, Eigen::Vector3d::Zero(), 1.0);
    EXPECT_TRUE(pose.linear().col(1).isApprox(-Eigen::Vector3d::UnitZ(), 1e-12));
    EXPECT_NEAR(pose.linear().col(0).z(), 0.0, 1e-12);
  }
  // A point above the centre appears above it in the image (smaller v).
  const sp::Camera camera(sp::Intrinsics{}, sp::look_at_pose(0.0, 0.0, Eigen::Vector3d::Zero(), 1.0));
  EXPECT_LT(camera.project(Eigen::Vector3d(0, 0, 0.1)).y(), 240.0);
}

TEST(LookAt, RejectsBadRadius) {
  EXPECT_THROW(sp::look_at_pose(0, 0, Eigen::Vector3d::Zero(), 0.0), sp::InvalidArgument);
  EXPECT_THROW(sp::look_at_pose(0, 0, Eigen::Vector3d::Zero(), -1.0), sp::InvalidArgument);
  EXPECT_THROW(sp::look_at_pose(NAN, 0, Eigen::Vector3d::Zero(), 1.0), sp::InvalidArgument);
}
