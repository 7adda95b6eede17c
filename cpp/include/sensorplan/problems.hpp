// Benchmark problems with known Pareto fronts, to check the engine against:
//   ZDT1-4, ZDT6 — Zitzler, Deb & Thiele, "Comparison of multiobjective evolutionary algorithms:
//                  empirical results", Evolutionary Computation 8(2), 2000;
//   DTLZ1, DTLZ2 — Deb, Thiele, Laumanns & Zitzler, "Scalable test problems for evolutionary
//                  multiobjective optimization", 2005;
//   TNK          — Tanaka et al. 1995, a constrained problem (Deb 2002, NSGA-II paper, Table V).
#pragma once

#include <memory>
#include <string>
#include <utility>

#include "sensorplan/problem.hpp"

namespace sensorplan {

// Their evaluations take nanoseconds: by default only batches of thousands are split over threads.
class TestProblem : public ParallelProblem {
 public:
  template <typename... Args>
  explicit TestProblem(Args&&... args) : ParallelProblem(std::forward<Args>(args)...) {
    set_parallel_grain(2048);
  }
  virtual std::string name() const = 0;
  // Points of the true Pareto front, one per row: exactly k for two objectives (ordered by the
  // first objective), for more the smallest Das-Dennis simplex lattice with at least k points.
  virtual RowMatrixXd pareto_front(int k) const = 0;
};

// which in {1, 2, 3, 4, 6}; n_var >= 2 (usual: 30 for ZDT1-3, 10 for ZDT4 and ZDT6).
std::unique_ptr<TestProblem> make_zdt(int which, int n_var);
// which in {1, 2}; n_obj >= 2, n_var >= n_obj (usual: n_obj + 4 for DTLZ1, n_obj + 9 for DTLZ2).
std::unique_ptr<TestProblem> make_dtlz(int which, int n_var, int n_obj);
// Two variables in [0, pi], two constraints aggregated into one violation.
std::unique_ptr<TestProblem> make_tnk();

}  // namespace sensorplan
