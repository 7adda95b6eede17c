#include "sensorplan/nsga2.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"
#include "sensorplan/problems.hpp"

using namespace sensorplan;

namespace {

// ---------------------------------------------------------------- independent reference versions

// Constrained domination written from its definition (Deb 2002, §VI).
bool constrained_dominates(const RowMatrixXd& F, const Eigen::VectorXd& v, int a, int b) {
  if (v[a] == 0 && v[b] > 0) return true;
  if (v[a] > 0 && v[b] == 0) return false;
  if (v[a] > 0 && v[b] > 0) return v[a] < v[b];
  bool better = false;
  for (int m = 0; m < F.cols(); ++m) {
    if (F(a, m) > F(b, m)) return false;
    better = better || F(a, m) < F(b, m);
  }
  return better;
}

// Ranks by peeling: front k is every remaining point that no remaining point dominates.
std::vector<int> brute_force_ranks(const RowMatrixXd& F, const Eigen::VectorXd& v) {
  const int n = static_cast<int>(F.rows());
  std::vector<int> rank(n, -1);
  for (int k = 0, left = n; left > 0; ++k) {
    std::vector<int> front;
    for (int i = 0; i < n; ++i) {
      if (rank[i] >= 0) continue;
      bool dominated = false;
      for (int j = 0; j < n && !dominated; ++j)
        dominated = rank[j] < 0 && j != i && constrained_dominates(F, v, j, i);
      if (!dominated) front.push_back(i);
    }
    for (int i : front) rank[i] = k;
    left -= static_cast<int>(front.size());
  }
  return rank;
}

// Crowding by linear scans: neighbours in the (value, index) order of each objective.
std::vector<double> brute_force_crowding(const RowMatrixXd& F, const std::vector<int>& members) {
  const double inf = std::numeric_limits<double>::infinity();
  const size_t n = members.size();
  std::vector<double> d(n, 0.0);
  if (n <= 2) return std::vector<double>(n, inf);
  auto before = [&](int m, size_t a, size_t b) {  // a precedes b
    const double fa = F(members[a], m), fb = F(members[b], m);
    return fa < fb || (fa == fb && members[a] < members[b]);
  };
  for (int m = 0; m < F.cols(); ++m) {
    double lo = inf, hi = -inf;
    for (int i : members) lo = std::min(lo, F(i, m)), hi = std::max(hi, F(i, m));
    for (size_t i = 0; i < n; ++i) {
      long prev = -1, next = -1;
      for (size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        if (before(m, j, i) && (prev < 0 || before(m, static_cast<size_t>(prev), j))) prev = long(j);
        if (before(m, i, j) && (next < 0 || before(m, j, static_cast<size_t>(next)))) next = long(j);
      }
      if (!(hi > lo)) continue;
      if (prev < 0 || next < 0) d[i] = inf;
      else d[i] += (F(members[next], m) - F(members[prev], m)) / (hi - lo);
    }
  }
  return d;
}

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

// Random objective sets with many exact ties (values on a coarse grid), duplicated rows, an optional
// flat objective and some infeasible rows with tied violations.
void random_set(Random& random, int n, int m, bool flat, bool constrained, RowMatrixXd& F,
                Eigen::VectorXd& v) {
  F.resize(n, m);
  v.setZero(n);
  for (int i = 0; i < n; ++i) {
    if (i > 0 && random.uniform() < 0.15) {
      F.row(i) = F.row(static_cast<Eigen::Index>(random.below(static_cast<std::uint64_t>(i))));
      continue;
    }
    for (int k = 0; k < m; ++k) F(i, k) = flat && k == m - 1 ? 3.0 : double(random.below(6));
    if (constrained && random.uniform() < 0.3) v[i] = double(1 + random.below(3));
  }
}

}  // namespace

// ------------------------------------------------------------------------------ sorting, crowding

TEST(NonDominatedSort, MatchesBruteForceOnRandomSetsWithTiesDuplicatesAndConstraints) {
  Random random(7);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + static_cast<int>(random.below(60));
    const int m = 2 + static_cast<int>(random.below(3));
    RowMatrixXd F;
    Eigen::VectorXd v;
    random_set(random, n, m, trial % 5 == 0, trial % 2 == 0, F, v);
    Fronts fronts;
    non_dominated_sort(F, v, fronts);
    ASSERT_EQ(fronts.rank, brute_force_ranks(F, v)) << "trial " << trial << " m=" << m;
    for (int k = 0; k < fronts.count(); ++k)
      for (int j = fronts.start[k]; j < fronts.start[k + 1]; ++j) {
        EXPECT_EQ(fronts.rank[fronts.members[j]], k);
        if (j > fronts.start[k]) {
          EXPECT_LT(fronts.members[j - 1], fronts.members[j]);
        }
      }
  }
}

TEST(NonDominatedSort, ContinuousValuesTwoObjectives) {
  Random random(11);
  RowMatrixXd F(400, 2);
  for (int i = 0; i < F.rows(); ++i) F.row(i) << random.uniform(), random.uniform();
  Eigen::VectorXd v = Eigen::VectorXd::Zero(F.rows());
  Fronts fronts;
  non_dominated_sort(F, v, fronts);
  EXPECT_EQ(fronts.rank, brute_force_ranks(F, v));
}

TEST(CrowdingDistance, MatchesBruteForceIncludingFlatObjectivesAndDuplicates) {
  Random random(3);
  for (int trial = 0; trial < 300; ++trial) {
    const int n = 1 + static_cast<int>(random.below(30));
    const int m = 1 + static_cast<int>(random.below(3));
    RowMatrixXd F;
    Eigen::VectorXd v;
    random_set(random, n, m, trial % 3 == 0, false, F, v);
    std::vector<int> members;
    for (int i = 0; i < n; ++i)
      if (random.uniform() < 0.8) members.push_back(i);
    std::vector<double> d;
    crowding_distance(F, members, d);
    const auto expected = brute_force_crowding(F, members);
    ASSERT_EQ(d.size(), expected.size());
    for (size_t i = 0; i < d.size(); ++i) {
      ASSERT_FALSE(std::isnan(d[i]));
      if (std::isinf(expected[i])) EXPECT_TRUE(std::isinf(d[i]));
      else EXPECT_NEAR(d[i], expected[i], 1e-12);
    }
  }
}

TEST(CrowdingDistance, FlatObjectivesContributeNothing) {
  RowMatrixXd F = RowMatrixXd::Constant(5, 2, 1.5);
  std::vector<double> d;
  crowding_distance(F, {0, 1, 2, 3, 4}, d);
  EXPECT_EQ(d, std::vector<double>(5, 0.0));
  F.col(0) << 0.0, 1.0, 3.0, 4.0, 8.0;  // gaps / range: (3-0)/8, (4-1)/8, (8-3)/8
  crowding_distance(F, {0, 1, 2, 3, 4}, d);
  EXPECT_TRUE(std::isinf(d[0]) && std::isinf(d[4]));
  EXPECT_DOUBLE_EQ(d[1], 3.0 / 8);
  EXPECT_DOUBLE_EQ(d[2], 3.0 / 8);
  EXPECT_DOUBLE_EQ(d[3], 5.0 / 8);
}

// -------------------------------------------------------------------------------------- operators

namespace {
class Box : public ParallelProblem {
 public:
  Box(double lo, double hi, bool periodic)
      : ParallelProblem(1, Eigen::VectorXd::Constant(1, lo), Eigen::VectorXd::Constant(1, hi),
                        {periodic}) {}

 protected:
  double evaluate_one(const double* x, double* f, int) override {
    f[0] = x[0];
    return 0;
  }
};
}  // namespace

// Far from the bounds, Eq. 7's spread factor beta = |c1 - c2| / |p1 - p2| has
// P(beta <= b) = b^(eta+1) / 2 for b <= 1 and P(beta >= b) = b^-(eta+1) / 2 for b >= 1.
TEST(Sbx, SpreadFactorFollowsEq7) {
  Box box(-1e6, 1e6, false);
  Random random(5);
  const double eta = 2.0;
  int crossed = 0, below = 0, above = 0;
  for (int t = 0; t < 200000; ++t) {
    double p1 = 0.0, p2 = 1.0, c1, c2;
    sbx_crossover(box, 1.0, eta, &p1, &p2, &c1, &c2, random);
    if (c1 == p1 && c2 == p2) continue;  // this variable was not crossed (probability 0.5)
    ++crossed;
    EXPECT_NEAR(c1 + c2, 1.0, 1e-6);  // Eq. 7 keeps the parents' mean
    const double beta = std::fabs(c1 - c2);
    below += beta <= 0.8;
    above += beta >= 1.5;
  }
  EXPECT_NEAR(crossed / 200000.0, 0.5, 0.01);
  EXPECT_NEAR(double(below) / crossed, std::pow(0.8, eta + 1) / 2, 0.006);
  EXPECT_NEAR(double(above) / crossed, std::pow(1.5, -(eta + 1)) / 2, 0.006);
}

TEST(Sbx, ChildrenStayInsideBoundsAndPeriodicCrossesTheShortArc) {
  Box bounded(0.0, 1.0, false), periodic(0.0, 360.0, true);
  Random random(9);
  for (int t = 0; t < 20000; ++t) {
    double p1 = random.uniform() * 1e-3, p2 = 1.0 - random.uniform() * 1e-3, c1, c2;
    sbx_crossover(bounded, 1.0, 0.5, &p1, &p2, &c1, &c2, random);
    ASSERT_TRUE(c1 >= 0.0 && c1 <= 1.0 && c2 >= 0.0 && c2 <= 1.0);
    double a1 = 350.0, a2 = 10.0, d1, d2;
    sbx_crossover(periodic, 1.0, 20.0, &a1, &a2, &d1, &d2, random);
    ASSERT_TRUE(d1 >= 0.0 && d1 < 360.0 && d2 >= 0.0 && d2 < 360.0);
    ASSERT_TRUE(d1 < 60.0 || d1 > 300.0) << d1;  // near 0/360, not near 180
  }
}

// Eq. 8 far from the bounds: P(delta <= d) = (1 + d)^(eta+1) / 2 for d in [-1, 0].
TEST(PolynomialMutation, PerturbationFollowsEq8AndStaysInBounds) {
  Box box(0.0, 1.0, false);
  Random random(13);
  const double eta = 20.0;
  int small = 0, mutated = 0, n = 200000;
  for (int t = 0; t < n; ++t) {
    double x = 0.5;
    polynomial_mutation(box, 0.5, eta, &x, random);
    if (x == 0.5) continue;
    ++mutated;
    small += x - 0.5 <= -0.05;
  }
  EXPECT_NEAR(double(mutated) / n, 0.5, 0.01);
  EXPECT_NEAR(double(small) / mutated, std::pow(0.95, eta + 1) / 2, 0.005);
  for (int t = 0; t < 20000; ++t) {
    double x = t % 2 ? 1e-9 : 1.0 - 1e-9;
    polynomial_mutation(box, 1.0, 0.0, &x, random);
    ASSERT_TRUE(x >= 0.0 && x <= 1.0);
  }
  Box periodic(-180.0, 180.0, true);
  for (int t = 0; t < 20000; ++t) {
    double x = 179.0;
    polynomial_mutation(periodic, 1.0, 1.0, &x, random);
    ASSERT_TRUE(x >= -180.0 && x < 180.0);
  }
}

TEST(RandomGenerator, UniformAndBelowAreInRangeAndUnbiased) {
  Random random(1);
  std::vector<int> counts(7, 0);
  double sum = 0;
  for (int i = 0; i < 70000; ++i) {
    const double u = random.uniform();
    ASSERT_TRUE(u >= 0.0 && u < 1.0);
    sum += u;
    ++counts[random.below(7)];
  }
  EXPECT_NEAR(sum / 70000, 0.5, 0.005);
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

// ------------------------------------------------------------------------------------------ engine

namespace {
Nsga2Settings zdt_settings(int generations) {
  Nsga2Settings s;
  s.pop_size = 100;
  s.generations = generations;
  s.seed = 42;
  return s;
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
    for (int j = 0; j < front.rows(); ++j)
      nearest[i] = std::min(nearest[i], (front.row(j) - pop.F.row(i)).norm());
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

TEST(Nsga2, ResumedRunEndsBitIdenticalToAnUninterruptedOne) {
  auto zdt2 = make_zdt(2, 30);
  const std::string path = ::testing::TempDir() + "nsga2_resume.ckpt";
  std::remove(path.c_str());
  Nsga2Settings s = zdt_settings(30);
  s.record_history = true;
  Nsga2 whole(*zdt2, s);
  run_nsga2(whole, s, {});

  Nsga2Settings first = s;
  first.checkpoint_path = path;
  first.checkpoint_every = 5;
  Nsga2 interrupted(*zdt2, first);
  int on_disk_at_7 = -1;
  run_nsga2(interrupted, first, [&](const Nsga2& e) {
    if (e.generation() == 7) {
      Nsga2Settings peek = first;
      peek.resume = true;
      on_disk_at_7 = Nsga2(*zdt2, peek).generation();
    }
    return e.generation() == 12;
  });
  EXPECT_EQ(on_disk_at_7, 5);

  Nsga2Settings second = first;
  second.resume = true;
  Nsga2 resumed(*zdt2, second);
  EXPECT_EQ(resumed.generation(), 12);
  run_nsga2(resumed, second, {});
  EXPECT_EQ(resumed.generation(), 30);
  EXPECT_EQ(resumed.evaluations(), whole.evaluations());
  EXPECT_TRUE(resumed.population().X == whole.population().X);
  EXPECT_TRUE(resumed.population().F == whole.population().F);
  ASSERT_EQ(resumed.history().size(), whole.history().size());
  EXPECT_TRUE(resumed.history()[20].X == whole.history()[20].X);
  std::remove(path.c_str());
}

TEST(Nsga2, RefusesForeignMissingOrDamagedCheckpoints) {
  auto zdt1 = make_zdt(1, 30);
  const std::string path = ::testing::TempDir() + "nsga2_foreign.ckpt";
  Nsga2Settings s = zdt_settings(3);
  s.checkpoint_path = path;
  s.checkpoint_tag = "scenario-a";
  Nsga2 engine(*zdt1, s);
  run_nsga2(engine, s, {});

  Nsga2Settings r = s;
  r.resume = true;
  auto zdt1_20 = make_zdt(1, 20);
  EXPECT_THROW(Nsga2(*zdt1_20, r), InvalidArgument);
  r.checkpoint_tag = "scenario-b";
  EXPECT_THROW(Nsga2(*zdt1, r), InvalidArgument);
  r.checkpoint_tag = "scenario-a";
  r.pop_size = 50;
  EXPECT_THROW(Nsga2(*zdt1, r), InvalidArgument);
  r.pop_size = 100;
  EXPECT_EQ(Nsga2(*zdt1, r).generation(), 3);

  {  // cut the file short
    std::ifstream in(path, std::ios::binary);
    std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size() / 2));
  }
  EXPECT_THROW(Nsga2(*zdt1, r), ParseError);
  std::remove(path.c_str());
  EXPECT_THROW(Nsga2(*zdt1, r), FileNotFound);
}

namespace {
class Broken : public ParallelProblem {
 public:
  explicit Broken(double objective, double violation)
      : ParallelProblem(2, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Ones(2)),
        objective_(objective), violation_(violation) {}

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
    if (thread >= static_cast<int>(per_thread.size())) out_of_range = true;
    else ++per_thread[static_cast<size_t>(thread)];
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
