// The problem interface of the engine (nsga2.hpp): a box-bounded multi-objective problem with one
// aggregated constraint violation, evaluated a batch at a time, or one individual at a time in
// parallel (ParallelProblem).
#pragma once

#include <Eigen/Core>
#include <vector>

namespace sensorplan {

// Populations are contiguous row-major arrays: one row per individual.
using RowMatrixXd = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// A box-bounded problem with n_obj objectives to minimise and one aggregated constraint violation
// (0 = feasible, > 0 = how much the constraints are violated). Derive from it and implement
// evaluate(), or derive from ParallelProblem and implement evaluate_one().
class Problem {
 public:
  // periodic[i] marks variable i as an angle that wraps around [lower_i, upper_i) (an azimuth)
  // instead of being clamped to its bounds; empty means none.
  Problem(int n_obj, Eigen::VectorXd lower, Eigen::VectorXd upper, std::vector<bool> periodic = {});
  virtual ~Problem() = default;

  int n_var() const { return static_cast<int>(lower_.size()); }
  int n_obj() const { return n_obj_; }
  const Eigen::VectorXd& lower() const { return lower_; }
  const Eigen::VectorXd& upper() const { return upper_; }
  const std::vector<bool>& periodic() const { return periodic_; }

  // Fills row i of F (n x n_obj) and violation[i] for each row i of X (n x n_var), with up to
  // `threads` threads (<= 0: all). The outputs are preallocated. Each row's result must depend on
  // that row alone, so that the engine's result does not depend on the thread count.
  virtual void evaluate(const Eigen::Ref<const RowMatrixXd>& X, Eigen::Ref<RowMatrixXd> F,
                        Eigen::Ref<Eigen::VectorXd> violation, int threads) = 0;

  // Lamarckian repair: the engine calls this on every new batch (initial population, offspring)
  // just before evaluate(), and a problem may move each row to the genes it actually evaluates (the
  // planner's write-back of repaired viewpoints). As with evaluate(), each row's result must depend
  // on that row alone. Default: the genes stay as they are.
  virtual void repair(Eigen::Ref<RowMatrixXd> X, int threads) {
    (void)X;
    (void)threads;
  }

 private:
  int n_obj_;
  Eigen::VectorXd lower_, upper_;
  std::vector<bool> periodic_;
};

// A Problem evaluated one individual at a time, in parallel over the batch. `thread` (in
// [0, threads)) indexes per-thread state such as solvers that must not be shared.
class ParallelProblem : public Problem {
 public:
  using Problem::Problem;
  void evaluate(const Eigen::Ref<const RowMatrixXd>& X, Eigen::Ref<RowMatrixXd> F,
                Eigen::Ref<Eigen::VectorXd> violation, int threads) override;

  // Fewest individuals per thread worth a parallel region. Waking threads costs microseconds (and
  // milliseconds on a busy machine), so a problem that evaluates in nanoseconds sets this high.
  long parallel_grain() const { return parallel_grain_; }
  void set_parallel_grain(long grain) { parallel_grain_ = grain < 1 ? 1 : grain; }

 protected:
  // Called before each parallel batch with the number of threads it will use, so a problem can
  // size its per-thread state (solvers, scratch) before evaluate_one(..., thread) indexes it.
  virtual void reserve_threads(int threads) { (void)threads; }
  // Writes the n_obj objectives of x (n_var values) to f and returns the constraint violation.
  virtual double evaluate_one(const double* x, double* f, int thread) = 0;

 private:
  long parallel_grain_ = 1;
};

}  // namespace sensorplan
