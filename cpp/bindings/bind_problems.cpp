// The benchmark problems (problems.hpp). The Problem interface is in bind_problem.cpp.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/problems.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

void register_problems(py::module_& m) {
  py::class_<TestProblem, ParallelProblem>(m, "TestProblem", "A benchmark problem with a known Pareto front.")
      .def_property_readonly("name", &TestProblem::name)
      .def("pareto_front", &TestProblem::pareto_front, py::arg("k") = 1000,
           "Points of the true Pareto front: exactly k for two objectives (by the first objective), "
           "for more the smallest Das-Dennis lattice with at least k points.")
      .def("__repr__", [](const TestProblem& p) {
        return detail::concat("<sensorplan problem ", p.name(), ": n_var=", p.n_var(), ", n_obj=", p.n_obj(), ">");
      });

  m.def("make_zdt", &make_zdt, py::arg("which"), py::arg("n_var"));
  m.def("make_dtlz", &make_dtlz, py::arg("which"), py::arg("n_var"), py::arg("n_obj"));
  m.def("make_tnk", &make_tnk);
}

}  // namespace sensorplan::bindings
