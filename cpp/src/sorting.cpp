#include "sensorplan/sorting.hpp"

#include <algorithm>
#include <limits>
#include <numeric>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

bool dominates(const Eigen::Ref<const RowMatrixXd>& F, int a, int b) {
  bool strictly = false;
  for (Eigen::Index m = 0; m < F.cols(); ++m) {
    if (F(a, m) > F(b, m)) return false;
    if (F(a, m) < F(b, m)) strictly = true;
  }
  return strictly;
}

// Two objectives (Jensen 2003's sweep): visit by (f1, f2) ascending; every earlier point has f1 <= the
// current one, and the last point placed in a front has that front's smallest f2, so whether a front
// dominates the point is one comparison, and that is monotone over the fronts: binary search.
void sort_two_objectives(const Eigen::Ref<const RowMatrixXd>& F, std::vector<int>& feasible, std::vector<int>& rank,
                         int& n_fronts) {
  std::sort(feasible.begin(), feasible.end(), [&](int a, int b) {
    if (F(a, 0) != F(b, 0)) return F(a, 0) < F(b, 0);
    if (F(a, 1) != F(b, 1)) return F(a, 1) < F(b, 1);
    return a < b;
  });
  std::vector<int> last;  // last member of each front
  for (int p : feasible) {
    auto front_dominates = [&](int q) { return F(q, 1) < F(p, 1) || (F(q, 1) == F(p, 1) && F(q, 0) < F(p, 0)); };
    const auto it = std::partition_point(last.begin(), last.end(), front_dominates);
    rank[p] = static_cast<int>(it - last.begin());
    if (it == last.end())
      last.push_back(p);
    else
      *it = p;
  }
  n_fronts = static_cast<int>(last.size());
}

// Deb 2002's fast non-dominated sort, O(M N^2).
void sort_general(const Eigen::Ref<const RowMatrixXd>& F, const std::vector<int>& feasible, std::vector<int>& rank,
                  int& n_fronts) {
  const size_t n = feasible.size();
  std::vector<std::vector<int>> dominated(n);
  std::vector<int> count(n, 0), current, next;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      if (dominates(F, feasible[i], feasible[j])) {
        dominated[i].push_back(static_cast<int>(j));
        ++count[j];
      } else if (dominates(F, feasible[j], feasible[i])) {
        dominated[j].push_back(static_cast<int>(i));
        ++count[i];
      }
    }
  for (size_t i = 0; i < n; ++i)
    if (count[i] == 0) current.push_back(static_cast<int>(i));
  n_fronts = 0;
  while (!current.empty()) {
    next.clear();
    for (int i : current) {
      rank[feasible[i]] = n_fronts;
      for (int j : dominated[i])
        if (--count[j] == 0) next.push_back(j);
    }
    std::swap(current, next);
    ++n_fronts;
  }
}

}  // namespace

void non_dominated_sort(const Eigen::Ref<const RowMatrixXd>& F, const Eigen::Ref<const Eigen::VectorXd>& violation,
                        Fronts& fronts) {
  const int n = static_cast<int>(F.rows());
  if (violation.size() != n)
    SENSORPLAN_THROW(InvalidArgument, "violation has ", violation.size(), " entries for ", n, " individuals");
  fronts.rank.assign(static_cast<size_t>(n), 0);
  std::vector<int> feasible, infeasible;
  for (int i = 0; i < n; ++i) (violation[i] > 0 ? infeasible : feasible).push_back(i);
  int n_fronts = 0;
  if (F.cols() == 2)
    sort_two_objectives(F, feasible, fronts.rank, n_fronts);
  else
    sort_general(F, feasible, fronts.rank, n_fronts);
  // Infeasible solutions follow all feasible fronts, one front per distinct violation value.
  std::stable_sort(infeasible.begin(), infeasible.end(), [&](int a, int b) { return violation[a] < violation[b]; });
  for (size_t k = 0; k < infeasible.size(); ++k) {
    if (k > 0 && violation[infeasible[k]] != violation[infeasible[k - 1]]) ++n_fronts;
    fronts.rank[infeasible[k]] = n_fronts;
  }
  if (!infeasible.empty()) ++n_fronts;
  // Counting sort by rank keeps each front's members in index order.
  fronts.start.assign(static_cast<size_t>(n_fronts) + 1, 0);
  for (int r : fronts.rank) ++fronts.start[r + 1];
  std::partial_sum(fronts.start.begin(), fronts.start.end(), fronts.start.begin());
  fronts.members.resize(static_cast<size_t>(n));
  std::vector<int> fill(fronts.start.begin(), fronts.start.end() - 1);
  for (int i = 0; i < n; ++i) fronts.members[fill[fronts.rank[i]]++] = i;
}

void crowding_distance(const Eigen::Ref<const RowMatrixXd>& F, const std::vector<int>& members,
                       std::vector<double>& distance) {
  const size_t n = members.size();
  distance.assign(n, 0.0);
  if (n <= 2) {
    distance.assign(n, std::numeric_limits<double>::infinity());
    return;
  }
  std::vector<int> order(n);
  for (Eigen::Index m = 0; m < F.cols(); ++m) {
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      const double fa = F(members[a], m), fb = F(members[b], m);
      return fa != fb ? fa < fb : members[a] < members[b];
    });
    const double lo = F(members[order.front()], m), hi = F(members[order.back()], m);
    if (!(hi > lo)) continue;  // a flat objective has no extremes and says nothing about crowding
    distance[order.front()] = distance[order.back()] = std::numeric_limits<double>::infinity();
    for (size_t k = 1; k + 1 < n; ++k)
      distance[order[k]] += (F(members[order[k + 1]], m) - F(members[order[k - 1]], m)) / (hi - lo);
  }
}

}  // namespace sensorplan
