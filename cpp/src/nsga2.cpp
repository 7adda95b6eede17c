#include "sensorplan/nsga2.hpp"

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <numeric>

#include <unistd.h>

#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan {

// ---------------------------------------------------------------------------------------- Problem

Problem::Problem(int n_obj, Eigen::VectorXd lower, Eigen::VectorXd upper,
                 std::vector<bool> periodic)
    : n_obj_(n_obj), lower_(std::move(lower)), upper_(std::move(upper)),
      periodic_(std::move(periodic)) {
  if (n_obj_ < 1) SENSORPLAN_THROW(InvalidArgument, "a problem needs >= 1 objective, got ", n_obj_);
  if (lower_.size() < 1 || lower_.size() != upper_.size())
    SENSORPLAN_THROW(InvalidArgument, "lower and upper bounds must be non-empty and of one size, got ",
                     lower_.size(), " and ", upper_.size());
  if (periodic_.empty()) periodic_.assign(static_cast<size_t>(lower_.size()), false);
  if (periodic_.size() != static_cast<size_t>(lower_.size()))
    SENSORPLAN_THROW(InvalidArgument, "periodic must have one flag per variable (", lower_.size(),
                     "), got ", periodic_.size());
  for (Eigen::Index i = 0; i < lower_.size(); ++i)
    if (!(std::isfinite(lower_[i]) && std::isfinite(upper_[i]) && lower_[i] < upper_[i]))
      SENSORPLAN_THROW(InvalidArgument, "variable ", i, " needs finite bounds lower < upper, got [",
                       lower_[i], ", ", upper_[i], "]");
}

void ParallelProblem::evaluate(const Eigen::Ref<const RowMatrixXd>& X, Eigen::Ref<RowMatrixXd> F,
                               Eigen::Ref<Eigen::VectorXd> violation, int threads) {
  const long n = X.rows();
  const int useful = static_cast<int>(std::max(1L, n / parallel_grain_));
  const int used = std::min(resolve_threads(threads), useful);
  reserve_threads(used);
  parallel_for(n, used, [&](long i, int thread) {
    violation[i] = evaluate_one(X.row(i).data(), F.row(i).data(), thread);
  });
}

// ----------------------------------------------------------------------------------------- Random

namespace {
std::uint64_t splitmix64(std::uint64_t& x) {
  std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
}  // namespace

Random::Random(std::uint64_t seed) {
  for (auto& word : s_) word = splitmix64(seed);
}

std::uint64_t Random::next() {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Random::uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

std::uint64_t Random::below(std::uint64_t n) {
  // Rejection of the top partial block keeps every value equally likely.
  const std::uint64_t limit = std::numeric_limits<std::uint64_t>::max() -
                              std::numeric_limits<std::uint64_t>::max() % n;
  std::uint64_t r;
  do r = next();
  while (r >= limit);
  return r % n;
}

namespace {
void shuffle(std::vector<int>& v, Random& random) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[random.below(i)]);
}
}  // namespace

// ------------------------------------------------------------------------------ Sorting, crowding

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
void sort_two_objectives(const Eigen::Ref<const RowMatrixXd>& F, std::vector<int>& feasible,
                         std::vector<int>& rank, int& n_fronts) {
  std::sort(feasible.begin(), feasible.end(), [&](int a, int b) {
    if (F(a, 0) != F(b, 0)) return F(a, 0) < F(b, 0);
    if (F(a, 1) != F(b, 1)) return F(a, 1) < F(b, 1);
    return a < b;
  });
  std::vector<int> last;  // last member of each front
  for (int p : feasible) {
    auto front_dominates = [&](int q) {
      return F(q, 1) < F(p, 1) || (F(q, 1) == F(p, 1) && F(q, 0) < F(p, 0));
    };
    const auto it = std::partition_point(last.begin(), last.end(), front_dominates);
    rank[p] = static_cast<int>(it - last.begin());
    if (it == last.end()) last.push_back(p);
    else *it = p;
  }
  n_fronts = static_cast<int>(last.size());
}

// Deb 2002's fast non-dominated sort, O(M N^2).
void sort_general(const Eigen::Ref<const RowMatrixXd>& F, const std::vector<int>& feasible,
                  std::vector<int>& rank, int& n_fronts) {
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

void non_dominated_sort(const Eigen::Ref<const RowMatrixXd>& F,
                        const Eigen::Ref<const Eigen::VectorXd>& violation, Fronts& fronts) {
  const int n = static_cast<int>(F.rows());
  if (violation.size() != n)
    SENSORPLAN_THROW(InvalidArgument, "violation has ", violation.size(), " entries for ", n,
                     " individuals");
  fronts.rank.assign(static_cast<size_t>(n), 0);
  std::vector<int> feasible, infeasible;
  for (int i = 0; i < n; ++i) (violation[i] > 0 ? infeasible : feasible).push_back(i);
  int n_fronts = 0;
  if (F.cols() == 2) sort_two_objectives(F, feasible, fronts.rank, n_fronts);
  else sort_general(F, feasible, fronts.rank, n_fronts);
  // Infeasible solutions follow all feasible fronts, one front per distinct violation value.
  std::stable_sort(infeasible.begin(), infeasible.end(),
                   [&](int a, int b) { return violation[a] < violation[b]; });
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

// -------------------------------------------------------------------------------------- Operators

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

void sbx_crossover(const Problem& problem, double crossover_prob, double crossover_eta,
                   const double* parent1, const double* parent2, double* child1, double* child2,
                   Random& random) {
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

void polynomial_mutation(const Problem& problem, double mutation_prob, double mutation_eta,
                         double* x, Random& random) {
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

// ----------------------------------------------------------------------------------------- Engine

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

void check_settings(const Nsga2Settings& s) {
  if (s.pop_size < 2) SENSORPLAN_THROW(InvalidArgument, "pop_size must be >= 2, got ", s.pop_size);
  if (s.generations < 0)
    SENSORPLAN_THROW(InvalidArgument, "generations must be >= 0, got ", s.generations);
  if (!(s.crossover_prob >= 0 && s.crossover_prob <= 1))
    SENSORPLAN_THROW(InvalidArgument, "crossover_prob must be in [0, 1], got ", s.crossover_prob);
  if (!(s.mutation_prob <= 1) || std::isnan(s.mutation_prob))
    SENSORPLAN_THROW(InvalidArgument, "mutation_prob must be in [0, 1], got ", s.mutation_prob);
  if (!(s.crossover_eta >= 0 && std::isfinite(s.crossover_eta)))
    SENSORPLAN_THROW(InvalidArgument, "crossover_eta must be finite and >= 0, got ", s.crossover_eta);
  if (!(s.mutation_eta >= 0 && std::isfinite(s.mutation_eta)))
    SENSORPLAN_THROW(InvalidArgument, "mutation_eta must be finite and >= 0, got ", s.mutation_eta);
  if (s.checkpoint_every < 0)
    SENSORPLAN_THROW(InvalidArgument, "checkpoint_every must be >= 0, got ", s.checkpoint_every);
  if (s.resume && s.checkpoint_path.empty())
    SENSORPLAN_THROW(InvalidArgument, "resume needs a checkpoint_path");
}

}  // namespace

Nsga2::Nsga2(Problem& problem, const Nsga2Settings& settings)
    : problem_(problem), settings_(settings), random_(settings.seed) {
  check_settings(settings);
  mutation_prob_ = settings.mutation_prob < 0 ? 1.0 / problem.n_var() : settings.mutation_prob;
  const Eigen::Index n = settings.pop_size;
  pool_X_.resize(2 * n, problem.n_var());
  pool_F_.resize(2 * n, problem.n_obj());
  pool_violation_.resize(2 * n);
  if (settings.resume) load_checkpoint(settings.checkpoint_path);
  else initialise();
}

void Nsga2::initialise() {
  const auto t0 = Clock::now();
  const int n = settings_.pop_size;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < problem_.n_var(); ++j)
      pool_X_(i, j) = problem_.lower()[j] +
                      random_.uniform() * (problem_.upper()[j] - problem_.lower()[j]);
  evaluate(0, n);
  // The initial population is "selected" whole; its ranks and crowding drive the first tournaments.
  const auto t1 = Clock::now();
  non_dominated_sort(pool_F_.topRows(n), pool_violation_.head(n), fronts_);
  timings_.sorting += seconds_since(t1);
  const auto t2 = Clock::now();
  parents_.X = pool_X_.topRows(n);
  parents_.F = pool_F_.topRows(n);
  parents_.violation = pool_violation_.head(n);
  parents_.rank = fronts_.rank;
  parents_.crowding.assign(static_cast<size_t>(n), 0.0);
  for (int k = 0; k < fronts_.count(); ++k) {
    selected_.assign(fronts_.members.begin() + fronts_.start[k],
                     fronts_.members.begin() + fronts_.start[k + 1]);
    crowding_distance(parents_.F, selected_, front_crowding_);
    for (size_t j = 0; j < selected_.size(); ++j) parents_.crowding[selected_[j]] = front_crowding_[j];
  }
  timings_.crowding += seconds_since(t2);
  timings_.total += seconds_since(t0);
  record();
}

void Nsga2::evaluate(long first, long count) {
  const auto t = Clock::now();
  auto F = pool_F_.middleRows(first, count);
  auto V = pool_violation_.segment(first, count);
  problem_.repair(pool_X_.middleRows(first, count), settings_.threads);
  problem_.evaluate(pool_X_.middleRows(first, count), F, V, settings_.threads);
  evaluations_ += count;
  for (long i = 0; i < count; ++i) {
    for (Eigen::Index m = 0; m < F.cols(); ++m)
      if (!std::isfinite(F(i, m)))
        SENSORPLAN_THROW(InvalidArgument, "objective ", m, " of an individual is ", F(i, m),
                         "; objectives must be finite (express failures as constraint violations)");
    if (!(V[i] >= 0))
      SENSORPLAN_THROW(InvalidArgument, "constraint violation of an individual is ", V[i],
                       "; it must be >= 0 (0 = feasible)");
  }
  timings_.evaluation += seconds_since(t);
}

// Crowded comparison (Deb 2002, §III-C): lower rank wins, then larger crowding, then a coin.
int Nsga2::tournament(int a, int b) {
  if (parents_.rank[a] != parents_.rank[b]) return parents_.rank[a] < parents_.rank[b] ? a : b;
  if (parents_.crowding[a] != parents_.crowding[b])
    return parents_.crowding[a] > parents_.crowding[b] ? a : b;
  return random_.coin() ? a : b;
}

void Nsga2::make_offspring() {
  const int n = settings_.pop_size, n_var = problem_.n_var();
  // Tournament entrants are drawn from successive random permutations, as in nsga2-v1.1: for a
  // pop_size divisible by 4 everyone enters exactly two tournaments.
  candidates_.resize(static_cast<size_t>(n));
  size_t cursor = candidates_.size();
  auto entrant = [&] {
    if (cursor == candidates_.size()) {
      std::iota(candidates_.begin(), candidates_.end(), 0);
      shuffle(candidates_, random_);
      cursor = 0;
    }
    return candidates_[cursor++];
  };
  std::vector<double> spare(static_cast<size_t>(n_var));
  for (int child = 0; child < n; child += 2) {
    const int a = entrant(), b = entrant();
    const int p1 = tournament(a, b);
    const int c = entrant(), d = entrant();
    const int p2 = tournament(c, d);
    double* c1 = pool_X_.row(n + child).data();
    double* c2 = child + 1 < n ? pool_X_.row(n + child + 1).data() : spare.data();
    sbx_crossover(problem_, settings_.crossover_prob, settings_.crossover_eta,
                  parents_.X.row(p1).data(), parents_.X.row(p2).data(), c1, c2, random_);
    polynomial_mutation(problem_, mutation_prob_, settings_.mutation_eta, c1, random_);
    polynomial_mutation(problem_, mutation_prob_, settings_.mutation_eta, c2, random_);
  }
}

void Nsga2::survive() {
  const int n = settings_.pop_size;
  auto t = Clock::now();
  non_dominated_sort(pool_F_, pool_violation_, fronts_);
  timings_.sorting += seconds_since(t);
  t = Clock::now();
  std::vector<int> chosen;
  std::vector<double> chosen_crowding;
  chosen.reserve(static_cast<size_t>(n));
  chosen_crowding.reserve(static_cast<size_t>(n));
  for (int k = 0; k < fronts_.count() && static_cast<int>(chosen.size()) < n; ++k) {
    selected_.assign(fronts_.members.begin() + fronts_.start[k],
                     fronts_.members.begin() + fronts_.start[k + 1]);
    crowding_distance(pool_F_, selected_, front_crowding_);
    std::vector<int> order(selected_.size());
    std::iota(order.begin(), order.end(), 0);
    const size_t room = static_cast<size_t>(n) - chosen.size();
    if (order.size() > room) {
      // The last front that fits only in part keeps its least crowded; equal crowding, by lot.
      shuffle(order, random_);
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return front_crowding_[a] > front_crowding_[b]; });
      order.resize(room);
    }
    for (int j : order) {
      chosen.push_back(selected_[j]);
      chosen_crowding.push_back(front_crowding_[j]);
    }
  }
  for (int i = 0; i < n; ++i) {
    const int s = chosen[i];
    parents_.X.row(i) = pool_X_.row(s);
    parents_.F.row(i) = pool_F_.row(s);
    parents_.violation[i] = pool_violation_[s];
    parents_.rank[i] = fronts_.rank[s];
    parents_.crowding[i] = chosen_crowding[i];
  }
  timings_.crowding += seconds_since(t);
}

void Nsga2::step() {
  const auto t0 = Clock::now();
  const int n = settings_.pop_size;
  pool_X_.topRows(n) = parents_.X;
  pool_F_.topRows(n) = parents_.F;
  pool_violation_.head(n) = parents_.violation;
  make_offspring();
  timings_.variation += seconds_since(t0);
  evaluate(n, n);
  survive();
  ++generation_;
  timings_.total += seconds_since(t0);
  record();
}

void Nsga2::record() {
  if (!settings_.record_history) return;
  history_.push_back({generation_, evaluations_, parents_.X, parents_.F, parents_.violation});
}

// ------------------------------------------------------------------------------------ Checkpoints
//
// Layout (native byte order): magic, version, the fingerprint (n_var, n_obj, pop_size, bounds,
// periodic flags, tag), then generation, evaluations, RNG state, the parents (X, F, violation,
// rank, crowding), the history, and an end marker that catches truncated files.

namespace {

constexpr char kMagic[8] = {'S', 'P', 'N', 'S', 'G', 'A', '2', '\n'};
constexpr std::uint32_t kVersion = 1;
constexpr std::uint32_t kEndMarker = 0x454e4421;  // "END!"

class Writer {
 public:
  explicit Writer(std::FILE* f) : f_(f) {}
  template <typename T>
  void put(const T& v) { bytes(&v, sizeof v); }
  void bytes(const void* p, size_t n) {
    if (n > 0 && std::fwrite(p, 1, n, f_) != n) ok_ = false;
  }
  void str(const std::string& s) { put<std::uint64_t>(s.size()); bytes(s.data(), s.size()); }
  template <typename M>
  void matrix(const M& m) {
    put<std::int64_t>(m.rows());
    put<std::int64_t>(m.cols());
    bytes(m.data(), sizeof(double) * static_cast<size_t>(m.size()));
  }
  bool ok() const { return ok_; }

 private:
  std::FILE* f_;
  bool ok_ = true;
};

class Reader {
 public:
  Reader(std::FILE* f, std::string path) : f_(f), path_(std::move(path)) {}
  template <typename T>
  T get() {
    T v;
    bytes(&v, sizeof v);
    return v;
  }
  void bytes(void* p, size_t n) {
    if (n > 0 && std::fread(p, 1, n, f_) != n)
      SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is truncated");
  }
  std::string str() {
    std::string s(size(1 << 20), '\0');
    bytes(s.data(), s.size());
    return s;
  }
  template <typename M>
  void matrix(M& m, Eigen::Index rows, Eigen::Index cols) {
    if (get<std::int64_t>() != rows || get<std::int64_t>() != cols)
      SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is corrupt (array shape)");
    m.resize(rows, cols);
    bytes(m.data(), sizeof(double) * static_cast<size_t>(m.size()));
  }
  size_t size(std::uint64_t limit) {
    const auto n = get<std::uint64_t>();
    if (n > limit) SENSORPLAN_THROW(ParseError, "checkpoint ", path_, " is corrupt (a size)");
    return static_cast<size_t>(n);
  }

 private:
  std::FILE* f_;
  std::string path_;
};

struct FileCloser {
  void operator()(std::FILE* f) const { std::fclose(f); }
};
using File = std::unique_ptr<std::FILE, FileCloser>;

}  // namespace

// Everything a checkpoint must agree with to be resumed by this engine, in readable form.
std::string Nsga2::fingerprint() const {
  std::string s = detail::concat("n_var=", problem_.n_var(), " n_obj=", problem_.n_obj(),
                                 " pop_size=", settings_.pop_size, " lower=[");
  for (Eigen::Index i = 0; i < problem_.lower().size(); ++i)
    s += detail::concat(i ? "," : "", problem_.lower()[i]);
  s += "] upper=[";
  for (Eigen::Index i = 0; i < problem_.upper().size(); ++i)
    s += detail::concat(i ? "," : "", problem_.upper()[i]);
  s += "] periodic=";
  for (bool p : problem_.periodic()) s += p ? '1' : '0';
  return s + " tag=" + settings_.checkpoint_tag;
}

void Nsga2::save_checkpoint(const std::string& path) const {
  const std::string tmp = detail::concat(path, ".tmp.", ::getpid());
  {
    File f(std::fopen(tmp.c_str(), "wb"));
    if (!f) SENSORPLAN_THROW(FileNotFound, "cannot write checkpoint ", tmp, ": ", std::strerror(errno));
    Writer w(f.get());
    w.bytes(kMagic, sizeof kMagic);
    w.put(kVersion);
    w.str(fingerprint());
    w.put<std::int64_t>(generation_);
    w.put<std::int64_t>(evaluations_);
    w.put(random_.state());
    w.matrix(parents_.X);
    w.matrix(parents_.F);
    w.matrix(parents_.violation);
    for (int r : parents_.rank) w.put<std::int32_t>(r);
    w.bytes(parents_.crowding.data(), sizeof(double) * parents_.crowding.size());
    w.put<std::uint64_t>(history_.size());
    for (const auto& h : history_) {
      w.put<std::int64_t>(h.generation);
      w.put<std::int64_t>(h.evaluations);
      w.matrix(h.X);
      w.matrix(h.F);
      w.matrix(h.violation);
    }
    w.put(kEndMarker);
    const bool ok = w.ok() && std::fflush(f.get()) == 0 && ::fsync(::fileno(f.get())) == 0;
    if (!ok) {
      std::remove(tmp.c_str());
      SENSORPLAN_THROW(Error, "writing checkpoint ", tmp, " failed: ", std::strerror(errno));
    }
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    SENSORPLAN_THROW(Error, "cannot move checkpoint into place at ", path, ": ", std::strerror(errno));
  }
}

void Nsga2::load_checkpoint(const std::string& path) {
  File f(std::fopen(path.c_str(), "rb"));
  if (!f) SENSORPLAN_THROW(FileNotFound, "checkpoint ", path, " cannot be opened: ", std::strerror(errno));
  Reader r(f.get(), path);
  char magic[sizeof kMagic];
  r.bytes(magic, sizeof magic);
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    SENSORPLAN_THROW(ParseError, path, " is not a sensorplan NSGA-II checkpoint");
  const auto version = r.get<std::uint32_t>();
  if (version != kVersion)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " has format version ", version,
                     "; this sensorplan reads version ", kVersion);
  const std::string theirs = r.str(), ours = fingerprint();
  if (theirs != ours)
    SENSORPLAN_THROW(InvalidArgument, "checkpoint ", path, " belongs to another run: it was written for\n  ",
                     theirs, "\nbut this run is\n  ", ours);
  const Eigen::Index n = settings_.pop_size;
  generation_ = static_cast<int>(r.get<std::int64_t>());
  evaluations_ = static_cast<long>(r.get<std::int64_t>());
  random_.set_state(r.get<std::array<std::uint64_t, 4>>());
  r.matrix(parents_.X, n, problem_.n_var());
  r.matrix(parents_.F, n, problem_.n_obj());
  r.matrix(parents_.violation, n, 1);
  parents_.rank.resize(static_cast<size_t>(n));
  for (auto& rank : parents_.rank) rank = r.get<std::int32_t>();
  parents_.crowding.resize(static_cast<size_t>(n));
  r.bytes(parents_.crowding.data(), sizeof(double) * parents_.crowding.size());
  history_.resize(r.size(static_cast<std::uint64_t>(generation_) + 1));
  for (auto& h : history_) {
    h.generation = static_cast<int>(r.get<std::int64_t>());
    h.evaluations = static_cast<long>(r.get<std::int64_t>());
    r.matrix(h.X, n, problem_.n_var());
    r.matrix(h.F, n, problem_.n_obj());
    r.matrix(h.violation, n, 1);
  }
  if (r.get<std::uint32_t>() != kEndMarker)
    SENSORPLAN_THROW(ParseError, "checkpoint ", path, " is corrupt (no end marker)");
}

void run_nsga2(Nsga2& engine, const Nsga2Settings& settings, const GenerationCallback& callback) {
  const bool checkpoints = !settings.checkpoint_path.empty();
  int saved_at = -1;
  bool stop = callback && callback(engine);
  while (!stop && engine.generation() < settings.generations) {
    engine.step();
    if (checkpoints && settings.checkpoint_every > 0 &&
        engine.generation() % settings.checkpoint_every == 0) {
      engine.save_checkpoint(settings.checkpoint_path);
      saved_at = engine.generation();
    }
    stop = callback && callback(engine);
  }
  if (checkpoints && saved_at != engine.generation()) engine.save_checkpoint(settings.checkpoint_path);
}

}  // namespace sensorplan
