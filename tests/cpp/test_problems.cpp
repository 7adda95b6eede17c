#include <gtest/gtest.h>

#include <cmath>

#include "sensorplan/errors.hpp"
#include "sensorplan/problems.hpp"

using namespace sensorplan;

namespace {
RowMatrixXd evaluate(TestProblem& p, const RowMatrixXd& X) {
  RowMatrixXd F(X.rows(), p.n_obj());
  Eigen::VectorXd v(X.rows());
  p.evaluate(X, F, v, 1);
  return F;
}
constexpr double kPi = 3.14159265358979323846;
}  // namespace

// On the Pareto set (x2..xn = 0, g = 1) ZDT1-3 give f2 = 1 - sqrt(f1), 1 - f1^2,
// 1 - sqrt(f1) - f1 sin(10 pi f1) (Zitzler, Deb & Thiele 2000).
TEST(Zdt, ParetoSetMapsOntoTheAnalyticFront) {
  for (int which : {1, 2, 3}) {
    auto p = make_zdt(which, 30);
    RowMatrixXd X = RowMatrixXd::Zero(11, 30);
    for (int i = 0; i <= 10; ++i) X(i, 0) = i / 10.0;
    const RowMatrixXd F = evaluate(*p, X);
    for (int i = 0; i <= 10; ++i) {
      const double f1 = i / 10.0;
      const double f2 = which == 1   ? 1 - std::sqrt(f1)
                        : which == 2 ? 1 - f1 * f1
                                     : 1 - std::sqrt(f1) - f1 * std::sin(10 * kPi * f1);
      EXPECT_DOUBLE_EQ(F(i, 0), f1);
      EXPECT_NEAR(F(i, 1), f2, 1e-14);
    }
  }
}

TEST(Zdt, KnownValuesOffTheFront) {
  auto zdt1 = make_zdt(1, 3);
  RowMatrixXd X(1, 3);
  X << 0.25, 0.5, 0.5;  // g = 1 + 9 * 1 / 2 = 5.5; f2 = 5.5 (1 - sqrt(0.25 / 5.5))
  EXPECT_NEAR(evaluate(*zdt1, X)(0, 1), 5.5 * (1 - std::sqrt(0.25 / 5.5)), 1e-14);
  auto zdt4 = make_zdt(4, 10);
  RowMatrixXd Y = RowMatrixXd::Zero(1, 10);
  Y(0, 0) = 0.36;  // Rastrigin part is -10 per variable at 0: g = 1 + 90 - 90 = 1
  EXPECT_NEAR(evaluate(*zdt4, Y)(0, 1), 1 - 0.6, 1e-12);
  EXPECT_EQ(zdt4->lower()[3], -5.0);
  EXPECT_EQ(zdt4->upper()[0], 1.0);
  auto zdt6 = make_zdt(6, 10);
  RowMatrixXd Z = RowMatrixXd::Zero(1, 10);
  Z(0, 0) = 1.0 / 12.0;  // sin(pi / 2) = 1: f1 = 1 - exp(-1/3)
  EXPECT_NEAR(evaluate(*zdt6, Z)(0, 0), 1 - std::exp(-1.0 / 3.0), 1e-14);
}

TEST(Zdt, FrontSamplesLieOnTheFrontAndAreNonDominated) {
  auto zdt3 = make_zdt(3, 30);
  const RowMatrixXd front = zdt3->pareto_front(500);
  ASSERT_EQ(front.rows(), 500);
  for (int i = 0; i < front.rows(); ++i) {
    const double f1 = front(i, 0);
    EXPECT_NEAR(front(i, 1), 1 - std::sqrt(f1) - f1 * std::sin(10 * kPi * f1), 1e-12);
    for (int j = 0; j < front.rows(); ++j)
      ASSERT_FALSE(front(j, 0) <= front(i, 0) && front(j, 1) < front(i, 1) - 1e-12) << i << " " << j;
  }
  const RowMatrixXd zdt6 = make_zdt(6, 10)->pareto_front(3);
  EXPECT_NEAR(zdt6(0, 0), 0.2807753191, 1e-10);
  EXPECT_NEAR(zdt6(0, 1), 1 - 0.2807753191 * 0.2807753191, 1e-10);
}

TEST(Dtlz, ParetoSetLiesOnThePlaneAndTheSphere) {
  auto dtlz1 = make_dtlz(1, 7, 3);
  auto dtlz2 = make_dtlz(2, 12, 3);
  RowMatrixXd X1 = RowMatrixXd::Constant(20, 7, 0.5), X2 = RowMatrixXd::Constant(20, 12, 0.5);
  for (int i = 0; i < 20; ++i) {
    X1(i, 0) = X2(i, 0) = i / 19.0;
    X1(i, 1) = X2(i, 1) = (i * 7 % 20) / 19.0;
  }
  const RowMatrixXd F1 = evaluate(*dtlz1, X1), F2 = evaluate(*dtlz2, X2);
  for (int i = 0; i < 20; ++i) {
    EXPECT_NEAR(F1.row(i).sum(), 0.5, 1e-12);
    EXPECT_NEAR(F2.row(i).norm(), 1.0, 1e-12);
  }
  const RowMatrixXd P1 = dtlz1->pareto_front(91), P2 = dtlz2->pareto_front(91);
  EXPECT_EQ(P1.rows(), 91);  // h = 12 partitions on 3 objectives: C(14, 2) = 91 points
  for (int i = 0; i < P1.rows(); ++i) {
    EXPECT_NEAR(P1.row(i).sum(), 0.5, 1e-12);
    EXPECT_NEAR(P2.row(i).norm(), 1.0, 1e-12);
    EXPECT_GE(P1.row(i).minCoeff(), 0.0);
  }
  EXPECT_EQ(make_dtlz(2, 12, 2)->pareto_front(10).rows(), 10);
}

TEST(Tnk, ViolationAndFront) {
  auto tnk = make_tnk();
  RowMatrixXd X(3, 2);
  X << 0.1, 0.1,  // inside the unit circle: g1 = 0.02 - 1 - 0.1 cos(16 * pi/4) = -1.08
      1.0, 1.0,   // g1 = 2 - 1 - 0.1 cos(4 pi) = 0.9 >= 0; g2 = 0.5 - 0.5 = 0: feasible
      0.0, 3.0;   // g1 = 9 - 1 - 0.1 = 7.9 >= 0; g2 = 0.5 - 0.25 - 6.25 = -6
  RowMatrixXd F(3, 2);
  Eigen::VectorXd v(3);
  tnk->evaluate(X, F, v, 1);
  EXPECT_NEAR(v[0], 1.08, 1e-12);
  EXPECT_NEAR(v[1], 0.0, 1e-12);
  EXPECT_NEAR(v[2], 6.0, 1e-12);
  const RowMatrixXd front = tnk->pareto_front(200);
  RowMatrixXd fv(200, 2);
  Eigen::VectorXd fviol(200);
  tnk->evaluate(front, fv, fviol, 1);
  EXPECT_LT(fviol.maxCoeff(), 1e-9);  // on g1's boundary, inside g2
  EXPECT_GT(front(0, 1), 1.0);        // the front spans from near the x2 axis...
  EXPECT_GT(front(199, 0), 1.0);      // ...to near the x1 axis
}

TEST(Problems, RejectBadDefinitions) {
  EXPECT_THROW(make_zdt(5, 30), InvalidArgument);
  EXPECT_THROW(make_zdt(1, 1), InvalidArgument);
  EXPECT_THROW(make_dtlz(3, 7, 3), InvalidArgument);
  EXPECT_THROW(make_dtlz(1, 2, 3), InvalidArgument);
  EXPECT_THROW(make_zdt(1, 30)->pareto_front(1), InvalidArgument);
}
