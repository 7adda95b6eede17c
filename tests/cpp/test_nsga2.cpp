#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>
#include <utility>
#include <vector>

#include "nsga2_fixtures.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/problems.hpp"

using namespace sensorplan;
using sensorplan::fixtures::zdt_settings;

namespace {

// Exact hypervolume of a 2-objective set for a reference point.
double hypervolume_2d(RowMatrixXd F, double r1, double r2) {
  std::vector<std::pair<double, double>> p;
  for (int i = 0; i < F.rows(); ++i)
    if (F(i, 0) < r1 && F(i, 1) < r2) p.emplace_back(F(i, 0), F(i, 1));
  std::sort(p.begin(), p.end());
  double hv = 0, best2 = r2;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].second >= best2) continue;
    hv += (r1 - p[i].first) * (best2 - p[i].second);
    best2 = p[i].second;
  }
  return hv;
}

struct RunResult {
  RowMatrixXd X, F;
  int generation;
  long evaluations;
};

RunResult run(Problem& p, const Nsga2Settings& s, const GenerationCallback& cb = {}) {
  Nsga2 engine(p, s);
  run_nsga2(engine, s, cb);
  return {engine.population().X, engine.population().F, engine.generation(), engine.evaluations()};
}
}  // namespace

// The true front is represented by as many points as the population, evenly spaced in f1 (100
// points cannot dominate all that the continuous front does). The analytic hypervolume of the
// continuous front f2 = 1 - sqrt(f1) to (1.1, 1.1) is int_0^1 (0.1 + sqrt(f1)) df1 + 0.11.
TEST(Nsga2, Zdt1ReachesTheTrueFrontsHypervolume) {
  auto zdt1 = make_zdt(1, 30);
  EXPECT_NEAR(hypervolume_2d(zdt1->pareto_front(20000), 1.1, 1.1), 0.1 + 2.0 / 3.0 + 0.11, 1e-4);
  const RunResult r = run(*zdt1, zdt_settings(250));
  const double true_hv = hypervolume_2d(zdt1->pareto_front(100), 1.1, 1.1);
  EXPECT_GT(hypervolume_2d(r.F, 1.1, 1.1), 0.99 * true_hv);
  EXPECT_EQ(r.evaluations, 100L * 251);
}

TEST(Nsga2, TnkEndsAllFeasibleOnItsFront) {
  auto tnk = make_tnk();
  Nsga2Settings s = zdt_settings(250);
  Nsga2 engine(*tnk, s);
  run_nsga2(engine, s, {});
  const RowMatrixXd front = tnk->pareto_front(5000);
  const auto& pop = engine.population();
  std::vector<double> nearest(static_cast<size_t>(pop.X.rows()), 1e9);
  for (int i = 0; i < pop.X.rows(); ++i) {
    EXPECT_EQ(pop.violation[i], 0.0);
    EXPECT_EQ(pop.rank[i], 0);
    for (int j = 0; j < front.rows(); ++j) nearest[i] = std::min(nearest[i], (front.row(j) - pop.F.row(i)).norm());
  }
  std::sort(nearest.begin(), nearest.end());
  EXPECT_LT(nearest[nearest.size() / 2], 1e-3);  // median distance to the front
  EXPECT_LT(nearest.back(), 0.02);
  EXPECT_GT(hypervolume_2d(pop.F, 1.2, 1.2), 0.98 * hypervolume_2d(front, 1.2, 1.2));
}

TEST(Nsga2, BitIdenticalForAnyThreadCountAndRepeatable) {
  auto zdt3 = make_zdt(3, 30);
  zdt3->set_parallel_grain(1);  // split even a batch of 100 over the threads
  Nsga2Settings s = zdt_settings(15);
  s.threads = 1;
  const RunResult one = run(*zdt3, s);
  s.threads = 2;
  const RunResult two = run(*zdt3, s);
  const RunResult again = run(*zdt3, s);
  EXPECT_TRUE(one.X == two.X && one.F == two.F);
  EXPECT_TRUE(two.X == again.X);
  s.seed = 43;
  EXPECT_FALSE(run(*zdt3, s).X == one.X);
}

TEST(Nsga2, OddPopulationAndManyObjectives) {
  auto dtlz2 = make_dtlz(2, 12, 3);
  Nsga2Settings s = zdt_settings(100);
  s.pop_size = 37;
  const RunResult r = run(*dtlz2, s);
  ASSERT_EQ(r.X.rows(), 37);
  // Converged points lie near the unit sphere: sum f^2 = (1 + g)^2 >= 1.
  for (int i = 0; i < r.F.rows(); ++i) {
    EXPECT_GE(r.F.row(i).squaredNorm(), 1.0 - 1e-12);
    EXPECT_LT(r.F.row(i).norm(), 1.1);
  }
}

TEST(Nsga2, CallbackStopsTheRun) {
  auto zdt1 = make_zdt(1, 10);
  Nsga2Settings s = zdt_settings(50);
  s.record_history = true;
  Nsga2 engine(*zdt1, s);
  std::vector<int> seen;
  run_nsga2(engine, s, [&](const Nsga2& e) {
    seen.push_back(e.generation());
    return e.generation() == 5;
  });
  EXPECT_EQ(engine.generation(), 5);
  EXPECT_EQ(engine.evaluations(), 600);
  EXPECT_EQ(seen, (std::vector<int>{0, 1, 2, 3, 4, 5}));
  ASSERT_EQ(engine.history().size(), 6u);
  EXPECT_EQ(engine.history()[3].evaluations, 400);
  EXPECT_TRUE(engine.history().back().X == engine.population().X);
}

// Each generation takes at least 5 ms (the callback sleeps), so 10^6 of them cannot fit in 0.2 s:
// the limit stops the run, the callback never sees an undone generation, and a run of the
// generations kept, without a limit, ends bit for bit where the limited one did; so does the
// undo itself (a snapshot restored after one more generation).
TEST(Nsga2, TimeLimitStopsAfterTheLastGenerationWithinItAndReplaysExactly) {
  auto zdt1 = make_zdt(1, 10);
  Nsga2Settings s = zdt_settings(1000000);
  s.pop_size = 20;
  s.time_limit = 0.2;
  s.record_history = true;
  Nsga2 limited(*zdt1, s);
  std::vector<int> seen;
  const StopReason reason = run_nsga2(limited, s, [&](const Nsga2& e) {
    seen.push_back(e.generation());
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    return false;
  });
  EXPECT_EQ(reason, StopReason::time_limit);
  const int kept = limited.generation();
  ASSERT_GT(kept, 0);
  ASSERT_LT(kept, 1000000);
  EXPECT_EQ(static_cast<int>(seen.size()), kept + 1);
  EXPECT_EQ(limited.history().size(), static_cast<size_t>(kept + 1));
  Nsga2Settings replay_settings = s;
  replay_settings.time_limit = 0;
  replay_settings.generations = kept;
  Nsga2 replay(*zdt1, replay_settings);
  EXPECT_EQ(run_nsga2(replay, replay_settings, {}), StopReason::generations);
  EXPECT_TRUE(replay.population().X == limited.population().X);
  EXPECT_TRUE(replay.population().F == limited.population().F);
  EXPECT_EQ(replay.evaluations(), limited.evaluations());

  const Nsga2::Snapshot before = replay.snapshot();
  replay.step();
  replay.restore(before);
  replay.step();
  Nsga2Settings one_more = replay_settings;
  one_more.generations = kept + 1;
  Nsga2 straight(*zdt1, one_more);
  run_nsga2(straight, one_more, {});
  EXPECT_TRUE(replay.population().X == straight.population().X);
  EXPECT_EQ(replay.generation(), kept + 1);
}

namespace {
class Broken : public ParallelProblem {
 public:
  explicit Broken(double objective, double violation)
      : ParallelProblem(2, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2)),
        objective_(objective),
        violation_(violation) {}

 protected:
  double evaluate_one(const double* x, double* f, int) override {
    f[0] = x[0];
    f[1] = objective_;
    return violation_;
  }
  double objective_, violation_;
};
}  // namespace

TEST(Nsga2, RejectsNonFiniteObjectivesNegativeViolationsAndBadSettings) {
  Nsga2Settings s = zdt_settings(2);
  Broken nan_objective(std::nan(""), 0.0), negative_violation(1.0, -1.0);
  EXPECT_THROW(Nsga2(nan_objective, s), InvalidArgument);
  EXPECT_THROW(Nsga2(negative_violation, s), InvalidArgument);
  Broken fine(1.0, 0.0);
  Nsga2Settings bad = s;
  bad.pop_size = 1;
  EXPECT_THROW(Nsga2(fine, bad), InvalidArgument);
  bad = s;
  bad.crossover_prob = 1.5;
  EXPECT_THROW(Nsga2(fine, bad), InvalidArgument);
  bad = s;
  bad.resume = true;
  EXPECT_THROW(Nsga2(fine, bad), InvalidArgument);
  EXPECT_NO_THROW(Nsga2(fine, s));
}
