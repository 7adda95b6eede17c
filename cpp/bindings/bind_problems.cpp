// The Problem interface and the benchmark problems. The engine and Python-defined problems are in
// bind_nsga2.cpp.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/problems.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

void register_problems(py::module_& m) {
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
              SENSORPLAN_THROW(InvalidArgument, "X must have n_var = ", p.n_var(),
                               " columns, got ", X.cols());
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
      .def_property("parallel_grain", &ParallelProblem::parallel_grain,
                    &ParallelProblem::set_parallel_grain,
                    "Fewest individuals per thread worth a parallel region.");

  py::class_<TestProblem, ParallelProblem>(m, "TestProblem",
                                            "A benchmark problem with a known Pareto front.")
      .def_property_readonly("name", &TestProblem::name)
      .def("pareto_front", &TestProblem::pareto_front, py::arg("k") = 1000,
           "Points of the true Pareto front: exactly k for two objectives (by the first objective), "
           "for more the smallest Das-Dennis lattice with at least k points.")
      .def("__repr__", [](const TestProblem& p) {
        return detail::concat("<sensorplan problem ", p.name(), ": n_var=", p.n_var(),
                              ", n_obj=", p.n_obj(), ">");
      });

  m.def("make_zdt", &make_zdt, py::arg("which"), py::arg("n_var"));
  m.def("make_dtlz", &make_dtlz, py::arg("which"), py::arg("n_var"), py::arg("n_obj"));
  m.def("make_tnk", &make_tnk);
}

}  // namespace sensorplan::bindings
