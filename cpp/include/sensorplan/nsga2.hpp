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

#include <Eigen/Core>
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sensorplan/problem.hpp"
#include "sensorplan/random.hpp"
#include "sensorplan/sorting.hpp"

namespace sensorplan {

struct Nsga2Settings {
  int pop_size = 100;
  int generations = 250;
  std::uint64_t seed = 1;
  double crossover_prob = 0.9;
  double crossover_eta = 20.0;
  double mutation_prob = -1.0;  // per variable; < 0 means 1 / n_var
  double mutation_eta = 20.0;
  int threads = 0;  // <= 0: all available
  bool record_history = false;
  std::string checkpoint_path;  // empty: no checkpoints
  int checkpoint_every = 0;     // generations between checkpoints (0: only at the end of the run)
  bool resume = false;          // continue from checkpoint_path (which must exist)
  std::string checkpoint_tag;   // user fingerprint stored in and checked against the checkpoint
  // Seconds from the engine's construction (0: none): run_nsga2 stops after the last generation
  // that ends within it; generations stays an upper bound. Such a run depends on the machine's
  // speed; replaying its generation count without a limit gives the same result.
  double time_limit = 0;
  // Plans placed first in the initial population (at most pop_size rows, within the bounds); the
  // rest are drawn at random as always (the draws are made for every row either way, so a run with
  // no initial plans is the paper's).
  RowMatrixXd initial;
  // Survival takes an individual whose genes equal, bit for bit, those of one earlier in the pool
  // (the parents, then the offspring in order) only when the distinct ones do not fill the
  // population: copies (a child neither crossed nor mutated, genes written back by a repair) would
  // otherwise crowd the front. Off: the paper's (mu + lambda) survival.
  bool eliminate_duplicates = false;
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

  // Writes the whole state atomically (checkpoint.hpp).
  void save_checkpoint(const std::string& path) const;

  // When the engine was constructed (the start of a time limit).
  std::chrono::steady_clock::time_point started() const { return started_; }

  // The state a generation changes, to undo one that ended past a time limit. Timings are not
  // restored: they count the work done.
  struct Snapshot {
    int generation = 0;
    long evaluations = 0;
    std::array<std::uint64_t, 4> random_state{};
    Population parents;
    size_t history_size = 0;
  };
  Snapshot snapshot() const;
  void restore(const Snapshot& s);

 private:
  void initialise();
  void load_checkpoint(const std::string& path);
  void evaluate(long first, long count);
  void make_offspring();
  int tournament(int a, int b);
  void survive();
  void record();

  std::chrono::steady_clock::time_point started_;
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

// How a run ended.
enum class StopReason { generations, callback, time_limit };

// Runs the engine to settings.generations (or until the callback stops it, or until the next
// generation would end past settings.time_limit), writing checkpoints every
// settings.checkpoint_every generations and at the end when a checkpoint path is set. A generation
// is not started when the one before it, repeated, would end past the limit; one that still ends
// past it (slower than its predecessor) is undone, so the engine always holds the last generation
// that ended within the limit.
StopReason run_nsga2(Nsga2& engine, const Nsga2Settings& settings, const GenerationCallback& callback);

}  // namespace sensorplan
