// NSGA-II (Deb, Pratap, Agarwal, Meyarivan, IEEE TEC 6(2), 2002), the evolutionary engine of the
// paper's §4.4 and Fig. 1, as a general engine for any Problem: fast non-dominated sorting under
// constrained domination, crowding distance, crowded binary tournament, bounded SBX (Eq. 7) and
// polynomial mutation (Eq. 8) as in Deb's reference C code (nsga2-v1.1), (mu + lambda) survival.
//
// Determinism: all randomness comes from one seeded generator consumed in a fixed order on the
// calling thread; only the evaluation of a batch runs in parallel and each individual's evaluation
// depends on its genes alone. So a run is bit-identical for any thread count, across processes, and
// across a checkpoint and resume.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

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

// xoshiro256** (Blackman & Vigna 2018), seeded through splitmix64. Written out instead of <random>
// so the stream, the doubles drawn from it and the saved state are the same on every platform.
class Random {
 public:
  explicit Random(std::uint64_t seed = 1);
  std::uint64_t next();
  double uniform();                       // in [0, 1), 53 random bits
  std::uint64_t below(std::uint64_t n);   // uniform in [0, n), n > 0, without modulo bias
  bool coin() { return (next() >> 63) != 0; }
  const std::array<std::uint64_t, 4>& state() const { return s_; }
  void set_state(const std::array<std::uint64_t, 4>& s) { s_ = s; }

 private:
  std::array<std::uint64_t, 4> s_;
};

// Non-dominated fronts in compressed form: front k is members[start[k] .. start[k+1]), each front's
// members in increasing index order; rank[i] is the front of individual i (0 = non-dominated).
struct Fronts {
  std::vector<int> rank, members, start;
  int count() const { return static_cast<int>(start.size()) - 1; }
};

// Constrained domination (Deb 2002, §VI): a feasible solution (violation 0) dominates an infeasible
// one; of two infeasible ones the smaller violation dominates; of two feasible ones Pareto dominance.
// Two objectives: O(N log N) sweep; more: Deb's fast non-dominated sort, O(M N^2).
void non_dominated_sort(const Eigen::Ref<const RowMatrixXd>& F,
                        const Eigen::Ref<const Eigen::VectorXd>& violation, Fronts& fronts);

// Crowding distance (Deb 2002, §III-B) of the rows `members` of F, taken as one front, written to
// distance[k] for members[k]. Per objective the members are ordered by (value, index); the two
// boundary ones get +inf, the others the normalised gap between their neighbours. An objective
// whose range over the front is zero adds 0 to all (it has no extremes). Fronts of one or two: inf.
void crowding_distance(const Eigen::Ref<const RowMatrixXd>& F, const std::vector<int>& members,
                       std::vector<double>& distance);

// Bounded SBX (Eq. 7; Deb & Agrawal 1995 with the bounded spread of Deb's nsga2-v1.1): with
// probability crossover_prob per pair, each variable crosses with probability 0.5.
void sbx_crossover(const Problem& problem, double crossover_prob, double crossover_eta,
                   const double* parent1, const double* parent2, double* child1, double* child2,
                   Random& random);

// Bounded polynomial mutation (Eq. 8; nsga2-v1.1): each variable with probability mutation_prob.
void polynomial_mutation(const Problem& problem, double mutation_prob, double mutation_eta,
                         double* x, Random& random);

struct Nsga2Settings {
  int pop_size = 100;
  int generations = 250;
  std::uint64_t seed = 1;
  double crossover_prob = 0.9;
  double crossover_eta = 20.0;
  double mutation_prob = -1.0;  // per variable; < 0 means 1 / n_var
  double mutation_eta = 20.0;
  int threads = 0;              // <= 0: all available
  bool record_history = false;
  std::string checkpoint_path;  // empty: no checkpoints
  int checkpoint_every = 0;     // generations between checkpoints (0: only at the end of the run)
  bool resume = false;          // continue from checkpoint_path (which must exist)
  std::string checkpoint_tag;   // user fingerprint stored in and checked against the checkpoint
};

struct Population {
  RowMatrixXd X, F;
  Eigen::VectorXd violation;
  std::vector<int> rank;
  std::vector<double> crowding;
};

struct GenerationRecord {
  int generation = 0;
  long evaluations = 0;
  RowMatrixXd X, F;
  Eigen::VectorXd violation;
};

// Wall time spent in each part of the generations run so far, in seconds.
struct Nsga2Timings {
  double evaluation = 0, sorting = 0, crowding = 0, variation = 0, total = 0;
};

// The engine, one generation at a time. Generation 0 is the evaluated random initial population;
// each later generation adds pop_size evaluated offspring and keeps the best pop_size of both.
class Nsga2 {
 public:
  // Starts a run: evaluates the initial population, or loads settings.checkpoint_path when
  // settings.resume is set. The problem must outlive the engine.
  Nsga2(Problem& problem, const Nsga2Settings& settings);

  void step();  // one generation
  int generation() const { return generation_; }
  long evaluations() const { return evaluations_; }
  const Population& population() const { return parents_; }
  const std::vector<GenerationRecord>& history() const { return history_; }
  const Nsga2Timings& timings() const { return timings_; }

  // Writes the whole state atomically (a temporary file in the same directory, then rename).
  void save_checkpoint(const std::string& path) const;

 private:
  void initialise();
  void load_checkpoint(const std::string& path);
  void evaluate(long first, long count);
  void make_offspring();
  int tournament(int a, int b);
  void survive();
  void record();
  std::string fingerprint() const;

  Problem& problem_;
  Nsga2Settings settings_;
  double mutation_prob_;
  Random random_;
  int generation_ = 0;
  long evaluations_ = 0;
  Population parents_;
  // Parents in rows [0, N), offspring in rows [N, 2N): the (mu + lambda) pool.
  RowMatrixXd pool_X_, pool_F_;
  Eigen::VectorXd pool_violation_;
  Fronts fronts_;
  std::vector<int> candidates_, selected_;
  std::vector<double> front_crowding_;
  std::vector<GenerationRecord> history_;
  Nsga2Timings timings_;
};

// Called after generation 0 and after every generation; returning true stops the run there.
using GenerationCallback = std::function<bool(const Nsga2& engine)>;

// Runs the engine to settings.generations (or until the callback stops it), writing checkpoints
// every settings.checkpoint_every generations and at the end when a checkpoint path is set.
void run_nsga2(Nsga2& engine, const Nsga2Settings& settings, const GenerationCallback& callback);

}  // namespace sensorplan
