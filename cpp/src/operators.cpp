#include "sensorplan/operators.hpp"

#include <algorithm>
#include <cmath>

namespace sensorplan {

namespace {

constexpr double kSameValue = 1.0e-14;  // parents closer than this are not crossed (nsga2-v1.1)

// The spread factor beta_q of Eq. 7 for a uniform u; alpha bounds the spread so the child stays
// inside the variable's range (alpha = 2 is the unbounded Eq. 7).
double sbx_spread(double u, double alpha, double eta) {
  const double p = 1.0 / (eta + 1.0);
  return u <= 1.0 / alpha ? std::pow(u * alpha, p) : std::pow(1.0 / (2.0 - u * alpha), p);
}

double wrap(double y, double lo, double hi) {
  const double period = hi - lo;
  double w = std::fmod(y - lo, period);
  if (w < 0) w += period;
  const double out = lo + w;
  return out < hi ? out : lo;
}

}  // namespace

void sbx_crossover(const Problem& problem, double crossover_prob, double crossover_eta, const double* parent1,
                   const double* parent2, double* child1, double* child2, Random& random) {
  const int n = problem.n_var();
  std::copy(parent1, parent1 + n, child1);
  std::copy(parent2, parent2 + n, child2);
  if (random.uniform() > crossover_prob) return;
  for (int i = 0; i < n; ++i) {
    if (random.uniform() > 0.5) continue;
    const double lo = problem.lower()[i], hi = problem.upper()[i];
    const bool periodic = problem.periodic()[i];
    double p1 = parent1[i], p2 = parent2[i];
    if (periodic) {
      // Cross along the shorter arc between the two angles.
      const double period = hi - lo;
      p2 = p1 + std::remainder(p2 - p1, period);
    }
    if (std::fabs(p1 - p2) <= kSameValue) continue;
    const double y1 = std::min(p1, p2), y2 = std::max(p1, p2);
    const double u = random.uniform();
    const double e = crossover_eta + 1.0;
    const double alpha1 = periodic ? 2.0 : 2.0 - std::pow(1.0 + 2.0 * (y1 - lo) / (y2 - y1), -e);
    const double alpha2 = periodic ? 2.0 : 2.0 - std::pow(1.0 + 2.0 * (hi - y2) / (y2 - y1), -e);
    double c1 = 0.5 * ((y1 + y2) - sbx_spread(u, alpha1, crossover_eta) * (y2 - y1));
    double c2 = 0.5 * ((y1 + y2) + sbx_spread(u, alpha2, crossover_eta) * (y2 - y1));
    if (periodic) {
      c1 = wrap(c1, lo, hi);
      c2 = wrap(c2, lo, hi);
    } else {
      c1 = std::clamp(c1, lo, hi);
      c2 = std::clamp(c2, lo, hi);
    }
    if (random.uniform() <= 0.5) std::swap(c1, c2);
    child1[i] = c1;
    child2[i] = c2;
  }
}

void polynomial_mutation(const Problem& problem, double mutation_prob, double mutation_eta, double* x, Random& random) {
  for (int i = 0; i < problem.n_var(); ++i) {
    if (random.uniform() > mutation_prob) continue;
    const double lo = problem.lower()[i], hi = problem.upper()[i];
    const bool periodic = problem.periodic()[i];
    // Distances to the bounds as fractions of the range; a periodic variable has none (Eq. 8 as is).
    const double to_lower = periodic ? 1.0 : (x[i] - lo) / (hi - lo);
    const double to_upper = periodic ? 1.0 : (hi - x[i]) / (hi - lo);
    const double u = random.uniform();
    const double e = mutation_eta + 1.0;
    double delta;
    if (u <= 0.5) {
      const double v = 2.0 * u + (1.0 - 2.0 * u) * std::pow(1.0 - to_lower, e);
      delta = std::pow(v, 1.0 / e) - 1.0;
    } else {
      const double v = 2.0 * (1.0 - u) + 2.0 * (u - 0.5) * std::pow(1.0 - to_upper, e);
      delta = 1.0 - std::pow(v, 1.0 / e);
    }
    const double y = x[i] + delta * (hi - lo);
    x[i] = periodic ? wrap(y, lo, hi) : std::clamp(y, lo, hi);
  }
}

}  // namespace sensorplan
