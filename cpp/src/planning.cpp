#include "sensorplan/planning.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <mutex>
#include <unordered_map>

#include "sensorplan/errors.hpp"
#include "sensorplan/parallel.hpp"

namespace sensorplan {

namespace {

using Clock = std::chrono::steady_clock;

std::uint64_t bits_of(double v) {
  std::uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// A row's genes as a seed: a write-back share picks the same rows for the same genes.
std::uint64_t genes_hash(const double* x, long n) {
  std::uint64_t h = 0;
  for (long k = 0; k < n; ++k) h = (h ^ bits_of(x[k])) * 0x9e3779b97f4a7c15ULL;
  return h;
}

// §4.2 step 1: the repair generator's seed is a fixed linear combination of the invalid viewpoint's
// alpha and beta (its bits, so nearby viewpoints get unrelated repairs); with a free distance, of its
// distance too (in m: 1e6 r keeps the three apart for any r of a few metres).
std::uint64_t repair_seed(double alpha, double beta) { return bits_of(alpha + 1000.0 * beta) ^ 0x9e3779b97f4a7c15ULL; }
std::uint64_t repair_seed(double alpha, double beta, double distance) {
  return bits_of(alpha + 1000.0 * beta + 1e6 * distance) ^ 0x9e3779b97f4a7c15ULL;
}

// A stopwatch that only reads the clock when profiling.
class Lap {
 public:
  explicit Lap(bool on) : on_(on), t_(on ? Clock::now() : Clock::time_point{}) {}
  void add_to(double& total) {
    if (!on_) return;
    const auto now = Clock::now();
    total += std::chrono::duration<double>(now - t_).count();
    t_ = now;
  }

 private:
  bool on_;
  Clock::time_point t_;
};

// The unit vector of a viewpoint on the sphere (the survey repair's distances).
Eigen::Vector3d direction(double alpha_deg, double beta_deg) {
  const double a = alpha_deg * M_PI / 180.0, b = beta_deg * M_PI / 180.0;
  return {std::cos(b) * std::cos(a), std::cos(b) * std::sin(a), std::sin(b)};
}

// An azimuth brought into the sphere's bounds: wrapped when they span the full circle, else clamped.
double bound_azimuth(double a, const PlanningSettings& s) {
  if (s.azimuth_upper - s.azimuth_lower < 360.0) return std::clamp(a, s.azimuth_lower, s.azimuth_upper);
  a = s.azimuth_lower + std::fmod(std::fmod(a - s.azimuth_lower, 360.0) + 360.0, 360.0);
  return a >= s.azimuth_upper ? s.azimuth_lower : a;
}

constexpr int kMaxCachedDof = 12;
constexpr int kCacheShards = 16;

}  // namespace

double seed_ladder_shrink(int r, int count, double step_deg, double distance) {
  if (count < 2) return 1.0;
  // The cluster's side along the elevation, distance * spread (rad), is kSeedLadderFloor coincidence
  // radii at the last rung: cameras drawn in it mostly stand at two or more distinct positions.
  const double floor = kSeedLadderFloor * kCoincidentCameras / distance * (180.0 / M_PI) / step_deg;
  if (!(floor < 1.0)) return 1.0;
  return std::pow(floor, static_cast<double>(r) / (count - 1));
}

ConstraintHandling parse_constraint_handling(const std::string& name) {
  if (name == "dominance") return ConstraintHandling::Dominance;
  if (name == "penalty") return ConstraintHandling::Penalty;
  SENSORPLAN_THROW(InvalidArgument, "constraint handling must be dominance or penalty; got '", name, "'");
}

RepairScheme parse_repair_scheme(const std::string& name) {
  if (name == "paper") return RepairScheme::Paper;
  if (name == "survey") return RepairScheme::Survey;
  SENSORPLAN_THROW(InvalidArgument, "repair must be paper or survey; got '", name, "'");
}

std::string repair_scheme_name(RepairScheme scheme) { return scheme == RepairScheme::Paper ? "paper" : "survey"; }

void PlanningSettings::validate(const Robot& robot) const {
  if (cameras < 2) SENSORPLAN_THROW(InvalidArgument, "planning: cameras must be >= 2, got ", cameras);
  if (min_views < 2 || min_views > cameras) {
    SENSORPLAN_THROW(InvalidArgument, "planning: min_views must be in [2, cameras=", cameras, "], got ", min_views);
  }
  if (!(min_coverage >= 0.0 && min_coverage <= 1.0))
    SENSORPLAN_THROW(InvalidArgument, "planning: min_coverage must be in [0, 1], got ", min_coverage);
  intrinsics.validate();
  noise.validate();
  if (!sphere_center.allFinite()) SENSORPLAN_THROW(InvalidArgument, "planning: sphere center must be finite");
  if (!(std::isfinite(sphere_radius) && sphere_radius > 0)) {
    SENSORPLAN_THROW(InvalidArgument, "planning: sphere radius must be > 0, got ", sphere_radius);
  }
  if ((radius_min != 0.0 || radius_max != 0.0) &&
      !(std::isfinite(radius_min) && std::isfinite(radius_max) && 0.0 < radius_min && radius_min < radius_max)) {
    SENSORPLAN_THROW(InvalidArgument, "planning: radius range must satisfy 0 < radius_min < radius_max (finite), got [",
                     radius_min, ", ", radius_max, "]");
  }
  if (free_distance() && (radius_levels < 2 || radius_levels > 100))
    SENSORPLAN_THROW(InvalidArgument, "planning: radius_levels must be in [2, 100], got ", radius_levels);
  if (!(azimuth_lower < azimuth_upper && azimuth_upper - azimuth_lower <= 360.0)) {
    SENSORPLAN_THROW(InvalidArgument, "planning: azimuth bounds must satisfy low < high <= low + 360");
  }
  if (!(-90.0 <= elevation_lower && elevation_lower < elevation_upper && elevation_upper <= 90.0)) {
    SENSORPLAN_THROW(InvalidArgument, "planning: elevation bounds must satisfy -90 <= low < high <= 90");
  }
  if (!(std::isfinite(penalty) && penalty > 0)) SENSORPLAN_THROW(InvalidArgument, "planning: penalty must be > 0");
  if (repair_tries < 0) SENSORPLAN_THROW(InvalidArgument, "planning: repair_tries must be >= 0");
  if (repair_refinements < 0 || repair_refinements > 30)
    SENSORPLAN_THROW(InvalidArgument, "planning: repair_refinements must be in [0, 30], got ", repair_refinements);
  if (!(std::isfinite(repair_grid) && repair_grid > 0))
    SENSORPLAN_THROW(InvalidArgument, "planning: repair_grid must be > 0 degrees, got ", repair_grid);
  if (home.size() != 0) {
    robot.check_configuration(home);
    if (!robot.within_limits(home))
      SENSORPLAN_THROW(InvalidArgument, "planning: the home configuration is outside the joint limits");
  }
  if (!base_pose.matrix().allFinite()) SENSORPLAN_THROW(InvalidArgument, "planning: robot base pose must be finite");
}

std::vector<double> PlanningSettings::survey_distances() const {
  if (!free_distance()) return {sphere_radius};
  std::vector<double> d(static_cast<std::size_t>(radius_levels));
  for (int l = 0; l < radius_levels; ++l) d[l] = radius_min + (radius_max - radius_min) * l / (radius_levels - 1);
  d.back() = radius_max;
  return d;
}

// ---------------------------------------------------------------------------------------------------
// The caches: bounded, sharded, thread-safe maps from exact bit patterns to results. A hit returns
// what a recomputation would, so they change the time a run takes, never its result.

namespace {

template <std::size_t Words>
using CacheKey = std::array<std::uint64_t, Words>;

template <std::size_t Words>
struct CacheKeyHash {
  std::size_t operator()(const CacheKey<Words>& k) const {
    std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over the words
    for (std::uint64_t b : k) h = (h ^ b) * 1099511628211ULL;
    return static_cast<std::size_t>(h ^ (h >> 29));
  }
};

template <std::size_t Words, typename Value>
class ShardedCache {
 public:
  using Key = CacheKey<Words>;
  explicit ShardedCache(std::size_t entries) : per_shard_(std::max<std::size_t>(1, entries / kCacheShards)) {}

  bool find(const Key& k, Value& out) {
    Shard& s = shard(k);
    std::lock_guard<std::mutex> lock(s.mutex);
    const auto it = s.map.find(k);
    if (it == s.map.end()) return false;
    out = it->second;
    hits_.fetch_add(1, std::memory_order_relaxed);
    return true;
  }
  void insert(const Key& k, const Value& v) {
    Shard& s = shard(k);
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.map.size() >= per_shard_) s.map.clear();  // bounded; an entry is only ever a shortcut
    s.map.emplace(k, v);
  }
  long hits() const { return hits_.load(); }

 private:
  struct Shard {
    std::mutex mutex;
    std::unordered_map<Key, Value, CacheKeyHash<Words>> map;
  };
  Shard& shard(const Key& k) { return shards_[CacheKeyHash<Words>{}(k) % kCacheShards]; }
  std::size_t per_shard_;
  std::array<Shard, kCacheShards> shards_;
  std::atomic<long> hits_{0};
};

// What the engine is given for a plan, and what evaluate_one counts of it.
struct PlanOutcome {
  double f1 = 0, f2 = 0, f3 = 0, violation = 0;
  int repairs = 0, lost = 0;
  bool feasible = false;
};

// A plan's entry holds its genes (a viewpoint's holds five numbers), so the memo has its own bound:
// a run of the paper's budget (10,100 evaluations) fits whole, and copies are of recent parents.
constexpr std::size_t kPlanMemoEntries = std::size_t{1} << 14;

// Whole plans by their genes, bit for bit: a child that is a copy of a plan evaluated before (a
// pair not crossed and neither child mutated, about a fifth of the offspring at the paper's
// settings) gets that plan's outcome instead of a second evaluation. Bounded and sharded as the
// caches above; the genes are compared in full, the hash only picks the bucket.
class PlanMemo {
 public:
  explicit PlanMemo(std::size_t entries) : per_shard_(std::max<std::size_t>(1, entries / kCacheShards)) {}

  bool find(const double* x, long n, PlanOutcome& out) {
    const std::uint64_t h = hash(x, n);
    Shard& s = shards_[h % kCacheShards];
    std::lock_guard<std::mutex> lock(s.mutex);
    const auto it = s.map.find(h);
    if (it == s.map.end()) return false;
    for (const Stored& e : it->second)
      if (std::memcmp(e.genes.data(), x, sizeof(double) * static_cast<std::size_t>(n)) == 0) {
        out = e.outcome;
        return true;
      }
    return false;
  }
  void insert(const double* x, long n, const PlanOutcome& outcome) {
    const std::uint64_t h = hash(x, n);
    Shard& s = shards_[h % kCacheShards];
    std::lock_guard<std::mutex> lock(s.mutex);
    if (s.size >= per_shard_) {  // bounded; an entry is only ever a shortcut
      s.map.clear();
      s.size = 0;
    }
    auto& bucket = s.map[h];
    for (const Stored& e : bucket)  // another thread's copy of the same plan got here first
      if (std::memcmp(e.genes.data(), x, sizeof(double) * static_cast<std::size_t>(n)) == 0) return;
    bucket.push_back({std::vector<double>(x, x + n), outcome});
    ++s.size;
  }

 private:
  struct Stored {
    std::vector<double> genes;
    PlanOutcome outcome;
  };
  struct Shard {
    std::mutex mutex;
    std::unordered_map<std::uint64_t, std::vector<Stored>> map;
    std::size_t size = 0;
  };
  static std::uint64_t hash(const double* x, long n) {
    std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over the genes' bits, then mixed
    for (long k = 0; k < n; ++k) h = (h ^ bits_of(x[k])) * 1099511628211ULL;
    return h ^ (h >> 29);
  }
  std::size_t per_shard_;
  std::array<Shard, kCacheShards> shards_;
};

// What a camera position may see whatever the camera's roll (Scene::clear_features within the view
// cone): the features facing it, inside the cone and with a clear line of sight, and their
// incidence angles (degrees).
struct Sight {
  std::vector<int> clear;
  std::vector<double> incidence;
};

// The cosine of the half-angle of the cone about the optical axis that holds the whole image (its
// farthest corner from the principal point), widened by 1e-3 rad: a camera on the sphere looks at
// the centre whatever its roll, and the IK holds its axis and position within 1e-7 of the look-at
// pose, so no feature outside the cone can be in the image. -1 (no cone) for a field of view of 180
// degrees or more.
double view_cone_cosine(const Intrinsics& k) {
  double radius = 0.0;
  for (double u : {0.0, static_cast<double>(k.width)})
    for (double v : {0.0, static_cast<double>(k.height)})
      radius = std::max(radius, std::hypot((u - k.cx) / k.fx, (v - k.cy) / k.fy));
  const double half = std::atan(radius) + 1e-3;
  return half >= 0.5 * M_PI ? -1.0 : std::cos(half);
}

// A survey repair's try of a grid viewpoint from an IK seed, for validity only (try_viewpoint with
// full = false): whether it is valid and, if so, the configuration and the camera pose the IK gave.
struct GridTry {
  bool valid = false;
  Eigen::VectorXd joints;
  Eigen::Isometry3d camera_pose = Eigen::Isometry3d::Identity();
};

}  // namespace

struct PlanningProblem::Cache {
  explicit Cache(std::size_t entries)
      : viewpoints(entries),
        sights(entries),
        legs(entries),
        grid_tries(entries),
        unreachable(entries),
        plans(std::min<std::size_t>(entries, kPlanMemoEntries)) {}
  // Key of a viewpoint decode: (alpha, beta, distance) and the IK seed; of a sight: the position's
  // (alpha, beta, distance).
  ShardedCache<3 + kMaxCachedDof, Viewpoint> viewpoints;
  ShardedCache<3, Sight> sights;
  ShardedCache<2 * kMaxCachedDof, char> legs;  // path checks: whether the leg between two configurations collides
  // The survey repair's tries of grid viewpoints, keyed as a viewpoint decode: the repairs of
  // different invalid viewpoints from one seed (a plan's earlier views, shared by its relatives) try
  // the same nearest grid viewpoints, and a view the arm blocks sends more repairs down that list.
  ShardedCache<3 + kMaxCachedDof, GridTry> grid_tries;
  // Positions (alpha, beta, distance) whose goal the IK refused by a proof that holds for every seed
  // (KinematicsSolver::last_refused_for_every_seed): most of the repair's bisection midpoints beyond
  // the reach, tried again from other seeds.
  ShardedCache<3, char> unreachable;
  PlanMemo plans;  // the engine's evaluations of whole plans

  // Key of a leg: both ends, the lesser first (a leg collides both ways or neither).
  static CacheKey<2 * kMaxCachedDof> leg_key(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb) {
    CacheKey<2 * kMaxCachedDof> k{};
    const bool swap = std::lexicographical_compare(qb.data(), qb.data() + qb.size(), qa.data(), qa.data() + qa.size());
    const Eigen::VectorXd& first = swap ? qb : qa;
    const Eigen::VectorXd& second = swap ? qa : qb;
    for (Eigen::Index j = 0; j < first.size(); ++j) {
      k[j] = bits_of(first[j]);
      k[kMaxCachedDof + j] = bits_of(second[j]);
    }
    return k;
  }

  static CacheKey<3 + kMaxCachedDof> viewpoint_key(double alpha, double beta, double distance,
                                                   const Eigen::VectorXd& seed) {
    CacheKey<3 + kMaxCachedDof> k{};
    k[0] = bits_of(alpha);
    k[1] = bits_of(beta);
    k[2] = bits_of(distance);
    for (Eigen::Index j = 0; j < seed.size(); ++j) k[3 + j] = bits_of(seed[j]);
    return k;
  }
};

// ---------------------------------------------------------------------------------------------------
// Per-thread state: KDL solvers must not be shared (kinematics.hpp).

struct PlanningProblem::ThreadState {
  ThreadState(const Robot& robot, const IkOptions& ik) : solver(robot, ik) {}
  KinematicsSolver solver;
  std::vector<Eigen::Isometry3d> frames;
  std::vector<Camera> cameras;
  std::vector<Observation> observations;
  std::vector<std::pair<double, int>> nearest;  // the survey repair's candidates
  std::vector<int> short_by;                    // missing views per feature (min_coverage < 1)
  Viewpoint trial;
  PlanningStatistics stats;
};

namespace {

const PlanningSettings& validated(const PlanningSettings& settings, const Robot& robot) {
  settings.validate(robot);
  return settings;
}

// Eq. 6: x = (alpha_1, beta_1, ..., alpha_n, beta_n), or (alpha_1, beta_1, r_1, ...) with a free
// distance; `upper` picks the upper bounds.
Eigen::VectorXd gene_bounds(const PlanningSettings& s, bool upper) {
  const int g = s.genes_per_camera();
  Eigen::VectorXd b(g * s.cameras);
  for (int i = 0; i < s.cameras; ++i) {
    b[g * i] = upper ? s.azimuth_upper : s.azimuth_lower;
    b[g * i + 1] = upper ? s.elevation_upper : s.elevation_lower;
    if (s.free_distance()) b[g * i + 2] = upper ? s.radius_max : s.radius_min;
  }
  return b;
}

std::vector<bool> periodic_genes(const PlanningSettings& s) {
  const int g = s.genes_per_camera();
  std::vector<bool> periodic(g * s.cameras, false);
  // The azimuth wraps only when its bounds span the full circle.
  for (int i = 0; i < s.cameras; ++i) periodic[g * i] = s.azimuth_upper - s.azimuth_lower >= 360.0;
  return periodic;
}

}  // namespace

PlanningProblem::PlanningProblem(const Robot& robot, const Scene& scene, const PlanningSettings& settings)
    // (argument evaluation order is unspecified, so each validates before it sizes anything)
    : ParallelProblem(validated(settings, robot).coverage_objective ? 3 : 2,
                      gene_bounds(validated(settings, robot), false), gene_bounds(validated(settings, robot), true),
                      periodic_genes(validated(settings, robot))),
      robot_(robot),
      scene_(scene),
      settings_(settings),
      collision_(robot_, scene_, settings.base_pose),
      motion_(MotionModel::for_robot(robot_, settings.motion, settings.joint_weights)),
      base_inverse_(settings.base_pose.inverse(Eigen::Isometry)),
      cos_view_cone_(view_cone_cosine(settings_.intrinsics)) {
  if (settings_.home.size() == 0) settings_.home = Eigen::VectorXd::Zero(robot_.dof());
  if (settings_.self_collision) {
    self_collision_ = self_collision_matrix(robot_, collision_, settings_.self_collision_options);
    collision_.set_self_pairs(self_collision_shape_pairs(collision_, self_collision_));
  }
  if (settings_.path_collision) {
    path_ = std::make_unique<PathCollision>(robot_, collision_, settings_.path);
    collision_.set_pairs_apart(path_->pairs_apart(), robot_.lower(), robot_.upper());  // views skip them too
  }
  if (settings_.cache_entries > 0 && robot_.dof() <= kMaxCachedDof)
    cache_ = std::make_unique<Cache>(settings_.cache_entries);
  reserve_threads(1);
  if (settings_.repair == RepairScheme::Survey) {
    int na = 0;
    const std::vector<Viewpoint> grid = decode_grid(settings_.repair_grid, 0, na);
    for (const Viewpoint& v : grid) {
      if (!v.valid) continue;
      repair_genes_.push_back({v.alpha, v.beta});
      repair_distances_.push_back(v.distance);
      repair_directions_.push_back(direction(v.alpha, v.beta));
    }
    grid_survey_ = summarise_grid(grid, settings_.repair_grid);  // the pre-flight survey's, when its step
    seed_grid_ = grid_points(grid);                              // survey_seeds' (the same grid)
  }
}

PlanningProblem::~PlanningProblem() = default;

int PlanningProblem::required_covered(int features) const {
  if (settings_.min_coverage >= 1.0) return features;
  const double k = std::ceil(settings_.min_coverage * features - 1e-9);
  return std::clamp(static_cast<int>(k), std::min(1, features), features);
}

void PlanningProblem::reserve_threads(int threads) {
  while (static_cast<int>(states_.size()) < threads)
    states_.push_back(std::make_unique<ThreadState>(robot_, settings_.ik));
}

PlanningProblem::ThreadState& PlanningProblem::state(int thread) { return *states_.at(thread); }

double PlanningProblem::evaluate_one(const double* x, double* f, int thread) {
  ThreadState& st = state(thread);
  // A plan's outcome depends on its genes alone (the caches return what a recomputation would), so
  // a copy of one evaluated before takes its outcome, and is counted as the evaluation it replaces.
  PlanOutcome o;
  if (!cache_ || !cache_->plans.find(x, n_var(), o)) {
    const PlanEvaluation e = evaluate_genes(x, st, false);
    o = {e.f1, e.f2, e.f3, e.violation, e.repairs, e.lost, e.feasible};
    if (cache_) cache_->plans.insert(x, n_var(), o);
  }
  f[0] = o.f1;
  f[1] = o.f2;
  if (settings_.coverage_objective) f[2] = o.f3;
  ++st.stats.evaluations;
  st.stats.infeasible += !o.feasible;
  st.stats.repaired_viewpoints += o.repairs;
  st.stats.lost_viewpoints += o.lost;
  return settings_.handling == ConstraintHandling::Dominance ? o.violation : 0.0;
}

PlanEvaluation PlanningProblem::evaluate_plan(const Eigen::VectorXd& x) {
  if (x.size() != n_var()) SENSORPLAN_THROW(InvalidArgument, "a plan has ", n_var(), " genes, got ", x.size());
  if (!x.allFinite()) SENSORPLAN_THROW(InvalidArgument, "plan genes must be finite");
  for (int i = 0; settings_.free_distance() && i < settings_.cameras; ++i) {
    const double r = x[3 * i + 2];
    if (!(settings_.radius_min <= r && r <= settings_.radius_max))
      SENSORPLAN_THROW(InvalidArgument, "plan genes: camera ", i, "'s distance must be in [", settings_.radius_min,
                       ", ", settings_.radius_max, "], got ", r);
  }
  PlanEvaluation e = evaluate_genes(x.data(), state(0), true);
  for (Viewpoint& v : e.viewpoints) complete_incidence(v);
  return e;
}

Viewpoint PlanningProblem::decode_viewpoint(double alpha, double beta, const Eigen::VectorXd& seed, double distance) {
  if (std::isnan(distance) && settings_.free_distance())
    SENSORPLAN_THROW(InvalidArgument, "decode_viewpoint: a free camera distance needs the distance");
  if (std::isnan(distance)) distance = settings_.sphere_radius;
  if (settings_.free_distance() && !(settings_.radius_min <= distance && distance <= settings_.radius_max)) {
    SENSORPLAN_THROW(InvalidArgument, "decode_viewpoint: distance must be in [", settings_.radius_min, ", ",
                     settings_.radius_max, "], got ", distance);
  }
  if (!(std::isfinite(distance) && distance > 0))
    SENSORPLAN_THROW(InvalidArgument, "decode_viewpoint: distance must be > 0, got ", distance);
  Viewpoint v;
  decode(alpha, beta, distance, seed.size() ? seed : settings_.home, state(0), v);
  complete_incidence(v);
  return v;
}

void PlanningProblem::complete_incidence(Viewpoint& v) const {
  if (!v.valid) return;
  // The position try_viewpoint took the sight lines from (look_at_pose's), so the same numbers.
  const Eigen::Vector3d eye = viewing_sphere_point(v.alpha, v.beta, settings_.sphere_center, v.distance);
  v.incidence.resize(static_cast<std::size_t>(scene_.features().size()));
  scene_.incidences(eye, v.incidence.data());
}

PlanningStatistics PlanningProblem::statistics() const {
  PlanningStatistics total;
  for (const auto& s : states_) {
    total.ik += s->stats.ik;
    total.collision += s->stats.collision;
    total.visibility += s->stats.visibility;
    total.covariance += s->stats.covariance;
    total.motion += s->stats.motion;
    total.path += s->stats.path;
    total.viewpoint_decodes += s->stats.viewpoint_decodes;
    total.evaluations += s->stats.evaluations;
    total.infeasible += s->stats.infeasible;
    total.repaired_viewpoints += s->stats.repaired_viewpoints;
    total.lost_viewpoints += s->stats.lost_viewpoints;
  }
  total.cache_hits = cache_ ? cache_->viewpoints.hits() + cache_->sights.hits() : 0;
  return total;
}

// ---------------------------------------------------------------------------------------------------
// Viewpoints

bool PlanningProblem::try_viewpoint(double alpha, double beta, double distance, const Eigen::VectorXd& seed,
                                    ThreadState& st, Viewpoint& out, bool full) {
  out.alpha = alpha;
  out.beta = beta;
  out.distance = distance;
  out.valid = false;
  const Eigen::Isometry3d look = look_at_pose(alpha, beta, settings_.sphere_center, distance);
  if (scene_.position_blocked(look.translation())) return false;  // inside the object, below the table
  const CacheKey<3> position_key{bits_of(alpha), bits_of(beta), bits_of(distance)};
  char refused = 0;
  if (cache_ && cache_->unreachable.find(position_key, refused)) return false;
  Lap lap(profiling_);
  const auto q = st.solver.ik(base_inverse_ * look, seed);
  lap.add_to(st.stats.ik);
  if (!q) {
    if (cache_ && st.solver.last_refused_for_every_seed()) cache_->unreachable.insert(position_key, 1);
    return false;
  }
  st.solver.link_frames(*q, st.frames);
  const bool hit = collision_.in_collision(st.frames, *q);
  lap.add_to(st.stats.collision);
  if (hit) return false;
  out.camera_pose = settings_.base_pose * st.frames.back();
  bool sees = false;
  if (full) {
    sees = view_from(look, out);
  } else {
    // Validity only: whether some clear feature is in the image, from the cached sight of the
    // position if there is one, else feature by feature up to the first seen (the same test as
    // view_from's, stopped early); the kept viewpoint's sight comes after (complete_sight).
    const Camera camera(settings_.intrinsics, out.camera_pose);
    Sight sight;
    if (cache_ && cache_->sights.find(position_key, sight)) {
      for (std::size_t i = 0; i < sight.clear.size() && !sees; ++i) sees = scene_.in_view(camera, sight.clear[i]);
    } else {
      sees = scene_.sees_any(look.translation(), camera, look.linear().col(2), cos_view_cone_);
    }
    out.visible.clear();
    out.incidence.clear();
  }
  lap.add_to(st.stats.visibility);
  if (!sees) return false;
  out.joints = *q;
  out.valid = true;
  return true;
}

bool PlanningProblem::view_from(const Eigen::Isometry3d& look, Viewpoint& out) {
  const int m = scene_.features().size();
  // The position's sight lines (the costly part) are shared by every roll the IK may give it.
  Sight sight;
  const CacheKey<3> sight_key{bits_of(out.alpha), bits_of(out.beta), bits_of(out.distance)};
  if (!cache_ || !cache_->sights.find(sight_key, sight)) {
    scene_.clear_features(look.translation(), sight.clear, sight.incidence, look.linear().col(2), cos_view_cone_);
    for (double& x : sight.incidence) x = Scene::incidence_from_cosine(x);
    if (cache_) cache_->sights.insert(sight_key, sight);
  }
  const Camera camera(settings_.intrinsics, out.camera_pose);
  out.visible.assign(m, 0);
  // Only the clear features' incidences: the engine's evaluation reads no other (complete_incidence).
  out.incidence.assign(m, 0.0);
  bool sees = false;
  for (std::size_t i = 0; i < sight.clear.size(); ++i) {
    const int j = sight.clear[i];
    const bool in = scene_.in_view(camera, j);
    out.visible[j] = in;
    out.incidence[j] = sight.incidence[i];
    sees = sees || in;
  }
  return sees;
}

void PlanningProblem::complete_sight(Viewpoint& v) {
  if (!v.valid || !v.visible.empty()) return;
  // The look-at pose try_viewpoint took, from the same genes: the same position, bit for bit.
  view_from(look_at_pose(v.alpha, v.beta, settings_.sphere_center, v.distance), v);
}

void PlanningProblem::decode(double alpha, double beta, double distance, const Eigen::VectorXd& seed, ThreadState& st,
                             Viewpoint& out) {
  CacheKey<3 + kMaxCachedDof> key{};
  if (cache_) {
    key = Cache::viewpoint_key(alpha, beta, distance, seed);
    if (cache_->viewpoints.find(key, out)) return;
  }
  ++st.stats.viewpoint_decodes;
  out = Viewpoint();
  if (!try_viewpoint(alpha, beta, distance, seed, st, out)) {
    int draws = 0;
    const bool repaired = settings_.repair == RepairScheme::Paper
                              ? repair_by_draws(alpha, beta, distance, seed, st, out, draws)
                              : repair_from_survey(alpha, beta, distance, seed, st, out, draws);
    out.repaired = repaired;
    out.repair_draws = draws;
    if (repaired && cache_ && settings_.write_back > 0.0) {
      // The genome will hold the repair, and decoding it from the same seed succeeds at once with
      // this very result: keep that too, so the evaluation after the write-back costs nothing.
      Viewpoint direct = out;
      direct.repaired = false;
      direct.repair_draws = 0;
      cache_->viewpoints.insert(Cache::viewpoint_key(out.alpha, out.beta, out.distance, seed), direct);
    }
    if (!repaired) {  // lost: keep the genes' values for the record
      out = Viewpoint();
      out.alpha = alpha;
      out.beta = beta;
      out.distance = distance;
      out.repair_draws = draws;
    }
  }
  if (cache_) cache_->viewpoints.insert(key, out);
}

bool PlanningProblem::repair_by_draws(double alpha, double beta, double distance, const Eigen::VectorXd& seed,
                                      ThreadState& st, Viewpoint& out, int& draws) {
  const PlanningSettings& s = settings_;
  Random random(s.free_distance() ? repair_seed(alpha, beta, distance) : repair_seed(alpha, beta));  // §4.2 steps 1-2
  const double da = s.azimuth_upper - s.azimuth_lower;
  const double db = s.elevation_upper - s.elevation_lower;
  while (draws < s.repair_tries) {
    ++draws;
    const double a = s.azimuth_lower + da * random.uniform();
    const double b = s.elevation_lower + db * random.uniform();
    // A free distance is drawn too, after the angles (so a fixed sphere draws what it always drew).
    const double r = s.free_distance() ? s.radius_min + (s.radius_max - s.radius_min) * random.uniform() : distance;
    if (try_viewpoint(a, b, r, seed, st, out)) return true;
  }
  return false;
}

bool PlanningProblem::try_grid_viewpoint(double alpha, double beta, double distance, const Eigen::VectorXd& seed,
                                         ThreadState& st, Viewpoint& out) {
  if (!cache_) return try_viewpoint(alpha, beta, distance, seed, st, out, false);
  const auto key = Cache::viewpoint_key(alpha, beta, distance, seed);
  GridTry known;
  if (cache_->grid_tries.find(key, known)) {
    // What try_viewpoint(..., full = false) leaves in out: the genes, validity, and for a valid one
    // the configuration and camera pose, no visibility yet.
    out.alpha = alpha;
    out.beta = beta;
    out.distance = distance;
    out.valid = known.valid;
    if (known.valid) {
      out.joints = known.joints;
      out.camera_pose = known.camera_pose;
      out.visible.clear();
      out.incidence.clear();
    }
    return known.valid;
  }
  const bool valid = try_viewpoint(alpha, beta, distance, seed, st, out, false);
  known.valid = valid;
  if (valid) {
    known.joints = out.joints;
    known.camera_pose = out.camera_pose;
  }
  cache_->grid_tries.insert(key, known);
  return valid;
}

bool PlanningProblem::repair_from_survey(double alpha, double beta, double distance, const Eigen::VectorXd& seed,
                                         ThreadState& st, Viewpoint& out, int& draws) {
  // The valid grid viewpoints by angle from the invalid one (-cos, monotone in the angle; ties by
  // index), or with a free distance by the distance between the camera positions, sorted lazily:
  // most repairs take the first candidate.
  const Eigen::Vector3d u = direction(alpha, beta);
  auto& order = st.nearest;
  order.resize(repair_directions_.size());
  if (settings_.free_distance()) {
    for (std::size_t k = 0; k < order.size(); ++k)
      order[k] = {(distance * u - repair_distances_[k] * repair_directions_[k]).squaredNorm(), static_cast<int>(k)};
  } else {
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = {-u.dot(repair_directions_[k]), static_cast<int>(k)};
  }
  const std::size_t tries = std::min(order.size(), static_cast<std::size_t>(settings_.repair_tries));
  std::size_t sorted = 0;
  for (std::size_t t = 0; t < tries; ++t) {
    if (t == sorted) {
      const std::size_t next = std::min(tries, std::max<std::size_t>(4, 2 * sorted));
      std::partial_sort(order.begin() + t, order.begin() + next, order.end());
      sorted = next;
    }
    ++draws;
    const auto& g = repair_genes_[order[t].second];
    const double gr = repair_distances_[order[t].second];
    if (!try_grid_viewpoint(g[0], g[1], gr, seed, st, out)) continue;
    // Bisect between the valid viewpoint (va, vb, vr) and the invalid one (ia, ib, ir), in genes (the
    // azimuth the short way round when it is periodic, then wrapped into its bounds).
    const bool periodic = settings_.azimuth_upper - settings_.azimuth_lower >= 360.0;
    double va = g[0], vb = g[1], vr = gr, ia = alpha, ib = beta, ir = distance;
    for (int r = 0; r < settings_.repair_refinements; ++r) {
      const double ma =
          bound_azimuth(periodic ? va + 0.5 * std::remainder(ia - va, 360.0) : 0.5 * (va + ia), settings_);
      const double mb = 0.5 * (vb + ib);
      const double mr = settings_.free_distance() ? 0.5 * (vr + ir) : distance;
      ++draws;
      if (try_viewpoint(ma, mb, mr, seed, st, st.trial, false)) {
        std::swap(out, st.trial);
        va = ma;
        vb = mb;
        vr = mr;
      } else {
        ia = ma;
        ib = mb;
        ir = mr;
      }
    }
    Lap lap(profiling_);
    complete_sight(out);  // the kept viewpoint's sight only
    lap.add_to(st.stats.visibility);
    return true;
  }
  return false;
}

// ---------------------------------------------------------------------------------------------------
// Plans

void PlanningProblem::decode_plan(const double* x, ThreadState& st, PlanEvaluation& e) {
  const int n = settings_.cameras;
  const int g = settings_.genes_per_camera();
  e.viewpoints.resize(n);
  Eigen::VectorXd seed = settings_.home;
  for (int i = 0; i < n; ++i) {
    Viewpoint& v = e.viewpoints[i];
    decode(x[g * i], x[g * i + 1], settings_.free_distance() ? x[g * i + 2] : settings_.sphere_radius, seed, st, v);
    if (v.valid) {
      seed = v.joints;  // continuity: the next viewpoint starts from this configuration
      e.repairs += v.repaired;
    } else {
      ++e.lost;
    }
  }
}

int PlanningProblem::threads_for(long rows, int threads) const {
  return std::min(resolve_threads(threads), static_cast<int>(std::max(1L, rows / parallel_grain())));
}

void PlanningProblem::repair(Eigen::Ref<RowMatrixXd> X, int threads) {
  if (!(settings_.write_back > 0.0)) return;
  const int used = threads_for(X.rows(), threads);
  reserve_threads(used);
  parallel_for(X.rows(), used, [&](long r, int thread) {
    double* x = X.row(r).data();
    if (settings_.write_back < 1.0 && !(Random(genes_hash(x, X.cols())).uniform() < settings_.write_back)) return;
    ThreadState& st = state(thread);
    PlanEvaluation e;
    decode_plan(x, st, e);
    // Counted here: the evaluation that follows sees the repaired genes and repairs nothing.
    st.stats.repaired_viewpoints += e.repairs;
    const int g = settings_.genes_per_camera();
    for (int i = 0; i < settings_.cameras; ++i) {
      if (!e.viewpoints[i].repaired) continue;
      x[g * i] = e.viewpoints[i].alpha;
      x[g * i + 1] = e.viewpoints[i].beta;
      if (settings_.free_distance()) x[g * i + 2] = e.viewpoints[i].distance;
    }
  });
}

std::vector<Viewpoint> PlanningProblem::decode_grid(double step_deg, int threads, int& na) {
  if (!(std::isfinite(step_deg) && step_deg > 0))
    SENSORPLAN_THROW(InvalidArgument, "survey: step must be > 0, got ", step_deg);
  const bool periodic = settings_.azimuth_upper - settings_.azimuth_lower >= 360.0;
  const double span_a = settings_.azimuth_upper - settings_.azimuth_lower;
  const double span_b = settings_.elevation_upper - settings_.elevation_lower;
  // A full circle's upper bound is its lower one again; a bounded range keeps both ends.
  na = static_cast<int>(std::floor(span_a / step_deg + 1e-9)) + (periodic ? 0 : 1);
  const int nb = static_cast<int>(std::floor(span_b / step_deg + 1e-9)) + 1;
  const std::vector<double> distances = settings_.survey_distances();  // one layer of the grid each
  std::vector<Viewpoint> decoded(static_cast<std::size_t>(na) * nb * distances.size());
  const int used = threads_for(static_cast<long>(decoded.size()), threads);
  reserve_threads(used);
  const int columns = na;
  const long layer = static_cast<long>(na) * nb;
  parallel_for(static_cast<long>(decoded.size()), used, [&](long k, int thread) {
    const double alpha = settings_.azimuth_lower + step_deg * static_cast<double>(k % columns);
    const double beta = settings_.elevation_lower + step_deg * static_cast<double>((k % layer) / columns);
    try_viewpoint(alpha, beta, distances[k / layer], settings_.home, state(thread), decoded[k]);
  });
  return decoded;
}

SphereSurvey PlanningProblem::summarise_grid(const std::vector<Viewpoint>& decoded, double step_deg) const {
  const int m = scene_.features().size();
  SphereSurvey out;
  out.step = step_deg;
  out.distances = settings_.survey_distances();
  out.viewpoints = static_cast<int>(decoded.size());
  out.seen_from.assign(m, 0);
  for (const Viewpoint& v : decoded) {
    if (!v.valid) continue;
    ++out.valid;
    for (int j = 0; j < m; ++j) out.seen_from[j] += v.visible[j];
  }
  return out;
}

bool PlanningProblem::leg_collides(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, ThreadState& st) {
  if (!cache_) return path_->collides(qa, qb, st.solver, st.frames);
  const auto key = Cache::leg_key(qa, qb);
  char hit = 0;
  if (cache_->legs.find(key, hit)) return hit != 0;
  hit = path_->collides(qa, qb, st.solver, st.frames) ? 1 : 0;
  cache_->legs.insert(key, hit);
  return hit != 0;
}

RowMatrixXd PlanningProblem::survey_seeds(int count, std::uint64_t seed, bool ladder) {
  if (count < 0) SENSORPLAN_THROW(InvalidArgument, "survey seeds: count must be >= 0, got ", count);
  RowMatrixXd X(count, n_var());
  if (count == 0) return X;
  const double step = settings_.repair_grid;
  // The survey repair's grid, made when the problem was built; else decoded here, into a local (the
  // call releases the GIL, so nothing of the problem's may be filled lazily).
  std::vector<GridPoint> decoded;
  if (seed_grid_.empty()) {
    int na = 0;
    decoded = grid_points(decode_grid(step, 0, na));
  }
  const std::vector<GridPoint>& grid = seed_grid_.empty() ? decoded : seed_grid_;
  int most = -1;
  for (const GridPoint& p : grid) most = std::max(most, p.seen);
  if (most <= 0) SENSORPLAN_THROW(InvalidArgument, "survey seeds: no grid viewpoint is valid");
  std::vector<int> centres;
  for (std::size_t k = 0; k < grid.size(); ++k)
    if (grid[k].seen == most) centres.push_back(static_cast<int>(k));
  Random random(seed ^ 0x5eed5eed5eed5eedULL);
  const PlanningSettings& s = settings_;
  const int g = s.genes_per_camera();
  // A free distance within half a grid layer of the centre's (drawn after the angles).
  const double layer = s.free_distance() ? (s.radius_max - s.radius_min) / (s.radius_levels - 1) : 0.0;
  for (int r = 0; r < count; ++r) {
    const GridPoint& c = grid[centres[random.below(centres.size())]];
    const double shrink = ladder ? seed_ladder_shrink(r, count, step, c.distance) : 1.0;
    const double spread = step * shrink;
    for (int i = 0; i < s.cameras; ++i) {
      const double a = bound_azimuth(c.alpha + spread * (random.uniform() - 0.5), s);
      const double b = std::clamp(c.beta + spread * (random.uniform() - 0.5), s.elevation_lower, s.elevation_upper);
      X(r, g * i) = a;
      X(r, g * i + 1) = b;
      if (s.free_distance())
        X(r, g * i + 2) =
            std::clamp(c.distance + layer * shrink * (random.uniform() - 0.5), s.radius_min, s.radius_max);
    }
  }
  return X;
}

std::vector<PlanningProblem::GridPoint> PlanningProblem::grid_points(const std::vector<Viewpoint>& grid) {
  std::vector<GridPoint> points(grid.size());
  for (std::size_t k = 0; k < grid.size(); ++k) {
    const Viewpoint& v = grid[k];
    points[k] = {v.alpha, v.beta, v.distance, -1};
    if (!v.valid) continue;
    points[k].seen = 0;
    for (std::uint8_t s : v.visible) points[k].seen += s;
  }
  return points;
}

SphereSurvey PlanningProblem::survey(double step_deg, int threads) {
  if (grid_survey_ && grid_survey_->step == step_deg) return *grid_survey_;
  int na = 0;
  return summarise_grid(decode_grid(step_deg, threads, na), step_deg);
}

PlanEvaluation PlanningProblem::evaluate_genes(const double* x, ThreadState& st, bool detail) {
  const int n = settings_.cameras;
  const int m = scene_.features().size();
  PlanEvaluation e;
  decode_plan(x, st, e);

  // Data sufficiency counts viewpoints, not cameras: cameras at one position (a repair may send two
  // to the same grid viewpoint; any alpha at the pole) see a feature along one ray and cannot
  // triangulate it, so a feature seen from one position counts one view however many cameras stand there.
  e.view_counts.assign(m, 0);
  std::vector<int> earlier;  // valid cameras before i at i's position
  for (int i = 0; i < n; ++i) {
    const Viewpoint& v = e.viewpoints[i];
    if (!v.valid) continue;
    earlier.clear();
    for (int k = 0; k < i; ++k) {
      const Viewpoint& w = e.viewpoints[k];
      if (w.valid && (w.camera_pose.translation() - v.camera_pose.translation()).norm() <= kCoincidentCameras)
        earlier.push_back(k);
    }
    int* const counts = e.view_counts.data();
    const std::uint8_t* const seen = v.visible.data();
    if (earlier.empty()) {  // the common case: no camera before i at its position
      for (int j = 0; j < m; ++j) counts[j] += seen[j] != 0;
      continue;
    }
    for (int j = 0; j < m; ++j) {
      bool counted = false;
      for (int k : earlier) counted = counted || e.viewpoints[k].visible[j];
      counts[j] += seen[j] && !counted;
    }
  }
  double missing = 0.0;
  const int required = required_covered(m);
  if (required == m) {
    for (int c : e.view_counts) missing += std::max(0, settings_.min_views - c);
  } else {
    // The `required` features nearest to being covered: their missing views, fewest first.
    std::vector<int>& short_by = st.short_by;
    short_by.resize(m);
    for (int j = 0; j < m; ++j) short_by[j] = std::max(0, settings_.min_views - e.view_counts[j]);
    std::nth_element(short_by.begin(), short_by.begin() + (required - 1), short_by.end());
    for (int j = 0; j < required; ++j) missing += short_by[j];
  }
  for (int c : e.view_counts) e.covered += c >= settings_.min_views;
  e.coverage = m > 0 ? static_cast<double>(e.covered) / m : 0.0;
  e.violation = missing + e.lost;
  e.feasible = e.violation == 0.0;
  if (!e.feasible && !detail) {
    e.f1 = e.f2 = settings_.penalty;
    e.f3 = 1.0;
    return e;
  }

  // f1 (Eq. 1, 3): the covariance of every feature from the cameras that see it.
  Lap lap(profiling_);
  st.cameras.clear();
  std::vector<int> camera_of(n, -1);
  for (int i = 0; i < n; ++i) {
    if (!e.viewpoints[i].valid) continue;
    camera_of[i] = static_cast<int>(st.cameras.size());
    st.cameras.emplace_back(settings_.intrinsics, e.viewpoints[i].camera_pose);
  }
  const Eigen::Vector3d nan3 = Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
  if (detail) e.covariances.assign(m, nan3.asDiagonal());
  double f1 = 0.0;
  for (int j = 0; j < m; ++j) {
    const bool covered = e.view_counts[j] >= settings_.min_views;
    if (e.view_counts[j] < 2 || (!covered && !detail)) continue;
    st.observations.clear();
    for (int i = 0; i < n; ++i) {
      const Viewpoint& v = e.viewpoints[i];
      if (v.valid && v.visible[j]) st.observations.push_back({&st.cameras[camera_of[i]], v.incidence[j]});
    }
    const Eigen::Matrix3d cov = point_covariance(st.observations, scene_.features().points[j], settings_.noise);
    if (covered) f1 = std::max(f1, accuracy_metric(cov, settings_.accuracy));  // Eq. 3: the worst covered feature
    if (detail) e.covariances[j] = cov;
  }
  lap.add_to(st.stats.covariance);

  // f2 (Eq. 5) over the valid viewpoints.
  std::vector<Eigen::VectorXd> configurations;
  for (const Viewpoint& v : e.viewpoints) {
    if (v.valid) configurations.push_back(v.joints);
  }
  e.order.resize(configurations.size());
  for (std::size_t i = 0; i < e.order.size(); ++i) e.order[i] = static_cast<int>(i);
  double f2 = 0.0;
  const int nc = static_cast<int>(configurations.size());
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic> leg;  // -1 unknown, 0 free, 1 colliding
  leg.setConstant(nc, nc, -1);
  const auto collides = [&](int a, int b) {
    if (leg(a, b) < 0) leg(a, b) = leg(b, a) = leg_collides(configurations[a], configurations[b], st) ? 1 : 0;
    return leg(a, b) == 1;
  };
  if (settings_.order == VisitingOrder::Shortest) {
    const Eigen::MatrixXd psi = motion_matrix(motion_, configurations, &st.solver);
    if (path_) {
      // The colliding legs made dear: the shortest order takes one only when every order must.
      Eigen::MatrixXd avoid = psi;
      const double dear = 1e6 * (1.0 + psi.cwiseAbs().maxCoeff());
      for (int a = 0; a < nc; ++a)
        for (int b = a + 1; b < nc; ++b)
          if (collides(a, b)) avoid(a, b) = avoid(b, a) = psi(a, b) + dear;
      e.order = shortest_order(avoid);
      // An open path may be walked either way: start where the leg from home is free.
      if (nc > 1 && leg_collides(settings_.home, configurations[e.order.front()], st) &&
          psi.isApprox(psi.transpose()) && !leg_collides(settings_.home, configurations[e.order.back()], st)) {
        std::reverse(e.order.begin(), e.order.end());
      }
    } else {
      e.order = shortest_order(psi);
    }
    f2 = path_cost(psi, e.order);
  } else {
    for (std::size_t t = 1; t < configurations.size(); ++t) {
      f2 += motion_step(motion_, configurations[t - 1], configurations[t], &st.solver);  // Eq. 5
    }
  }
  // Report the order as genome indices of the viewpoints.
  std::vector<int> genome_index;
  for (int i = 0; i < n; ++i) {
    if (e.viewpoints[i].valid) genome_index.push_back(i);
  }
  lap.add_to(st.stats.motion);
  // Motion between views: home -> the first view, then view to view in the visiting order.
  if (path_ && nc > 0) {
    e.colliding_legs += leg_collides(settings_.home, configurations[e.order.front()], st) ? 1 : 0;
    for (std::size_t t = 1; t < e.order.size(); ++t) e.colliding_legs += collides(e.order[t - 1], e.order[t]) ? 1 : 0;
    e.violation += e.colliding_legs;
    e.feasible = e.violation == 0.0;
    lap.add_to(st.stats.path);
  }
  for (int& k : e.order) k = genome_index[k];

  if (e.feasible) {
    e.f1 = f1;
    e.f2 = f2;
    e.f3 = static_cast<double>(m - e.covered) / m;
  } else {
    e.f1 = e.f2 = settings_.penalty;
    e.f3 = 1.0;
  }
  return e;
}

}  // namespace sensorplan
