// Arguments and results of the scene's bindings (bind_mesh.cpp, bind_features.cpp,
// bind_environment.cpp, bind_scene.cpp, bind_robot_collision.cpp): points as (N, 3) arrays, rigid
// poses as 4x4 matrices, per-point and per-segment tests in parallel without the GIL.
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "array_args.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan::bindings {

namespace py = pybind11;

using IndexArray = py::array_t<long long, py::array::c_style | py::array::forcecast>;

// Rows of an (N, 3) array.
template <typename Vector, typename Array>
inline std::vector<Vector> rows3(const Array& a, const char* name) {
  if (a.ndim() != 2 || a.shape(1) != 3) {
    SENSORPLAN_THROW(InvalidArgument, name, " must have shape (N, 3), got ndim ", a.ndim());
  }
  std::vector<Vector> out(static_cast<std::size_t>(a.shape(0)));
  auto r = a.template unchecked<2>();
  for (py::ssize_t i = 0; i < a.shape(0); ++i) {
    for (int k = 0; k < 3; ++k) out[static_cast<std::size_t>(i)][k] = static_cast<typename Vector::Scalar>(r(i, k));
  }
  return out;
}

inline DoubleArray points_array(const std::vector<Eigen::Vector3d>& points) {
  DoubleArray out({static_cast<py::ssize_t>(points.size()), py::ssize_t{3}});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) w(static_cast<py::ssize_t>(i), k) = points[i][k];
  }
  return out;
}

inline py::array_t<bool> bool_array(const std::vector<std::uint8_t>& flags, std::vector<py::ssize_t> shape) {
  py::array_t<bool> out(shape);
  bool* w = out.mutable_data();
  for (std::size_t i = 0; i < flags.size(); ++i) w[i] = flags[i] != 0;
  return out;
}

inline Eigen::Isometry3d rigid_pose(const Eigen::Matrix4d& m, const char* name) {
  const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
  if (!m.allFinite() || !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1)) ||
      !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) || R.determinant() < 0.0) {
    SENSORPLAN_THROW(InvalidArgument, name, " must be a rigid 4x4 transform (rotation, translation, last row 0 0 0 1)");
  }
  Eigen::Isometry3d pose;
  pose.matrix() = m;
  return pose;
}

// One boolean per segment origin_i -> target_i, in parallel without the GIL.
template <typename Test>
inline py::array_t<bool> per_segment(const DoubleArray& origins, const DoubleArray& targets, int threads, Test&& test) {
  const auto o = rows3<Eigen::Vector3d>(origins, "origins");
  const auto t = rows3<Eigen::Vector3d>(targets, "targets");
  if (o.size() != t.size()) {
    SENSORPLAN_THROW(InvalidArgument, "origins and targets differ in length: ", o.size(), " and ", t.size());
  }
  std::vector<std::uint8_t> out(o.size());
  {
    py::gil_scoped_release release;
    parallel_for(static_cast<long>(o.size()), threads, [&](long i, int) {
      const auto k = static_cast<std::size_t>(i);
      out[k] = test(o[k], t[k]);
    });
  }
  return bool_array(out, {static_cast<py::ssize_t>(out.size())});
}

template <typename Test>
inline py::array_t<bool> per_point(const DoubleArray& points, Test&& test) {
  const auto p = rows3<Eigen::Vector3d>(points, "points");
  std::vector<std::uint8_t> out(p.size());
  {
    py::gil_scoped_release release;
    for (std::size_t k = 0; k < p.size(); ++k) out[k] = test(p[k]);
  }
  return bool_array(out, {static_cast<py::ssize_t>(out.size())});
}

}  // namespace sensorplan::bindings
