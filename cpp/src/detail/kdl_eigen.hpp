// Conversion of KDL frames to Eigen, shared by the robot (robot.cpp), the URDF conversion (urdf.cpp)
// and the IK (ik.cpp).
#pragma once

#include <Eigen/Geometry>
#include <kdl/frames.hpp>

namespace sensorplan::detail {

inline Eigen::Isometry3d to_eigen(const KDL::Frame& f) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) t.linear()(r, c) = f.M(r, c);
    t.translation()(r) = f.p(r);
  }
  return t;
}

}  // namespace sensorplan::detail
