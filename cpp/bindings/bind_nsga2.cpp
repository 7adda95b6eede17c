// The NSGA-II engine. The run happens with the GIL released; it is taken back only between
// generations (Ctrl-C check, the user's callback) and for a Python-defined problem's evaluation,
// which therefore runs serially on the calling thread.
#include <memory>
#include <string>

#include <pybind11/eigen.h>
#include <pybind11/functional.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/nsga2.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

// A problem whose evaluation is a Python callable: (N, n_var) array -> F (N, n_obj), or
// (F, violations (N,)).
class CallableProblem : public Problem {
 public:
  CallableProblem(py::function function, Eigen::VectorXd lower, Eigen::VectorXd upper, int n_obj,
                  std::vector<bool> periodic)
      : Problem(n_obj, std::move(lower), std::move(upper), std::move(periodic)),
        function_(std::move(function)) {}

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
    const auto f = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(objectives);
    if (!f || f.ndim() != 2 || f.shape(0) != X.rows() || f.shape(1) != n_obj())
      SENSORPLAN_THROW(InvalidArgument, "the problem's function must return objectives of shape (",
                       X.rows(), ", ", n_obj(), ")", shape_of(objectives));
    F = Eigen::Map<const RowMatrixXd>(f.data(), X.rows(), n_obj());
    if (violations.is_none()) {
      violation.setZero();
      return;
    }
    const auto v = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(violations);
    if (!v || v.ndim() != 1 || v.shape(0) != X.rows())
      SENSORPLAN_THROW(InvalidArgument, "the problem's function must return violations of shape (",
                       X.rows(), ",)", shape_of(violations));
    violation = Eigen::Map<const Eigen::VectorXd>(v.data(), X.rows());
  }

 private:
  static std::string shape_of(const py::object& o) {
    if (!py::hasattr(o, "shape")) return detail::concat(", got ", std::string(py::str(py::type::of(o))));
    return detail::concat(", got shape ", std::string(py::str(o.attr("shape"))));
  }
  py::function function_;
};

template <typename T>
py::array_t<T> to_array(const std::vector<T>& v) {
  return py::array_t<T>(static_cast<py::ssize_t>(v.size()), v.data());
}

py::dict population_record(int generation, long evaluations, const RowMatrixXd& X,
                           const RowMatrixXd& F, const Eigen::VectorXd& violation) {
  py::dict d;
  d["generation"] = generation;
  d["evaluations"] = evaluations;
  d["X"] = X;
  d["F"] = F;
  d["violations"] = violation;
  return d;
}

py::dict run(Problem& problem, const Nsga2Settings& settings, const py::object& callback) {
  std::unique_ptr<Nsga2> engine;
  {
    py::gil_scoped_release release;
    engine = std::make_unique<Nsga2>(problem, settings);
    run_nsga2(*engine, settings, [&](const Nsga2& e) {
      py::gil_scoped_acquire gil;
      if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // Ctrl-C: KeyboardInterrupt
      if (callback.is_none()) return false;
      const auto& p = e.population();
      const py::object stop = callback(e.generation(), p.X, p.F, p.violation, e.evaluations());
      const int truth = PyObject_IsTrue(stop.ptr());
      if (truth < 0) throw py::error_already_set();
      return truth == 1;
    });
  }
  const Population& p = engine->population();
  py::dict out = population_record(engine->generation(), engine->evaluations(), p.X, p.F,
                                   p.violation);
  out["rank"] = to_array(p.rank);
  out["crowding"] = to_array(p.crowding);
  py::list history;
  for (const auto& h : engine->history())
    history.append(population_record(h.generation, h.evaluations, h.X, h.F, h.violation));
  out["history"] = history;
  const Nsga2Timings& t = engine->timings();
  py::dict timings;
  timings["evaluation"] = t.evaluation;
  timings["sorting"] = t.sorting;
  timings["crowding"] = t.crowding;
  timings["variation"] = t.variation;
  timings["total"] = t.total;
  out["timings"] = timings;
  return out;
}

}  // namespace

void register_nsga2(py::module_& m) {
  py::class_<CallableProblem, Problem>(m, "CallableProblem")
      .def(py::init<py::function, Eigen::VectorXd, Eigen::VectorXd, int, std::vector<bool>>(),
           py::arg("function"), py::arg("lower"), py::arg("upper"), py::arg("n_obj"),
           py::arg("periodic") = std::vector<bool>{});

  m.def(
      "nsga2",
      [](Problem& problem, int pop_size, int generations, std::uint64_t seed, double crossover_prob,
         double crossover_eta, double mutation_prob, double mutation_eta, int threads,
         bool record_history, std::string checkpoint_path, int checkpoint_every, bool resume,
         std::string checkpoint_tag, py::object callback) {
        Nsga2Settings s;
        s.pop_size = pop_size;
        s.generations = generations;
        s.seed = seed;
        s.crossover_prob = crossover_prob;
        s.crossover_eta = crossover_eta;
        s.mutation_prob = mutation_prob;
        s.mutation_eta = mutation_eta;
        s.threads = threads;
        s.record_history = record_history;
        s.checkpoint_path = std::move(checkpoint_path);
        s.checkpoint_every = checkpoint_every;
        s.resume = resume;
        s.checkpoint_tag = std::move(checkpoint_tag);
        return run(problem, s, callback);
      },
      py::arg("problem"), py::arg("pop_size"), py::arg("generations"), py::arg("seed"),
      py::arg("crossover_prob"), py::arg("crossover_eta"), py::arg("mutation_prob"),
      py::arg("mutation_eta"), py::arg("threads"), py::arg("record_history"),
      py::arg("checkpoint_path"), py::arg("checkpoint_every"), py::arg("resume"),
      py::arg("checkpoint_tag"), py::arg("callback"));

  m.def(
      "non_dominated_sort",
      [](const RowMatrixXd& F, const Eigen::VectorXd& violation) {
        Fronts fronts;
        non_dominated_sort(F, violation, fronts);
        return to_array(fronts.rank);
      },
      py::arg("F"), py::arg("violation"));

  m.def(
      "crowding_distance",
      [](const RowMatrixXd& F) {
        std::vector<int> members(static_cast<size_t>(F.rows()));
        for (size_t i = 0; i < members.size(); ++i) members[i] = static_cast<int>(i);
        std::vector<double> distance;
        crowding_distance(F, members, distance);
        return to_array(distance);
      },
      py::arg("F"));
}

}  // namespace sensorplan::bindings
