// The NSGA-II engine (nsga2.hpp). The run happens with the GIL released; it is taken back only
// between generations (Ctrl-C check, the user's callback) and for a Python-defined problem's
// evaluation, which therefore runs serially on the calling thread.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <memory>
#include <optional>
#include <string>

#include "array_args.hpp"
#include "bindings.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/problem.hpp"

namespace py = pybind11;

namespace sensorplan::bindings {

namespace {

py::dict population_record(int generation, long evaluations, const RowMatrixXd& X, const RowMatrixXd& F,
                           const Eigen::VectorXd& violation) {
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
  StopReason reason = StopReason::generations;
  {
    py::gil_scoped_release release;
    engine = std::make_unique<Nsga2>(problem, settings);
    reason = run_nsga2(*engine, settings, [&](const Nsga2& e) {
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
  py::dict out = population_record(engine->generation(), engine->evaluations(), p.X, p.F, p.violation);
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
  out["stopped_by"] = reason == StopReason::time_limit ? "time_limit"
                      : reason == StopReason::callback ? "callback"
                                                       : "generations";
  return out;
}

}  // namespace

void register_nsga2(py::module_& m) {
  m.def(
      "nsga2",
      [](Problem& problem, int pop_size, int generations, std::uint64_t seed, double crossover_prob,
         double crossover_eta, double mutation_prob, double mutation_eta, int threads, bool record_history,
         std::string checkpoint_path, int checkpoint_every, bool resume, std::string checkpoint_tag,
         py::object callback, double time_limit, std::optional<RowMatrixXd> initial, bool eliminate_duplicates) {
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
        s.time_limit = time_limit;
        if (initial) s.initial = std::move(*initial);
        s.eliminate_duplicates = eliminate_duplicates;
        return run(problem, s, callback);
      },
      py::arg("problem"), py::arg("pop_size"), py::arg("generations"), py::arg("seed"), py::arg("crossover_prob"),
      py::arg("crossover_eta"), py::arg("mutation_prob"), py::arg("mutation_eta"), py::arg("threads"),
      py::arg("record_history"), py::arg("checkpoint_path"), py::arg("checkpoint_every"), py::arg("resume"),
      py::arg("checkpoint_tag"), py::arg("callback"), py::arg("time_limit") = 0.0, py::arg("initial") = py::none(),
      py::arg("eliminate_duplicates") = false);
}

}  // namespace sensorplan::bindings
