#include "sensorplan/problem.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan {

Problem::Problem(int n_obj, Eigen::VectorXd lower, Eigen::VectorXd upper, std::vector<bool> periodic)
    : n_obj_(n_obj), lower_(std::move(lower)), upper_(std::move(upper)), periodic_(std::move(periodic)) {
  if (n_obj_ < 1) SENSORPLAN_THROW(InvalidArgument, "a problem needs >= 1 objective, got ", n_obj_);
  if (lower_.size() < 1 || lower_.size() != upper_.size())
    SENSORPLAN_THROW(InvalidArgument, "lower and upper bounds must be non-empty and of one size, got ", lower_.size(),
                     " and ", upper_.size());
  if (periodic_.empty()) periodic_.assign(static_cast<size_t>(lower_.size()), false);
  if (periodic_.size() != static_cast<size_t>(lower_.size()))
    SENSORPLAN_THROW(InvalidArgument, "periodic must have one flag per variable (", lower_.size(), "), got ",
                     periodic_.size());
  for (Eigen::Index i = 0; i < lower_.size(); ++i)
    if (!(std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && lower_[i] < upper_[i]))
      SENSORPLAN_THROW(InvalidArgument, "variable ", i, " needs finite bounds lower < upper, got [", lower_[i], ", ",
                       upper_[i], "]");
}

void ParallelProblem::evaluate(const Eigen::Ref<const RowMatrixXd>& X, Eigen::Ref<RowMatrixXd> F,
                               Eigen::Ref<Eigen::VectorXd> violation, int threads) {
  const long n = X.rows();
  const int useful = static_cast<int>(std::max(1L, n / parallel_grain_));
  const int used = std::min(resolve_threads(threads), useful);
  reserve_threads(used);
  parallel_for(n, used,
               [&](long i, int thread) { violation[i] = evaluate_one(X.row(i).data(), F.row(i).data(), thread); });
}

}  // namespace sensorplan
