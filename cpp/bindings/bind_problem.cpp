// The Problem interface (problem.hpp), and problems whose evaluation is a Python callable.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>
#include <utility>
#include <vector>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/problem.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

// A problem whose evaluation is a Python callable: (N, n_var) array -> F (N, n_obj), or
// (F, violations (N,)).
class CallableProblem : public Problem {
 public:
  CallableProblem(py::function function, Eigen::VectorXd lower, Eigen::VectorXd upper, int n_obj,
                  std::vector<bool> periodic)
      : Problem(n_obj, std::move(lower), std::move(upper), std::move(periodic)), function_(std::move(function)) {}

  void evaluate(const Eigen::Ref<const RowMatrixXd>& X, Eigen::Ref<RowMatrixXd> F,
                Eigen::Ref<Eigen::VectorXd> violation, int) override {
    py::gil_scoped_acquire gil;
    const py::object out = function_(RowMatrixXd(X));
    py::object objectives = out, violations = py::none();
    if (py::isinstance<py::tuple>(out)) {
      const auto t = out.cast<py::tuple>();
      if (t.size() != 2)
        SENSORPLAN_THROW(InvalidArgument, "the problem's function returned a tuple of ", t.size(),
                         " items; expected F or (F, violations)");
      objectives = t[0];
      violations = t[1];
    }
    const auto f = py::array_t < double, py::array::c_style | py::array::forcecast > ::ensure(objectives);
    if (!f || f.ndim() != 2 || f.shape(0) != X.rows() || f.shape(1) != n_obj())
      SENSORPLAN_THROW(InvalidArgument, "the problem's function must return objectives of shape (", X.rows(), ", ",
                       n_obj(), ")", shape_of(objectives));
    F = Eigen::Map<const RowMatrixXd>(f.data(), X.rows(), n_obj());
    if (violations.is_none()) {
      violation.setZero();
      return;
    }
    const auto v = py::array_t < double, py::array::c_style | py::array::forcecast > ::ensure(violations);
    if (!v || v.ndim() != 1 || v.shape(0) != X.rows())
      SENSORPLAN_THROW(InvalidArgument, "the problem's function must return violations of shape (", X.rows(), ",)",
                       shape_of(violations));
    violation = Eigen::Map<const Eigen::VectorXd>(v.data(), X.rows());
  }

 private:
  static std::string shape_of(const py::object& o) {
    if (!py::hasattr(o, "shape")) return detail::concat(", got ", std::string(py::str(py::type::of(o))));
    return detail::concat(", got shape ", std::string(py::str(o.attr("shape"))));
  }
  py::function function_;
};

}  // namespace

void register_problem(py::module_& m) {
  py::class_<Problem>(m, "Problem", "A box-bounded multi-objective problem (C++ interface).")
      .def_property_readonly("n_var", &Problem::n_var)
      .def_property_readonly("n_obj", &Problem::n_obj)
      .def_property_readonly("lower", &Problem::lower)
      .def_property_readonly("upper", &Problem::upper)
      .def_property_readonly("periodic", &Problem::periodic)
      .def(
          "evaluate",
          [](Problem& p, const RowMatrixXd& X, int threads) {
            if (X.cols() != p.n_var())
              SENSORPLAN_THROW(InvalidArgument, "X must have n_var = ", p.n_var(), " columns, got ", X.cols());
            RowMatrixXd F(X.rows(), p.n_obj());
            Eigen::VectorXd violation(X.rows());
            {
              py::gil_scoped_release release;
              p.evaluate(X, F, violation, threads);
            }
            return py::make_tuple(F, violation);
          },
          py::arg("X"), py::arg("threads") = 0,
          "Objectives (N, n_obj) and constraint violations (N,) of the rows of X (N, n_var).");

  py::class_<ParallelProblem, Problem>(m, "ParallelProblem")
      .def_property("parallel_grain", &ParallelProblem::parallel_grain, &ParallelProblem::set_parallel_grain,
                    "Fewest individuals per thread worth a parallel region.");

  py::class_<CallableProblem, Problem>(m, "CallableProblem")
      .def(py::init<py::function, Eigen::VectorXd, Eigen::VectorXd, int, std::vector<bool>>(), py::arg("function"),
           py::arg("lower"), py::arg("upper"), py::arg("n_obj"), py::arg("periodic") = std::vector<bool>{});
}

}  // namespace sensorplan::bindings
