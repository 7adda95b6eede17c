// The sensor-planning problem of the paper (§2-§4): a plan of n viewpoints on the viewing sphere,
// encoded as x = (alpha_1, beta_1, ..., alpha_n, beta_n) in degrees (Eq. 6), scored by the
// reconstruction accuracy f1 (Eq. 1-3) and the robot motion f2 (Eq. 5).
// Free camera distance (beyond the paper, its future work "relaxing the viewpoint placement
// constraints"): with a radius range [radius_min, radius_max] each camera has a third gene, its
// distance r from the sphere's centre, x = (alpha_1, beta_1, r_1, ..., alpha_n, beta_n, r_n) in R^3n;
// the camera stands at distance r along the viewing direction and looks at the centre. Everything
// below (repair, survey, cache) then works over the distance too.
//
// Decoding one viewpoint (local restrictions, §4.2): the look-at camera pose on the sphere; the
// camera must not be inside the object or the environment; IK (free roll, warm-started from the
// previous viewpoint's configuration, the first from home) within the joint limits; no collision of
// the robot with the object or the environment; at least one feature visible from the camera as
// the robot holds it (the IK's roll decides what falls inside the image).
//
// Repair (§4.2), RepairScheme::Paper: an invalid viewpoint is replaced, for evaluation only, by
// (alpha, beta) drawn from a generator seeded by a fixed linear combination of its own alpha and
// beta (and r, also drawn, within its range, under a free distance), until a valid one turns up or repair_tries draws
// are spent (then the viewpoint is lost and the plan infeasible). RepairScheme::Survey draws nothing: a grid of the
// sphere decoded from home when the problem is built knows which viewpoints are valid; an invalid viewpoint tries the
// valid grid viewpoints nearest it on the sphere, nearest first (up to repair_tries; under a free distance the grid has
// radius_levels distances and "nearest" is by the distance between camera positions), and the first that is valid from
// its own IK seed is moved back toward it by bisection (repair_refinements halvings), so the repair lands in the valid
// region next to the viewpoint the genes asked for. Either way the same invalid viewpoint (and the same IK seed) always
// gets the same repair. With write_back the engine's genome takes the repaired values (Problem::repair, before each
// batch is evaluated).
//
// Data sufficiency (global restriction): every feature must be seen by at least min_views valid
// cameras at distinct positions (kCoincidentCameras). Its violation is the total number of missing
// views, plus one per lost viewpoint.
// Coverage (beyond the paper): a feature is covered when at least min_views valid cameras at distinct
// positions see it, and a plan's coverage is the fraction of features covered. With min_coverage < 1,
// data sufficiency asks for k = max(1, ceil(min_coverage m)) covered features of the m: the violation
// counts the missing views of the k features nearest to being covered (the fewest missing views
// first), so with min_coverage = 1 it is the paper's sum over all features. f1 (Eq. 3) is the worst
// metric over the covered features only. With coverage_objective the engine gets a third
// objective, f3 = 1 - coverage = (m - covered) / m, to minimise (1 for a violating plan).
//   Dominance: the engine gets that violation (Deb's constrained domination).
//   Penalty (the paper): a violating plan gets f1 = f2 = penalty and is reported feasible to the
//   engine, so it still takes part in the evolution (§4.2: "f2(x) = 2.0").
// Either way a violating plan's objectives are the penalty values, and it is never on the final front.
//
// Determinism and speed: the evaluation of a plan depends on its genes only. The viewpoint decode
// (IK, collision, visibility: nearly all the cost) is a pure function of (alpha, beta, r, IK seed), so
// its results are kept in a bounded, sharded, thread-safe cache keyed by those exact bits; a hit
// returns exactly what a recomputation would, so results do not depend on the cache or the threads.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sensorplan/camera.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/motion.hpp"
#include "sensorplan/nsga2.hpp"
#include "sensorplan/path_collision.hpp"
#include "sensorplan/problem.hpp"
#include "sensorplan/robot.hpp"
#include "sensorplan/robot_collision.hpp"
#include "sensorplan/scene.hpp"
#include "sensorplan/self_collision.hpp"
#include "sensorplan/uncertainty.hpp"

namespace sensorplan {

enum class ConstraintHandling { Dominance, Penalty };
ConstraintHandling parse_constraint_handling(const std::string& name);  // "dominance", "penalty"

enum class RepairScheme { Paper, Survey };
RepairScheme parse_repair_scheme(const std::string& name);  // "paper", "survey"
std::string repair_scheme_name(RepairScheme scheme);

// Camera centres closer than this (m) are one viewpoint for data sufficiency: a feature seen from
// there counts one view however many cameras stand there (two coincident cameras cannot triangulate).
// Far above the IK's position tolerance (1e-7 m), far below any useful baseline.
constexpr double kCoincidentCameras = 1e-6;

// The survey seeds' ladder (PlanningProblem::survey_seeds): seed r of `count` clusters its cameras
// within step * shrink of its grid viewpoint, the shrink falling geometrically from 1 (the first
// seed) to kSeedLadderFloor coincidence radii (kCoincidentCameras) across the cluster at `distance`
// (m) from the centre (the last). 1 for fewer than two seeds.
constexpr double kSeedLadderFloor = 4.0;
double seed_ladder_shrink(int r, int count, double step_deg, double distance);

struct PlanningSettings {
  int cameras = 4;
  Intrinsics intrinsics;
  Eigen::Vector3d sphere_center = Eigen::Vector3d::Zero();  // world frame, m
  double sphere_radius = 0.45;                              // m
  // Free camera distance: with radius_max > 0, camera i's distance from the centre is its gene
  // x[3i+2] in [radius_min, radius_max] (m), and sphere_radius is not used. The survey grid (and the
  // survey repair's) takes radius_levels distances evenly from radius_min to radius_max.
  double radius_min = 0.0, radius_max = 0.0;
  int radius_levels = 3;
  double azimuth_lower = -180.0, azimuth_upper = 180.0;  // deg, periodic
  double elevation_lower = 0.0, elevation_upper = 90.0;  // deg
  int min_views = 2;
  double min_coverage = 1.0;        // fraction of the features data sufficiency asks to be covered
  bool coverage_objective = false;  // f3 = 1 - coverage, a third objective
  NoiseModel noise;
  AccuracyMetric accuracy = AccuracyMetric::MaxDiagonal;
  MotionMetric motion = MotionMetric::Joint;
  Eigen::VectorXd joint_weights;  // MotionMetric::Weighted
  VisitingOrder order = VisitingOrder::Genome;
  ConstraintHandling handling = ConstraintHandling::Dominance;
  double penalty = 2.0;
  int repair_tries = 100;
  RepairScheme repair = RepairScheme::Survey;  // the default of paper.toml (why: docs/benchmarks.md)
  double repair_grid = 5.0;                    // deg, the survey repair's grid step (the pre-flight survey's)
  int repair_refinements = 3;  // bisection steps of the survey repair from the grid toward the invalid viewpoint
  // The share of the plans with a repaired viewpoint whose genome takes the repair (Lamarckian repair):
  // 0 evaluates the repair only (the paper), 1 writes every repair back.
  double write_back = 0.0;
  Eigen::VectorXd home;                                         // first IK seed; empty: zeros
  Eigen::Isometry3d base_pose = Eigen::Isometry3d::Identity();  // robot base in the world
  std::size_t cache_entries = 1 << 16;                          // viewpoint cache bound (0: no cache)
  // IK budget per viewpoint: 40 iterations from the seed and one restart. Less than a one-off solve
  // (kinematics.hpp), because an unreachable viewpoint is repaired anyway and a failing attempt costs
  // its whole budget; measured on the paper scenario, more restarts cost time without a better front.
  IkOptions ik = planning_ik_options();
  // Self-collision of the arm (and the camera body): the pairs of self_collision.hpp are checked at
  // every viewpoint with the object and the environment.
  bool self_collision = true;
  SelfCollisionOptions self_collision_options;
  // Motion between views (path_collision.hpp): the straight joint path home -> first view and between
  // consecutive views is checked; a colliding leg counts in the violation like a lost viewpoint, and
  // the shortest order avoids colliding legs where it can.
  bool path_collision = true;
  PathCheckOptions path;

  static IkOptions planning_ik_options() {
    IkOptions o;
    o.max_iterations = 40;
    o.restarts = 1;
    return o;
  }

  bool free_distance() const { return radius_max > 0.0; }
  int genes_per_camera() const { return free_distance() ? 3 : 2; }
  // The distances of the survey grid: {sphere_radius}, or radius_levels from radius_min to radius_max.
  std::vector<double> survey_distances() const;

  void validate(const Robot& robot) const;  // throws InvalidArgument naming the setting
};

// One decoded viewpoint.
struct Viewpoint {
  double alpha = 0.0, beta = 0.0;  // deg, as evaluated (after repair)
  double distance = 0.0;           // m from the sphere's centre, as evaluated (the radius when fixed)
  bool valid = false;
  bool repaired = false;
  int repair_draws = 0;
  Eigen::VectorXd joints;                                         // valid only
  Eigen::Isometry3d camera_pose = Eigen::Isometry3d::Identity();  // world, as the robot holds it
  std::vector<std::uint8_t> visible;                              // per feature
  std::vector<double> incidence;                                  // deg, per feature
};

// Everything about one plan, for results and checks.
struct PlanEvaluation {
  std::vector<Viewpoint> viewpoints;         // in genome order
  std::vector<int> order;                    // visiting order (indices of valid viewpoints)
  std::vector<int> view_counts;              // per feature: distinct camera positions that see it
  std::vector<Eigen::Matrix3d> covariances;  // per feature; NaN where views < max(2, min_views)
  double f1 = 0.0, f2 = 0.0;                 // as given to the engine
  double f3 = 1.0;                           // 1 - coverage as given to the engine (coverage_objective)
  int covered = 0;                           // features seen by >= min_views valid cameras
  double coverage = 0.0;                     // covered / features
  double violation = 0.0;                    // missing views + lost viewpoints
  bool feasible = false;                     // violation == 0
  int repairs = 0;                           // viewpoints that were repaired
  int lost = 0;                              // viewpoints that could not be repaired
  int colliding_legs = 0;                    // legs of the joint path that collide (path_collision)
};

// What a grid over the viewing sphere can do, each grid viewpoint decoded from home without repair:
// the pre-flight check that a scenario can have a feasible plan at all.
struct SphereSurvey {
  double step = 0.0;              // deg between grid lines
  std::vector<double> distances;  // m, the grid's distances from the centre (one: the fixed sphere)
  int viewpoints = 0;             // grid viewpoints decoded
  int valid = 0;                  // of which valid
  std::vector<int> seen_from;     // per feature: valid grid viewpoints that see it
};

// Counts over all evaluations so far, and (when profiling) wall time per part of the evaluation in
// seconds, summed over threads. The plan counts depend on the genes evaluated only; decodes and
// cache hits also on the schedule.
struct PlanningStatistics {
  long evaluations = 0, infeasible = 0, repaired_viewpoints = 0, lost_viewpoints = 0;
  long viewpoint_decodes = 0, cache_hits = 0;
  double ik = 0, collision = 0, visibility = 0, covariance = 0, motion = 0, path = 0;
};

class PlanningProblem : public ParallelProblem {
 public:
  PlanningProblem(const Robot& robot, const Scene& scene, const PlanningSettings& settings);
  ~PlanningProblem() override;

  const PlanningSettings& settings() const { return settings_; }
  const Robot& robot() const { return robot_; }
  const Scene& scene() const { return scene_; }

  // The full evaluation of one plan (2n genes, 3n with a free distance), on the calling thread.
  PlanEvaluation evaluate_plan(const Eigen::VectorXd& x);
  // One viewpoint on its own, with its repair, from `seed` joints (empty: home), at `distance` from
  // the centre (NaN: the fixed sphere's radius; required with a free distance, within its range).
  Viewpoint decode_viewpoint(double alpha, double beta, const Eigen::VectorXd& seed,
                             double distance = std::numeric_limits<double>::quiet_NaN());
  // Decodes the grid alpha = azimuth_lower + k step (periodic: below azimuth_upper), beta =
  // elevation_lower + l step (up to elevation_upper), at each of settings().survey_distances(), from
  // home, in parallel.
  SphereSurvey survey(double step_deg, int threads);

  // Replaces the repaired viewpoints' genes in X by their repairs, in the share settings().write_back
  // of the rows, chosen by a hash of each row's genes (the same rows whatever the thread count).
  void repair(Eigen::Ref<RowMatrixXd> X, int threads) override;

  void set_profiling(bool on) { profiling_ = on; }
  PlanningStatistics statistics() const;
  // The self-collision pairs in force (empty matrix when settings().self_collision is off).
  const SelfCollisionMatrix& self_collision() const { return self_collision_; }

  // `count` plans for the initial population, made from the survey grid (repair_grid step, decoded
  // from home): each clusters its cameras around one valid grid viewpoint among those that see the
  // most features (all of them, in a scenario that allows it), within half a grid step of it, so
  // the run starts with feasible plans of little motion. With `ladder`, seed r's cluster is
  // seed_ladder_shrink(r, ...) of that (the same draws, drawn toward the grid viewpoint), down to a
  // few coincidence radii across: the least-motion end of the front. Deterministic for `seed`.
  RowMatrixXd survey_seeds(int count, std::uint64_t seed, bool ladder = false);

  // Covered features data sufficiency asks of a plan over `features`: max(1, ceil(min_coverage m)).
  int required_covered(int features) const;

  // The valid viewpoints of the survey repair's grid, (alpha, beta) in degrees (empty under the paper's),
  // and their distances from the centre (m).
  const std::vector<std::array<double, 2>>& repair_viewpoints() const { return repair_genes_; }
  const std::vector<double>& repair_distances() const { return repair_distances_; }

 protected:
  double evaluate_one(const double* x, double* f, int thread) override;
  void reserve_threads(int threads) override;

 private:
  struct ThreadState;
  struct Cache;
  ThreadState& state(int thread);
  PlanEvaluation evaluate_genes(const double* x, ThreadState& st, bool detail);
  bool leg_collides(const Eigen::VectorXd& qa, const Eigen::VectorXd& qb, ThreadState& st);
  // The viewpoints of a plan in genome order, each warm-started from the last valid one before it.
  void decode_plan(const double* x, ThreadState& st, PlanEvaluation& e);
  int threads_for(long rows, int threads) const;
  // Fills a valid viewpoint's incidence angles of every feature (the decode keeps those of the
  // features clear from its position only).
  void complete_incidence(Viewpoint& v) const;
  void decode(double alpha, double beta, double distance, const Eigen::VectorXd& seed, ThreadState& st, Viewpoint& out);
  // A viewpoint from the genes, valid or not. With full = false, a valid one gets no visibility yet
  // (visible and incidence empty): whether it sees any feature is settled feature by feature, with
  // the first it sees, and complete_sight fills the rest for the one the repair keeps.
  bool try_viewpoint(double alpha, double beta, double distance, const Eigen::VectorXd& seed, ThreadState& st,
                     Viewpoint& out, bool full = true);
  void complete_sight(Viewpoint& v);
  // The features a camera at `look` (the look-at pose) with the IK's pose out.camera_pose sees, into
  // out.visible and out.incidence (the clear ones'); whether it sees any.
  bool view_from(const Eigen::Isometry3d& look, Viewpoint& out);
  // The grid of survey(), each viewpoint decoded from home without repair, and its size along alpha.
  std::vector<Viewpoint> decode_grid(double step_deg, int threads, int& na);
  SphereSurvey summarise_grid(const std::vector<Viewpoint>& decoded, double step_deg) const;
  bool repair_by_draws(double alpha, double beta, double distance, const Eigen::VectorXd& seed, ThreadState& st,
                       Viewpoint& out, int& draws);
  // try_viewpoint(..., full = false) of a survey-repair grid viewpoint, its result kept in the cache.
  bool try_grid_viewpoint(double alpha, double beta, double distance, const Eigen::VectorXd& seed, ThreadState& st,
                          Viewpoint& out);
  bool repair_from_survey(double alpha, double beta, double distance, const Eigen::VectorXd& seed, ThreadState& st,
                          Viewpoint& out, int& draws);

  Robot robot_;
  Scene scene_;
  PlanningSettings settings_;
  RobotCollision collision_;
  SelfCollisionMatrix self_collision_;
  std::unique_ptr<PathCollision> path_;
  MotionModel motion_;
  Eigen::Isometry3d base_inverse_;
  double cos_view_cone_;  // no feature outside this cone about the optical axis is in the image
  std::vector<std::unique_ptr<ThreadState>> states_;
  std::unique_ptr<Cache> cache_;
  bool profiling_ = false;
  // The survey repair's valid grid viewpoints: genes, distances and unit directions on the sphere.
  std::vector<std::array<double, 2>> repair_genes_;
  std::vector<double> repair_distances_;
  std::vector<Eigen::Vector3d> repair_directions_;
  std::optional<SphereSurvey> grid_survey_;  // the survey repair's grid, summarised
  // The repair_grid-step grid as survey_seeds reads it, per viewpoint: (alpha, beta, distance) and
  // the features it sees (-1: invalid); kept from the survey repair's decode (else empty: survey_seeds
  // decodes the grid itself).
  struct GridPoint {
    double alpha = 0, beta = 0, distance = 0;
    int seen = -1;
  };
  std::vector<GridPoint> seed_grid_;
  static std::vector<GridPoint> grid_points(const std::vector<Viewpoint>& grid);
};

}  // namespace sensorplan
