#include <gtest/gtest.h>

#include <cmath>

#include "sensorplan/operators.hpp"
#include "sensorplan/problem.hpp"
#include "sensorplan/random.hpp"

using namespace sensorplan;

namespace {
class Box : public ParallelProblem {
 public:
  Box(double lo, double hi, bool periodic)
      : ParallelProblem(1, Eigen::VectorXd::Constant(1, lo), Eigen::VectorXd::Constant(1, hi), {periodic}) {}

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
