#include "sensorplan/nsga2.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>
#include <unordered_map>

#include "sensorplan/checkpoint.hpp"
#include "sensorplan/errors.hpp"
#include "sensorplan/operators.hpp"

namespace sensorplan {

namespace {
void shuffle(std::vector<int>& v, Random& random) {
  for (size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[random.below(i)]);
}
}  // namespace

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

void check_settings(const Nsga2Settings& s) {
  if (s.pop_size < 2) SENSORPLAN_THROW(InvalidArgument, "pop_size must be >= 2, got ", s.pop_size);
  if (s.generations < 0) SENSORPLAN_THROW(InvalidArgument, "generations must be >= 0, got ", s.generations);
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
  if (s.resume && s.checkpoint_path.empty()) SENSORPLAN_THROW(InvalidArgument, "resume needs a checkpoint_path");
  if (!(s.time_limit >= 0 && std::isfinite(s.time_limit)))
    SENSORPLAN_THROW(InvalidArgument, "time_limit must be finite and >= 0 seconds, got ", s.time_limit);
}

}  // namespace

Nsga2::Nsga2(Problem& problem, const Nsga2Settings& settings)
    : started_(std::chrono::steady_clock::now()), problem_(problem), settings_(settings), random_(settings.seed) {
  check_settings(settings);
  if (settings.initial.size() > 0) {
    if (settings.initial.cols() != problem.n_var() || settings.initial.rows() > settings.pop_size)
      SENSORPLAN_THROW(InvalidArgument, "initial plans must be at most pop_size=", settings.pop_size, " rows of ",
                       problem.n_var(), " variables, got ", settings.initial.rows(), " x ", settings.initial.cols());
    for (Eigen::Index i = 0; i < settings.initial.rows(); ++i)
      for (Eigen::Index j = 0; j < settings.initial.cols(); ++j) {
        const double v = settings.initial(i, j);
        if (!(v >= problem.lower()[j] && v <= problem.upper()[j]))
          SENSORPLAN_THROW(InvalidArgument, "initial plan ", i, ": variable ", j, " = ", v, " is outside [",
                           problem.lower()[j], ", ", problem.upper()[j], "]");
      }
  }
  mutation_prob_ = settings.mutation_prob < 0 ? 1.0 / problem.n_var() : settings.mutation_prob;
  const Eigen::Index n = settings.pop_size;
  pool_X_.resize(2 * n, problem.n_var());
  pool_F_.resize(2 * n, problem.n_obj());
  pool_violation_.resize(2 * n);
  if (settings.resume)
    load_checkpoint(settings.checkpoint_path);
  else
    initialise();
}

void Nsga2::initialise() {
  const auto t0 = Clock::now();
  const int n = settings_.pop_size;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < problem_.n_var(); ++j)
      pool_X_(i, j) = problem_.lower()[j] + random_.uniform() * (problem_.upper()[j] - problem_.lower()[j]);
  if (settings_.initial.rows() > 0) pool_X_.topRows(settings_.initial.rows()) = settings_.initial;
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
    selected_.assign(fronts_.members.begin() + fronts_.start[k], fronts_.members.begin() + fronts_.start[k + 1]);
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
  if (parents_.crowding[a] != parents_.crowding[b]) return parents_.crowding[a] > parents_.crowding[b] ? a : b;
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
    sbx_crossover(problem_, settings_.crossover_prob, settings_.crossover_eta, parents_.X.row(p1).data(),
                  parents_.X.row(p2).data(), c1, c2, random_);
    polynomial_mutation(problem_, mutation_prob_, settings_.mutation_eta, c1, random_);
    polynomial_mutation(problem_, mutation_prob_, settings_.mutation_eta, c2, random_);
  }
}

namespace {

// Per pool row: whether its genes equal (bit for bit) those of an earlier row.
std::vector<char> duplicate_rows(const RowMatrixXd& X) {
  std::vector<char> dup(static_cast<size_t>(X.rows()), 0);
  std::unordered_map<std::uint64_t, std::vector<int>> by_hash;
  const size_t bytes = sizeof(double) * static_cast<size_t>(X.cols());
  for (Eigen::Index r = 0; r < X.rows(); ++r) {
    std::uint64_t h = 0xcbf29ce484222325ULL;  // FNV-1a over the row's bytes
    const auto* p = reinterpret_cast<const unsigned char*>(X.row(r).data());
    for (size_t b = 0; b < bytes; ++b) h = (h ^ p[b]) * 0x100000001b3ULL;
    auto& same = by_hash[h];
    for (int q : same)
      if (std::memcmp(X.row(q).data(), X.row(r).data(), bytes) == 0) dup[r] = 1;
    if (!dup[r]) same.push_back(static_cast<int>(r));
  }
  return dup;
}

}  // namespace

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
  const std::vector<char> dup = settings_.eliminate_duplicates ? duplicate_rows(pool_X_) : std::vector<char>();
  for (int k = 0; k < fronts_.count() && static_cast<int>(chosen.size()) < n; ++k) {
    selected_.assign(fronts_.members.begin() + fronts_.start[k], fronts_.members.begin() + fronts_.start[k + 1]);
    if (!dup.empty())
      selected_.erase(std::remove_if(selected_.begin(), selected_.end(), [&](int s) { return dup[s] != 0; }),
                      selected_.end());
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
  // Copies fill what the distinct individuals leave, best front first, with no crowding.
  for (int k = 0; !dup.empty() && k < fronts_.count() && static_cast<int>(chosen.size()) < n; ++k) {
    for (int j = fronts_.start[k]; j < fronts_.start[k + 1] && static_cast<int>(chosen.size()) < n; ++j) {
      const int s = fronts_.members[j];
      if (!dup[s]) continue;
      chosen.push_back(s);
      chosen_crowding.push_back(0.0);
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

void Nsga2::save_checkpoint(const std::string& path) const {
  write_checkpoint(path, checkpoint_fingerprint(problem_, settings_), generation_, evaluations_, random_.state(),
                   parents_, history_);
}

void Nsga2::load_checkpoint(const std::string& path) {
  std::array<std::uint64_t, 4> random_state;
  read_checkpoint(path, checkpoint_fingerprint(problem_, settings_), settings_.pop_size, problem_.n_var(),
                  problem_.n_obj(), generation_, evaluations_, random_state, parents_, history_);
  random_.set_state(random_state);
}

Nsga2::Snapshot Nsga2::snapshot() const {
  return {generation_, evaluations_, random_.state(), parents_, history_.size()};
}

void Nsga2::restore(const Snapshot& s) {
  generation_ = s.generation;
  evaluations_ = s.evaluations;
  random_.set_state(s.random_state);
  parents_ = s.parents;
  history_.resize(s.history_size);
}

StopReason run_nsga2(Nsga2& engine, const Nsga2Settings& settings, const GenerationCallback& callback) {
  const bool checkpoints = !settings.checkpoint_path.empty();
  const bool timed = settings.time_limit > 0;
  const auto deadline = engine.started() +
                        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(settings.time_limit));
  Clock::duration last_step{0};
  int saved_at = -1;
  StopReason reason = StopReason::generations;
  bool stop = callback && callback(engine);
  if (stop) reason = StopReason::callback;
  while (!stop && engine.generation() < settings.generations) {
    Nsga2::Snapshot before;
    if (timed) {
      if (Clock::now() + last_step > deadline) {
        reason = StopReason::time_limit;
        break;
      }
      before = engine.snapshot();
    }
    const auto t = Clock::now();
    engine.step();
    last_step = Clock::now() - t;
    if (timed && Clock::now() > deadline) {
      engine.restore(before);
      reason = StopReason::time_limit;
      break;
    }
    if (checkpoints && settings.checkpoint_every > 0 && engine.generation() % settings.checkpoint_every == 0) {
      engine.save_checkpoint(settings.checkpoint_path);
      saved_at = engine.generation();
    }
    stop = callback && callback(engine);
    if (stop) reason = StopReason::callback;
  }
  if (checkpoints && saved_at != engine.generation()) engine.save_checkpoint(settings.checkpoint_path);
  return reason;
}

}  // namespace sensorplan
