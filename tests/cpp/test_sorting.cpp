#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "sensorplan/random.hpp"
#include "sensorplan/sorting.hpp"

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
      for (int j = 0; j < n && !dominated; ++j) dominated = rank[j] < 0 && j != i && constrained_dominates(F, v, j, i);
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
      if (prev < 0 || next < 0)
        d[i] = inf;
      else
        d[i] += (F(members[next], m) - F(members[prev], m)) / (hi - lo);
    }
  }
  return d;
}

// Random objective sets with many exact ties (values on a coarse grid), duplicated rows, an optional
// flat objective and some infeasible rows with tied violations.
void random_set(Random& random, int n, int m, bool flat, bool constrained, RowMatrixXd& F, Eigen::VectorXd& v) {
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
      if (std::isinf(expected[i]))
        EXPECT_TRUE(std::isinf(d[i]));
      else
        EXPECT_NEAR(d[i], expected[i], 1e-12);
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
