// Conversion of numpy arguments with the errors users expect: a wrong shape or a NaN is a ValueError
// naming the argument (pybind11's own Eigen caster reports a TypeError without the name).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "sensorplan/errors.hpp"

namespace sensorplan::bindings {

using DoubleArray = pybind11::array_t<double, pybind11::array::c_style | pybind11::array::forcecast>;

// Any array-like as a C-contiguous float64 array; a TypeError for what numpy cannot convert.
inline DoubleArray as_double_array(const pybind11::handle& obj, const char* name) {
  DoubleArray array = DoubleArray::ensure(obj);
  if (!array) {
    PyErr_Clear();
    throw pybind11::type_error(std::string(name) + " must be an array of numbers");
  }
  return array;
}

inline void require_finite(const DoubleArray& array, const char* name) {
  const double* data = array.data();
  for (pybind11::ssize_t i = 0; i < array.size(); ++i) {
    if (!std::isfinite(data[i])) SENSORPLAN_THROW(InvalidArgument, name, " must be finite (no NaN or inf)");
  }
}

// An (R,) vector when C == 1, else an (R, C) matrix, finite.
template <int R, int C>
Eigen::Matrix<double, R, C> fixed_matrix(const pybind11::handle& obj, const char* name) {
  const DoubleArray array = as_double_array(obj, name);
  const bool shape_ok = C == 1 ? (array.ndim() == 1 && array.shape(0) == R)
                               : (array.ndim() == 2 && array.shape(0) == R && array.shape(1) == C);
  if (!shape_ok) {
    if (C == 1) SENSORPLAN_THROW(InvalidArgument, name, " must have shape (", R, ",)");
    SENSORPLAN_THROW(InvalidArgument, name, " must have shape (", R, ", ", C, ")");
  }
  require_finite(array, name);
  // numpy is row-major, Eigen's default column-major.
  return Eigen::Map<const Eigen::Matrix<double, R, C, (C == 1 ? Eigen::ColMajor : Eigen::RowMajor)>>(array.data());
}

// A batch of `dim`-vectors given as one (dim,) vector or an (N, dim) array, finite.
struct Rows {
  DoubleArray array;
  pybind11::ssize_t count;
  bool single;  // given as one vector: answer with one result, not a batch of one

  const double* row(pybind11::ssize_t i, int dim) const { return array.data() + i * dim; }
  // The result array for `per_row`-shaped outputs: per_row alone, or (N, *per_row) for a batch.
  template <typename T>
  pybind11::array_t<T> output(std::vector<pybind11::ssize_t> per_row) const {
    if (!single) per_row.insert(per_row.begin(), count);
    return pybind11::array_t<T>(per_row);
  }
};

inline Rows rows_of(const pybind11::handle& obj, int dim, const char* name) {
  DoubleArray array = as_double_array(obj, name);
  const bool single = array.ndim() == 1 && array.shape(0) == dim;
  if (!single && !(array.ndim() == 2 && array.shape(1) == dim)) {
    SENSORPLAN_THROW(InvalidArgument, name, " must have shape (", dim, ",) or (N, ", dim, ")");
  }
  require_finite(array, name);
  const pybind11::ssize_t count = single ? 1 : array.shape(0);
  return {std::move(array), count, single};
}

// A std::vector as a new one-dimensional numpy array (a copy).
template <typename T>
inline pybind11::array_t<T> to_array(const std::vector<T>& v) {
  return pybind11::array_t<T>(static_cast<pybind11::ssize_t>(v.size()), v.data());
}

}  // namespace sensorplan::bindings
