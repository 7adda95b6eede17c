// Non-dominated sorting and crowding distance (Deb, Pratap, Agarwal, Meyarivan, IEEE TEC 6(2),
// 2002, §III), the ranking that NSGA-II's selection and survival use (nsga2.hpp).
#pragma once

#include <Eigen/Core>
#include <vector>

#include "sensorplan/problem.hpp"

namespace sensorplan {

// Non-dominated fronts in compressed form: front k is members[start[k] .. start[k+1]), each front's
// members in increasing index order; rank[i] is the front of individual i (0 = non-dominated).
struct Fronts {
  std::vector<int> rank, members, start;
  int count() const { return static_cast<int>(start.size()) - 1; }
};

// Constrained domination (Deb 2002, §VI): a feasible solution (violation 0) dominates an infeasible
// one; of two infeasible ones the smaller violation dominates; of two feasible ones Pareto dominance.
// Two objectives: O(N log N) sweep; more: Deb's fast non-dominated sort, O(M N^2).
void non_dominated_sort(const Eigen::Ref<const RowMatrixXd>& F, const Eigen::Ref<const Eigen::VectorXd>& violation,
                        Fronts& fronts);

// Crowding distance (Deb 2002, §III-B) of the rows `members` of F, taken as one front, written to
// distance[k] for members[k]. Per objective the members are ordered by (value, index); the two
// boundary ones get +inf, the others the normalised gap between their neighbours. An objective
// whose range over the front is zero adds 0 to all (it has no extremes). Fronts of one or two: inf.
void crowding_distance(const Eigen::Ref<const RowMatrixXd>& F, const std::vector<int>& members,
                       std::vector<double>& distance);

}  // namespace sensorplan
