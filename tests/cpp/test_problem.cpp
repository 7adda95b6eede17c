#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "nsga2_fixtures.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/parallel.hpp"
#include "sensorplan/problem.hpp"

using namespace sensorplan;
using sensorplan::fixtures::zdt_settings;

namespace {
// Counts evaluations per thread in per-thread slots sized by reserve_threads.
class ThreadAware : public ParallelProblem {
 public:
  ThreadAware() : ParallelProblem(2, Eigen::VectorXd::Zero(3), Eigen::VectorXd::Ones(3)) {}
  std::vector<long> per_thread;
  bool out_of_range = false;

 protected:
  void reserve_threads(int threads) override {
    per_thread.resize(static_cast<size_t>(std::max<int>(threads, int(per_thread.size()))), 0);
  }
  double evaluate_one(const double* x, double* f, int thread) override {
    if (thread >= static_cast<int>(per_thread.size()))
      out_of_range = true;
    else
      ++per_thread[static_cast<size_t>(thread)];
    f[0] = x[0];
    f[1] = 1 - x[0] + x[1] + x[2];
    return 0;
  }
};
}  // namespace

TEST(ParallelProblem, PerThreadStateIsSizedBeforeEachBatch) {
  ThreadAware problem;
  Nsga2Settings s = zdt_settings(5);
  s.pop_size = 40;
  s.threads = 2;
  Nsga2 engine(problem, s);
  run_nsga2(engine, s, {});
  EXPECT_FALSE(problem.out_of_range);
  EXPECT_EQ(problem.per_thread.size(), static_cast<size_t>(resolve_threads(2)));
  long total = 0;
  for (long c : problem.per_thread) total += c;
  EXPECT_EQ(total, engine.evaluations());
}
