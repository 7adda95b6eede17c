#include "sensorplan/problems.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "sensorplan/errors.hpp"

namespace sensorplan {

namespace {

constexpr double kPi = 3.14159265358979323846;

void check_front_size(int k) {
  if (k < 2) SENSORPLAN_THROW(InvalidArgument, "a front sample needs k >= 2 points, got ", k);
}

// f1 sampled evenly over the union of the intervals [a_i, b_i], endpoints included.
Eigen::VectorXd sample_intervals(const std::vector<std::pair<double, double>>& intervals, int k) {
  double total = 0;
  for (const auto& [a, b] : intervals) total += b - a;
  Eigen::VectorXd f1(k);
  for (int i = 0; i < k; ++i) {
    double t = total * i / (k - 1);
    size_t j = 0;
    while (j + 1 < intervals.size() && t > intervals[j].second - intervals[j].first) {
      t -= intervals[j].second - intervals[j].first;
      ++j;
    }
    f1[i] = std::min(intervals[j].first + t, intervals[j].second);
  }
  return f1;
}

// Das & Dennis (1998) lattice on the unit simplex: all points with coordinates in {0, 1/h, ..., 1}.
RowMatrixXd simplex_lattice(int n_obj, int k) {
  auto count = [n_obj](int h) {  // C(h + M - 1, M - 1)
    double c = 1;
    for (int i = 1; i < n_obj; ++i) c = c * (h + i) / i;
    return c;
  };
  int h = 1;
  while (count(h) < k) ++h;
  std::vector<std::vector<int>> points;
  std::vector<int> current(static_cast<size_t>(n_obj), 0);
  auto fill = [&](auto&& self, int dim, int left) -> void {
    if (dim == n_obj - 1) {
      current[dim] = left;
      points.push_back(current);
      return;
    }
    for (int v = left; v >= 0; --v) {
      current[dim] = v;
      self(self, dim + 1, left - v);
    }
  };
  fill(fill, 0, h);
  RowMatrixXd out(static_cast<Eigen::Index>(points.size()), n_obj);
  for (size_t i = 0; i < points.size(); ++i)
    for (int m = 0; m < n_obj; ++m) out(static_cast<Eigen::Index>(i), m) = double(points[i][m]) / h;
  return out;
}

class Zdt : public TestProblem {
 public:
  Zdt(int which, int n_var) : TestProblem(2, lower_bounds(which, n_var), upper_bounds(which, n_var)), which_(which) {}

  std::string name() const override { return "zdt" + std::to_string(which_); }

  RowMatrixXd pareto_front(int k) const override {
    check_front_size(k);
    Eigen::VectorXd f1;
    if (which_ == 3)  // the five segments of ZDT3's front (Zitzler et al. 2000; Deb 2001, p. 357)
      f1 = sample_intervals({{0.0, 0.0830015349},
                             {0.1822287280, 0.2577623634},
                             {0.4093136748, 0.4538821041},
                             {0.6183967944, 0.6525117038},
                             {0.8233317983, 0.8518328654}},
                            k);
    else if (which_ == 6)  // min over x1 of 1 - exp(-4 x1) sin^6(6 pi x1)
      f1 = Eigen::VectorXd::LinSpaced(k, 0.2807753191, 1.0);
    else
      f1 = Eigen::VectorXd::LinSpaced(k, 0.0, 1.0);
    RowMatrixXd front(k, 2);
    for (int i = 0; i < k; ++i) {
      front(i, 0) = f1[i];
      front(i, 1) = second_objective(f1[i], 1.0);  // g = 1 on the front
    }
    return front;
  }

 protected:
  double evaluate_one(const double* x, double* f, int) override {
    const int n = n_var();
    double f1 = x[0], sum = 0;
    switch (which_) {
      case 4:
        for (int i = 1; i < n; ++i) sum += x[i] * x[i] - 10.0 * std::cos(4.0 * kPi * x[i]);
        f[0] = f1;
        f[1] = second_objective(f1, 1.0 + 10.0 * (n - 1) + sum);
        return 0.0;
      case 6:
        for (int i = 1; i < n; ++i) sum += x[i];
        f1 = 1.0 - std::exp(-4.0 * x[0]) * std::pow(std::sin(6.0 * kPi * x[0]), 6);
        f[0] = f1;
        f[1] = second_objective(f1, 1.0 + 9.0 * std::pow(sum / (n - 1), 0.25));
        return 0.0;
      default:
        for (int i = 1; i < n; ++i) sum += x[i];
        f[0] = f1;
        f[1] = second_objective(f1, 1.0 + 9.0 * sum / (n - 1));
        return 0.0;
    }
  }

 private:
  static int check(int which, int n_var) {
    if (which != 1 && which != 2 && which != 3 && which != 4 && which != 6)
      SENSORPLAN_THROW(InvalidArgument, "ZDT problems are 1, 2, 3, 4 and 6, got ", which);
    if (n_var < 2) SENSORPLAN_THROW(InvalidArgument, "ZDT needs n_var >= 2, got ", n_var);
    return n_var;
  }
  static Eigen::VectorXd lower_bounds(int which, int n_var) {
    Eigen::VectorXd lo = Eigen::VectorXd::Zero(check(which, n_var));
    if (which == 4) lo.tail(n_var - 1).setConstant(-5.0);
    return lo;
  }
  static Eigen::VectorXd upper_bounds(int which, int n_var) {
    Eigen::VectorXd hi = Eigen::VectorXd::Ones(check(which, n_var));
    if (which == 4) hi.tail(n_var - 1).setConstant(5.0);
    return hi;
  }
  // f2 = g h(f1, g)
  double second_objective(double f1, double g) const {
    const double r = f1 / g;
    switch (which_) {
      case 2:
      case 6:
        return g * (1.0 - r * r);
      case 3:
        return g * (1.0 - std::sqrt(r) - r * std::sin(10.0 * kPi * f1));
      default:
        return g * (1.0 - std::sqrt(r));
    }
  }

  int which_;
};

class Dtlz : public TestProblem {
 public:
  Dtlz(int which, int n_var, int n_obj)
      : TestProblem(n_obj, Eigen::VectorXd::Zero(check(which, n_var, n_obj)), Eigen::VectorXd::Ones(n_var)),
        which_(which) {}

  std::string name() const override { return "dtlz" + std::to_string(which_); }

  RowMatrixXd pareto_front(int k) const override {
    check_front_size(k);
    RowMatrixXd front = simplex_lattice(n_obj(), k);
    if (which_ == 1) return 0.5 * front;  // the hyperplane sum f = 1/2
    front.rowwise().normalize();          // DTLZ2: the unit sphere's positive orthant
    return front;
  }

 protected:
  double evaluate_one(const double* x, double* f, int) override {
    const int n = n_var(), m_obj = n_obj(), k = n - m_obj + 1;
    double g = 0;
    for (int i = m_obj - 1; i < n; ++i) {
      const double d = x[i] - 0.5;
      g += which_ == 1 ? d * d - std::cos(20.0 * kPi * d) : d * d;
    }
    if (which_ == 1) g = 100.0 * (k + g);
    // f_m = scale * prod_{j < M-1-m} a(x_j) * b(x_{M-1-m}) with (a, b) = (x, 1-x) or (cos, sin).
    const double scale = which_ == 1 ? 0.5 * (1.0 + g) : 1.0 + g;
    for (int m = 0; m < m_obj; ++m) {
      double v = scale;
      for (int j = 0; j < m_obj - 1 - m; ++j) v *= which_ == 1 ? x[j] : std::cos(0.5 * kPi * x[j]);
      if (m > 0) {
        const double y = x[m_obj - 1 - m];
        v *= which_ == 1 ? 1.0 - y : std::sin(0.5 * kPi * y);
      }
      f[m] = v;
    }
    return 0.0;
  }

 private:
  static int check(int which, int n_var, int n_obj) {
    if (which != 1 && which != 2) SENSORPLAN_THROW(InvalidArgument, "DTLZ problems are 1 and 2, got ", which);
    if (n_obj < 2 || n_var < n_obj)
      SENSORPLAN_THROW(InvalidArgument, "DTLZ needs n_obj >= 2 and n_var >= n_obj, got n_obj=", n_obj,
                       ", n_var=", n_var);
    return n_var;
  }
  int which_;
};

// TNK: minimise (x1, x2) subject to
//   g1 = x1^2 + x2^2 - 1 - 0.1 cos(16 atan(x1 / x2)) >= 0,   g2 = 0.5 - (x1-0.5)^2 - (x2-0.5)^2 >= 0.
class Tnk : public TestProblem {
 public:
  Tnk() : TestProblem(2, Eigen::VectorXd::Zero(2), Eigen::VectorXd::Constant(2, kPi)) {}

  std::string name() const override { return "tnk"; }

  // The front is the part of g1's boundary r(theta)^2 = 1 + 0.1 cos(16 (pi/2 - theta)) (polar,
  // theta from the x1 axis) that satisfies g2 and is not dominated: sampled finely, filtered, thinned.
  RowMatrixXd pareto_front(int k) const override {
    check_front_size(k);
    const int samples = 200000;
    std::vector<std::pair<double, double>> points;
    for (int i = 0; i <= samples; ++i) {
      const double theta = 0.5 * kPi * i / samples;
      const double r = std::sqrt(1.0 + 0.1 * std::cos(16.0 * (0.5 * kPi - theta)));
      const double x1 = r * std::cos(theta), x2 = r * std::sin(theta);
      if ((x1 - 0.5) * (x1 - 0.5) + (x2 - 0.5) * (x2 - 0.5) <= 0.5) points.emplace_back(x1, x2);
    }
    std::sort(points.begin(), points.end());
    std::vector<std::pair<double, double>> front;
    for (const auto& p : points)
      if (front.empty() || p.second < front.back().second) front.push_back(p);
    RowMatrixXd out(k, 2);
    for (int i = 0; i < k; ++i) {
      const auto& p = front[static_cast<size_t>(i) * (front.size() - 1) / (k - 1)];
      out(i, 0) = p.first;
      out(i, 1) = p.second;
    }
    return out;
  }

 protected:
  double evaluate_one(const double* x, double* f, int) override {
    f[0] = x[0];
    f[1] = x[1];
    // atan2 is atan(x1 / x2) on the domain and defined at x2 = 0.
    const double g1 = x[0] * x[0] + x[1] * x[1] - 1.0 - 0.1 * std::cos(16.0 * std::atan2(x[0], x[1]));
    const double g2 = 0.5 - (x[0] - 0.5) * (x[0] - 0.5) - (x[1] - 0.5) * (x[1] - 0.5);
    return std::max(0.0, -g1) + std::max(0.0, -g2);
  }
};

}  // namespace

std::unique_ptr<TestProblem> make_zdt(int which, int n_var) { return std::make_unique<Zdt>(which, n_var); }
std::unique_ptr<TestProblem> make_dtlz(int which, int n_var, int n_obj) {
  return std::make_unique<Dtlz>(which, n_var, n_obj);
}
std::unique_ptr<TestProblem> make_tnk() { return std::make_unique<Tnk>(); }

}  // namespace sensorplan
