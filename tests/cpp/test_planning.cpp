// PlanningProblem on the paper's scenario (python/sensorplan/data/scenarios/paper.toml, values copied
// by hand below): repair determinism, the write-back hook, thread independence, penalty handling and
// the sphere survey behind the planner's pre-flight check.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "sensorplan/errors.hpp"
#include "sensorplan/planning.hpp"

namespace sensorplan {
namespace {

const std::string kData = SENSORPLAN_DATA_DIR;

Eigen::Isometry3d object_pose() {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitZ()).toRotationMatrix();  // rpy (0, 0, pi)
  t.translation() = Eigen::Vector3d(0.6, 0.0, 0.35);
  return t;
}

struct Paper {
  Robot robot = Robot::from_urdf_file(kData + "/robots/puma560.urdf", "base_link", "camera_optical_frame");
  Scene scene = make_scene();
  PlanningSettings settings = make_settings();

  static Scene make_scene() {
    Box table;  // [environment] table: top at 0.35, centre (0.6, 0), 1.0 x 1.2, 0.05 thick
    table.center = Eigen::Vector3d(0.6, 0.0, 0.325);
    table.size = Eigen::Vector3d(1.0, 1.2, 0.05);
    VisibilityOptions vis;
    vis.max_incidence = 80.0;
    vis.image_margin = 10.0;
    return Scene(Mesh::load(kData + "/objects/bracket.obj").transformed(object_pose()),
                 Features::load_csv(kData + "/objects/bracket_features.csv").transformed(object_pose()),
                 Environment(std::nullopt, table, {}), vis);
  }
  PlanningSettings make_settings() const {
    PlanningSettings s;
    s.home.resize(6);
    s.home << 0.0, M_PI / 4, -M_PI, 0.0, M_PI / 4, 0.0;
    s.sphere_center = scene.object().bounds().center();
    return s;
  }
};

// The same settings with the caches off: a problem that recomputes everything, to compare with.
PlanningSettings without_caches(PlanningSettings s) {
  s.cache_entries = 0;
  return s;
}

RowMatrixXd random_plans(const PlanningProblem& p, int rows, unsigned seed) {
  std::mt19937_64 rng(seed);
  RowMatrixXd X(rows, p.n_var());
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < p.n_var(); ++j)
      X(i, j) = std::uniform_real_distribution<double>(p.lower()[j], p.upper()[j])(rng);
  return X;
}

// A viewpoint of the paper's sphere that is invalid from home (the first one on a 10-degree grid).
std::pair<double, double> invalid_viewpoint(PlanningProblem& p) {
  for (double b = 0; b <= 90; b += 10)
    for (double a = -180; a < 180; a += 10)
      if (p.decode_viewpoint(a, b, {}).repaired) return {a, b};
  ADD_FAILURE() << "every grid viewpoint is valid";
  return {0, 0};
}

TEST(Planning, RepairIsDeterministicAndGivesAValidViewpoint) {
  Paper paper;
  PlanningProblem cached(paper.robot, paper.scene, paper.settings);
  PlanningProblem uncached(paper.robot, paper.scene, without_caches(paper.settings));
  const auto [a, b] = invalid_viewpoint(cached);
  const Viewpoint r1 = cached.decode_viewpoint(a, b, {});
  const Viewpoint r2 = uncached.decode_viewpoint(a, b, {});
  ASSERT_TRUE(r1.valid && r1.repaired);
  EXPECT_TRUE(r1.alpha != a || r1.beta != b);
  EXPECT_EQ(r1.alpha, r2.alpha);
  EXPECT_EQ(r1.beta, r2.beta);
  EXPECT_EQ(r1.repair_draws, r2.repair_draws);
  EXPECT_EQ(r1.joints, r2.joints);
  // The repair, decoded as a gene from the same seed, is valid as it stands and gives the same robot.
  const Viewpoint direct = uncached.decode_viewpoint(r1.alpha, r1.beta, {});
  EXPECT_TRUE(direct.valid);
  EXPECT_FALSE(direct.repaired);
  EXPECT_EQ(direct.joints, r1.joints);
}

TEST(Planning, WriteBackMovesRepairedGenesAndKeepsTheObjectives) {
  Paper paper;
  PlanningProblem plain(paper.robot, paper.scene, paper.settings);
  PlanningSettings wb = paper.settings;
  wb.write_back = 1.0;
  PlanningProblem lamarck(paper.robot, paper.scene, wb);
  const RowMatrixXd X0 = random_plans(plain, 40, 7);
  RowMatrixXd X = X0;
  plain.repair(X, 2);
  EXPECT_EQ(X, X0) << "without write_back the genes stay";
  lamarck.repair(X, 2);
  int moved = 0;
  for (int r = 0; r < X.rows(); ++r) {
    const PlanEvaluation e = plain.evaluate_plan(X0.row(r).transpose());
    for (int i = 0; i < wb.cameras; ++i) {
      const Viewpoint& v = e.viewpoints[i];
      const bool gene_moved = X(r, 2 * i) != X0(r, 2 * i) || X(r, 2 * i + 1) != X0(r, 2 * i + 1);
      EXPECT_EQ(gene_moved, v.repaired) << "plan " << r << " viewpoint " << i;
      if (v.repaired) {
        EXPECT_EQ(X(r, 2 * i), v.alpha);
        EXPECT_EQ(X(r, 2 * i + 1), v.beta);
      }
      moved += gene_moved;
    }
  }
  EXPECT_GT(moved, 0);
  RowMatrixXd F0(X.rows(), 2), F1(X.rows(), 2);
  Eigen::VectorXd V0(X.rows()), V1(X.rows());
  plain.evaluate(X0, F0, V0, 1);
  PlanningProblem fresh(paper.robot, paper.scene, paper.settings);
  fresh.evaluate(X, F1, V1, 1);  // the repaired genes, evaluated afresh: the same plans
  EXPECT_EQ(F0, F1);
  EXPECT_EQ(V0, V1);
}

TEST(Planning, AWriteBackShareMovesThatShareOfTheRepairedPlansWhole) {
  Paper paper;
  PlanningSettings all = paper.settings;
  all.write_back = 1.0;
  PlanningSettings part = paper.settings;
  part.write_back = 0.3;
  PlanningProblem lamarck(paper.robot, paper.scene, all);
  PlanningProblem baldwin(paper.robot, paper.scene, part);
  const RowMatrixXd X0 = random_plans(lamarck, 400, 11);
  RowMatrixXd every = X0, share = X0, share_one_thread = X0;
  lamarck.repair(every, 2);
  baldwin.repair(share, 2);
  baldwin.repair(share_one_thread, 1);
  EXPECT_EQ(share, share_one_thread) << "the rows written back do not depend on the thread count";
  int repaired = 0, moved = 0;
  for (int r = 0; r < X0.rows(); ++r) {
    if (every.row(r) == X0.row(r)) {
      EXPECT_EQ(share.row(r), X0.row(r)) << "plan " << r << " has no repair to write back";
      continue;
    }
    ++repaired;
    // A plan is written back whole or not at all.
    if (share.row(r) == X0.row(r)) continue;
    EXPECT_EQ(share.row(r), every.row(r)) << "plan " << r;
    ++moved;
  }
  // Binomial(repaired, 0.3): within four standard deviations of its mean.
  ASSERT_GT(repaired, 100);
  const double mean = 0.3 * repaired, sd = std::sqrt(repaired * 0.3 * 0.7);
  EXPECT_NEAR(moved, mean, 4.0 * sd) << moved << " of " << repaired << " repaired plans written back";
}

TEST(Planning, EvaluationIsBitIdenticalForOneAndTwoThreads) {
  Paper paper;
  PlanningProblem one(paper.robot, paper.scene, paper.settings);
  PlanningProblem two(paper.robot, paper.scene, paper.settings);
  const RowMatrixXd X = random_plans(one, 64, 3);
  RowMatrixXd F1(64, 2), F2(64, 2);
  Eigen::VectorXd V1(64), V2(64);
  one.evaluate(X, F1, V1, 1);
  two.evaluate(X, F2, V2, 2);
  EXPECT_EQ(0, std::memcmp(F1.data(), F2.data(), sizeof(double) * 128));
  EXPECT_EQ(V1, V2);
  EXPECT_GT((V1.array() == 0).count(), 0) << "some random plans are feasible";
}

TEST(Planning, PenaltyGivesViolatingPlansThePenaltyAndNoViolation) {
  Paper paper;
  PlanningSettings s = paper.settings;
  s.handling = ConstraintHandling::Penalty;
  s.penalty = 2.0;
  PlanningProblem penalty(paper.robot, paper.scene, s);
  PlanningProblem dominance(paper.robot, paper.scene, paper.settings);
  const RowMatrixXd X = random_plans(penalty, 64, 5);
  RowMatrixXd Fp(64, 2), Fd(64, 2);
  Eigen::VectorXd Vp(64), Vd(64);
  penalty.evaluate(X, Fp, Vp, 1);
  dominance.evaluate(X, Fd, Vd, 1);
  EXPECT_TRUE((Vp.array() == 0).all());
  int violating = 0;
  for (int i = 0; i < 64; ++i) {
    if (Vd[i] > 0) {
      ++violating;
      EXPECT_EQ(Fp(i, 0), 2.0);
      EXPECT_EQ(Fp(i, 1), 2.0);
    } else {
      EXPECT_EQ(Fp.row(i), Fd.row(i));
    }
  }
  EXPECT_GT(violating, 0);
}

TEST(Planning, SurveyFindsThePaperSphereUsableAndAFarSphereUnreachable) {
  Paper paper;
  PlanningProblem p(paper.robot, paper.scene, paper.settings);
  const SphereSurvey s = p.survey(5.0, 2);
  EXPECT_EQ(s.viewpoints, 72 * 19);  // azimuth periodic: -180..175; elevation 0..90
  EXPECT_GT(s.valid, 0);
  ASSERT_EQ(s.seen_from.size(), paper.scene.features().size());
  for (int c : s.seen_from) EXPECT_GT(c, 0);
  PlanningSettings far = paper.settings;
  far.sphere_radius = 3.0;  // beyond the PUMA 560's reach (~0.9 m)
  PlanningProblem unreachable(paper.robot, paper.scene, far);
  EXPECT_EQ(unreachable.survey(5.0, 2).valid, 0);
  EXPECT_THROW(p.survey(0.0, 1), InvalidArgument);
}

// The survey repair against brute force: its grid is exactly the 5-degree grid viewpoints valid from
// home (each decoded on its own with no repair), and an invalid viewpoint repaired from home lands on
// a viewpoint valid on its own, no farther from it on the sphere than the nearest valid grid
// viewpoint (the bisection toward it only comes closer), the same with and without the cache.
TEST(Planning, SurveyRepairLandsNoFartherThanTheNearestValidGridViewpoint) {
  Paper paper;
  PlanningSettings probe_settings = paper.settings;
  probe_settings.repair_tries = 0;  // decode only: valid or lost
  PlanningProblem probe(paper.robot, paper.scene, probe_settings);
  PlanningSettings survey_settings = paper.settings;
  survey_settings.repair = RepairScheme::Survey;
  PlanningProblem survey(paper.robot, paper.scene, survey_settings);
  survey_settings.cache_entries = 0;
  PlanningProblem uncached(paper.robot, paper.scene, survey_settings);

  std::vector<std::array<double, 2>> valid;
  for (double b = 0; b <= 90 + 1e-9; b += 5)
    for (double a = -180; a < 180; a += 5)
      if (probe.decode_viewpoint(a, b, {}).valid) valid.push_back({a, b});
  ASSERT_GT(valid.size(), 10u);
  ASSERT_EQ(survey.repair_viewpoints(), valid);

  auto angle = [](double a1, double b1, double a2, double b2) {
    const auto unit = [](double a, double b) {
      a *= M_PI / 180;
      b *= M_PI / 180;
      return Eigen::Vector3d(std::cos(b) * std::cos(a), std::cos(b) * std::sin(a), std::sin(b));
    };
    return std::acos(std::clamp(unit(a1, b1).dot(unit(a2, b2)), -1.0, 1.0));
  };
  std::mt19937_64 rng(3);
  int tested = 0;
  while (tested < 40) {
    const double a = std::uniform_real_distribution<double>(-180, 180)(rng);
    const double b = std::uniform_real_distribution<double>(0, 90)(rng);
    if (probe.decode_viewpoint(a, b, {}).valid) continue;
    ++tested;
    const Viewpoint r = survey.decode_viewpoint(a, b, {});
    ASSERT_TRUE(r.valid && r.repaired) << a << ", " << b;
    EXPECT_TRUE(probe.decode_viewpoint(r.alpha, r.beta, {}).valid) << r.alpha << ", " << r.beta;
    double nearest = M_PI;
    for (const auto& g : valid) nearest = std::min(nearest, angle(a, b, g[0], g[1]));
    EXPECT_LE(angle(a, b, r.alpha, r.beta), nearest + 1e-12) << a << ", " << b;
    const Viewpoint again = uncached.decode_viewpoint(a, b, {});
    EXPECT_EQ(again.alpha, r.alpha);
    EXPECT_EQ(again.beta, r.beta);
    EXPECT_EQ(again.joints, r.joints);
  }
}

// Repairs of nearby invalid viewpoints from one IK seed try the same nearest grid viewpoints; the
// problem keeps those tries (cache) and must give, try for try, what an uncached problem computes:
// the same repaired genes, configuration, camera pose, sight and draws.
TEST(Planning, RepairsSharingGridTriesGiveWhatRecomputingGives) {
  Paper paper;
  PlanningProblem cached(paper.robot, paper.scene, paper.settings);
  PlanningProblem uncached(paper.robot, paper.scene, without_caches(paper.settings));
  const auto [a0, b0] = invalid_viewpoint(cached);
  // Seeds: home, and the configurations of two valid viewpoints (a plan's earlier views).
  std::vector<Eigen::VectorXd> seeds = {paper.settings.home};
  for (const auto& g : {cached.repair_viewpoints().front(), cached.repair_viewpoints().back()})
    seeds.push_back(cached.decode_viewpoint(g[0], g[1], {}).joints);
  // Seeds drawn across the joint limits, from which some grid viewpoints fail: the cached refusals
  // are exercised too (their own generator, so the draws below stay the same).
  std::mt19937_64 seed_rng(12);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (int k = 0; k < 3; ++k) {
    const Eigen::VectorXd &lo = paper.robot.lower(), &hi = paper.robot.upper();
    Eigen::VectorXd q(lo.size());
    for (Eigen::Index j = 0; j < q.size(); ++j) q[j] = lo[j] + unit(seed_rng) * (hi[j] - lo[j]);
    seeds.push_back(q);
  }
  std::mt19937_64 rng(11);
  int repaired = 0;
  for (int k = 0; k < 60; ++k) {
    const Eigen::VectorXd& seed = seeds[static_cast<std::size_t>(k) % seeds.size()];
    const double a = a0 + std::uniform_real_distribution<double>(-3, 3)(rng);
    const double b = std::clamp(b0 + std::uniform_real_distribution<double>(-3, 3)(rng), 0.0, 90.0);
    const Viewpoint r = cached.decode_viewpoint(a, b, seed);
    const Viewpoint again = uncached.decode_viewpoint(a, b, seed);
    repaired += r.repaired;
    ASSERT_EQ(r.valid, again.valid) << a << ", " << b;
    EXPECT_EQ(r.repaired, again.repaired);
    EXPECT_EQ(r.repair_draws, again.repair_draws);
    EXPECT_EQ(r.alpha, again.alpha);
    EXPECT_EQ(r.beta, again.beta);
    EXPECT_EQ(r.joints, again.joints);
    EXPECT_EQ(r.camera_pose.matrix(), again.camera_pose.matrix());
    EXPECT_EQ(r.visible, again.visible);
    EXPECT_EQ(r.incidence, again.incidence);
  }
  EXPECT_GT(repaired, 20) << "most of the viewpoints near an invalid one are repaired";
  // Whole plans too, with relatives sharing their first views (the seeds of the later ones).
  RowMatrixXd X = random_plans(cached, 24, 5);
  for (int i = 12; i < 24; ++i) {
    X.row(i) = X.row(i - 12);
    X(i, X.cols() - 2) = std::fmod(X(i, X.cols() - 2) + 7.0 + 180.0, 360.0) - 180.0;
  }
  for (int i = 0; i < X.rows(); ++i) {
    const PlanEvaluation e1 = cached.evaluate_plan(X.row(i).transpose());
    const PlanEvaluation e2 = uncached.evaluate_plan(X.row(i).transpose());
    EXPECT_EQ(e1.violation, e2.violation);
    EXPECT_EQ(e1.f1, e2.f1);
    EXPECT_EQ(e1.f2, e2.f2);
    ASSERT_EQ(e1.viewpoints.size(), e2.viewpoints.size());
    for (std::size_t v = 0; v < e1.viewpoints.size(); ++v) {
      EXPECT_EQ(e1.viewpoints[v].alpha, e2.viewpoints[v].alpha);
      EXPECT_EQ(e1.viewpoints[v].beta, e2.viewpoints[v].beta);
      EXPECT_EQ(e1.viewpoints[v].joints, e2.viewpoints[v].joints);
    }
  }
}

// min_coverage and the coverage objective, against an independent count from each plan's view counts:
// covered features, the violation (the missing views of the required features nearest to being
// covered), f1 (the worst metric over the covered features, from the plan's own covariances) and f3.
TEST(Planning, SurveySeedLadderFallsGeometricallyToAFewCoincidenceRadii) {
  // Analytic: 1 at the first seed, a cluster kSeedLadderFloor * 1e-6 m across at the last (4e-6 m at
  // 0.45 m is 5.09e-4 degrees, 1.02e-4 of a 5-degree step), a constant ratio between.
  const double last = 4e-6 / 0.45 * 180.0 / M_PI / 5.0;
  EXPECT_EQ(seed_ladder_shrink(0, 20, 5.0, 0.45), 1.0);
  EXPECT_NEAR(seed_ladder_shrink(19, 20, 5.0, 0.45), last, 1e-15);
  for (int r = 1; r < 20; ++r)
    EXPECT_NEAR(seed_ladder_shrink(r, 20, 5.0, 0.45) / seed_ladder_shrink(r - 1, 20, 5.0, 0.45),
                std::pow(last, 1.0 / 19.0), 1e-12);
  EXPECT_EQ(seed_ladder_shrink(0, 1, 5.0, 0.45), 1.0);   // one seed: the grid step
  EXPECT_EQ(seed_ladder_shrink(1, 2, 5.0, 1e-12), 1.0);  // a floor above the step: no ladder
}

TEST(Planning, LadderSeedsAreTheFlatSeedsDrawnTowardTheirGridViewpoint) {
  // The same draws either way: camera i of ladder seed r is c + shrink_r (flat - c) for the grid
  // viewpoint c of flat seed r (the 5-degree grid point nearest the ladder's cameras).
  Paper paper;
  PlanningProblem p(paper.robot, paper.scene, paper.settings);
  const int count = 20;
  const RowMatrixXd flat = p.survey_seeds(count, 3, false), ladder = p.survey_seeds(count, 3, true);
  EXPECT_EQ(flat.row(0), ladder.row(0));
  int compared = 0;
  for (int r = 1; r < count; ++r) {
    const double shrink = seed_ladder_shrink(r, count, 5.0, paper.settings.sphere_radius);
    const double ca = 5.0 * std::round(ladder(r, 0) / 5.0), cb = 5.0 * std::round(ladder(r, 1) / 5.0);
    for (int i = 0; i < paper.settings.cameras; ++i) {
      const double fa = flat(r, 2 * i), fb = flat(r, 2 * i + 1);
      const double da = std::remainder(fa - ca, 360.0);
      EXPECT_NEAR(std::remainder(ladder(r, 2 * i) - (ca + shrink * da), 360.0), 0.0, 1e-9) << r << " " << i;
      if (fb == 0.0 || fb == 90.0) continue;  // clamped to the elevation bounds
      EXPECT_NEAR(ladder(r, 2 * i + 1), cb + shrink * (fb - cb), 1e-9) << r << " " << i;
      ++compared;
    }
  }
  EXPECT_GT(compared, 40);
}

TEST(Planning, CoverageCountsTheFeaturesSeenByMinViewsAndScoresOnlyThose) {
  Paper paper;
  PlanningSettings s = paper.settings;
  s.cameras = 3;
  s.min_views = 2;
  s.min_coverage = 0.6;
  s.coverage_objective = true;
  PlanningProblem p(paper.robot, paper.scene, s);
  ASSERT_EQ(p.n_obj(), 3);
  const int m = paper.scene.features().size();
  const int required = static_cast<int>(std::ceil(0.6 * m));
  EXPECT_EQ(p.required_covered(m), required);
  const RowMatrixXd X = random_plans(p, 80, 11);
  RowMatrixXd F(80, 3);
  Eigen::VectorXd V(80);
  p.evaluate(X, F, V, 2);
  int feasible = 0, partial = 0;
  for (int r = 0; r < 80; ++r) {
    const PlanEvaluation e = p.evaluate_plan(X.row(r).transpose());
    std::vector<int> short_by;
    int covered = 0;
    for (int c : e.view_counts) {
      short_by.push_back(std::max(0, 2 - c));
      covered += c >= 2;
    }
    std::sort(short_by.begin(), short_by.end());
    double missing = 0;
    for (int j = 0; j < required; ++j) missing += short_by[j];
    EXPECT_EQ(e.covered, covered);
    EXPECT_DOUBLE_EQ(e.coverage, static_cast<double>(covered) / m);
    EXPECT_DOUBLE_EQ(e.violation, missing + e.lost + e.colliding_legs) << r;
    // (the batch evaluation stops before the path check once a plan violates data sufficiency)
    EXPECT_EQ(V[r], missing + e.lost > 0 ? missing + e.lost : e.colliding_legs) << r;
    if (!e.feasible) {
      EXPECT_EQ(F(r, 2), 1.0);
      continue;
    }
    ++feasible;
    partial += covered < m;
    EXPECT_GE(covered, required);
    double f1 = 0;
    for (int j = 0; j < m; ++j)
      if (e.view_counts[j] >= 2) f1 = std::max(f1, e.covariances[j].diagonal().maxCoeff());
    EXPECT_EQ(F(r, 0), f1);
    EXPECT_EQ(F(r, 0), e.f1);
    EXPECT_EQ(F(r, 1), e.f2);
    EXPECT_EQ(F(r, 2), static_cast<double>(m - covered) / m);
  }
  EXPECT_GT(feasible, 0);
  EXPECT_GT(partial, 0) << "some feasible plans cover only part of the features";
}

TEST(Planning, FullCoverageIsThePapersDataSufficiency) {
  // min_coverage = 1 gives exactly the paper's violation and objectives (two of them).
  Paper paper;
  PlanningSettings s = paper.settings;
  s.min_coverage = 1.0;
  PlanningProblem p(paper.robot, paper.scene, s);
  EXPECT_EQ(p.n_obj(), 2);
  const RowMatrixXd X = random_plans(p, 48, 13);
  RowMatrixXd F(48, 2);
  Eigen::VectorXd V(48);
  p.evaluate(X, F, V, 1);
  for (int r = 0; r < 48; ++r) {
    const PlanEvaluation e = p.evaluate_plan(X.row(r).transpose());
    double missing = 0;
    for (int c : e.view_counts) missing += std::max(0, 2 - c);
    EXPECT_EQ(V[r], missing + e.lost > 0 ? missing + e.lost : e.colliding_legs);
    EXPECT_EQ(e.feasible, e.covered == paper.scene.features().size() && e.lost == 0 && e.colliding_legs == 0);
  }
  s.min_coverage = 1.5;
  EXPECT_THROW(PlanningProblem(paper.robot, paper.scene, s), InvalidArgument);
}

// Data sufficiency counts a feature once per camera position: against a count straight from the
// viewpoints, on random plans and on plans whose later cameras copy an earlier camera's genes (the
// same position, so the camera before it at that position decides), on the path with and without
// such cameras.
TEST(Planning, ViewCountsCountEachPositionOnceAgainstADirectCount) {
  Paper paper;
  PlanningSettings s = paper.settings;
  s.cameras = 5;
  PlanningProblem p(paper.robot, paper.scene, s);
  RowMatrixXd X = random_plans(p, 40, 29);
  for (int r = 20; r < 40; ++r) {
    X(r, 4) = X(r, 0), X(r, 5) = X(r, 1);             // camera 2 at camera 0's genes
    if (r % 2) X(r, 8) = X(r, 2), X(r, 9) = X(r, 3);  // and camera 4 at camera 1's
  }
  const int m = paper.scene.features().size();
  int coincident = 0;
  for (int r = 0; r < X.rows(); ++r) {
    const PlanEvaluation e = p.evaluate_plan(X.row(r).transpose());
    ASSERT_EQ(static_cast<int>(e.view_counts.size()), m);
    for (int i = 0; i < s.cameras; ++i)
      for (int k = 0; k < i; ++k)
        coincident += e.viewpoints[i].valid && e.viewpoints[k].valid &&
                      (e.viewpoints[i].camera_pose.translation() - e.viewpoints[k].camera_pose.translation()).norm() <=
                          kCoincidentCameras;
    for (int j = 0; j < m; ++j) {
      int count = 0;
      for (int i = 0; i < s.cameras; ++i) {
        const Viewpoint& v = e.viewpoints[i];
        if (!v.valid || !v.visible[j]) continue;
        bool earlier = false;  // a camera before i at its position that sees j
        for (int k = 0; k < i; ++k) {
          const Viewpoint& w = e.viewpoints[k];
          const double apart = (w.camera_pose.translation() - v.camera_pose.translation()).norm();
          if (w.valid && w.visible[j] && apart <= kCoincidentCameras) earlier = true;
        }
        count += !earlier;
      }
      EXPECT_EQ(e.view_counts[j], count) << "plan " << r << ", feature " << j;
    }
  }
  EXPECT_GT(coincident, 0);  // the copies did stand some cameras at one position
}

TEST(Planning, RepairSchemeNamesParseAndABadOneIsRefused) {
  EXPECT_EQ(parse_repair_scheme("paper"), RepairScheme::Paper);
  EXPECT_EQ(parse_repair_scheme("survey"), RepairScheme::Survey);
  EXPECT_EQ(repair_scheme_name(RepairScheme::Survey), "survey");
  EXPECT_THROW(parse_repair_scheme("magic"), InvalidArgument);
}

// ---------------------------------------------------------------------------------------------------
// Free camera distance: [radius_min, radius_max], a third gene per camera.

PlanningSettings free_distance(PlanningSettings s, double lo = 0.35, double hi = 0.6) {
  s.radius_min = lo;
  s.radius_max = hi;
  return s;
}

TEST(PlanningFreeDistance, GenesAreAlphaBetaDistanceAndTheCameraStandsAtItsDistanceLookingAtTheCentre) {
  Paper paper;
  PlanningProblem p(paper.robot, paper.scene, free_distance(paper.settings));
  ASSERT_EQ(p.n_var(), 3 * paper.settings.cameras);
  for (int i = 0; i < paper.settings.cameras; ++i) {
    EXPECT_EQ(p.lower()[3 * i + 2], 0.35);
    EXPECT_EQ(p.upper()[3 * i + 2], 0.6);
    EXPECT_FALSE(p.periodic()[3 * i + 2]);
    EXPECT_TRUE(p.periodic()[3 * i]);
  }
  const Eigen::Vector3d c = paper.settings.sphere_center;
  const RowMatrixXd X = random_plans(p, 24, 17);
  int checked = 0;
  for (int r = 0; r < X.rows(); ++r) {
    const PlanEvaluation e = p.evaluate_plan(X.row(r).transpose());
    for (int i = 0; i < paper.settings.cameras; ++i) {
      const Viewpoint& v = e.viewpoints[i];
      if (!v.valid) continue;
      ++checked;
      EXPECT_GE(v.distance, 0.35);
      EXPECT_LE(v.distance, 0.6);
      if (!v.repaired) {
        EXPECT_EQ(v.distance, X(r, 3 * i + 2));
      }
      // Independently: the position (cos b cos a, cos b sin a, sin b) r from the centre, the optical
      // axis (z) toward the centre, as the robot holds the camera (FK of the returned joints).
      const double a = v.alpha * M_PI / 180, b = v.beta * M_PI / 180;
      const Eigen::Vector3d eye =
          c + v.distance * Eigen::Vector3d(std::cos(b) * std::cos(a), std::cos(b) * std::sin(a), std::sin(b));
      const Eigen::Isometry3d held = paper.settings.base_pose * paper.robot.fk(v.joints);
      EXPECT_LT((held.translation() - eye).norm(), 1e-6);
      EXPECT_LT((held.linear().col(2) - (c - eye).normalized()).norm(), 1e-6);
      EXPECT_LT((v.camera_pose.translation() - eye).norm(), 1e-6);
    }
  }
  EXPECT_GT(checked, 40);
}

TEST(PlanningFreeDistance, SurveyIsOneFixedSphereSurveyPerDistanceLevel) {
  // Brute force: the grid over the distance is the fixed-sphere grid at each of the levels.
  Paper paper;
  PlanningSettings s = free_distance(paper.settings, 0.3, 0.7);
  s.radius_levels = 3;
  s.repair = RepairScheme::Paper;
  PlanningProblem p(paper.robot, paper.scene, s);
  const SphereSurvey free = p.survey(10.0, 2);
  ASSERT_EQ(free.distances, (std::vector<double>{0.3, 0.5, 0.7}));
  int valid = 0, viewpoints = 0;
  std::vector<int> seen(paper.scene.features().size(), 0);
  for (double r : {0.3, 0.5, 0.7}) {
    PlanningSettings fixed = paper.settings;
    fixed.sphere_radius = r;
    fixed.repair = RepairScheme::Paper;
    PlanningProblem q(paper.robot, paper.scene, fixed);
    const SphereSurvey one = q.survey(10.0, 1);
    valid += one.valid;
    viewpoints += one.viewpoints;
    for (std::size_t j = 0; j < seen.size(); ++j) seen[j] += one.seen_from[j];
  }
  EXPECT_EQ(free.viewpoints, 36 * 10 * 3);
  EXPECT_EQ(free.viewpoints, viewpoints);
  EXPECT_EQ(free.valid, valid);
  EXPECT_EQ(free.seen_from, seen);
}

TEST(PlanningFreeDistance, RepairsAreDeterministicWithinTheRangeAndValidOnTheirOwn) {
  Paper paper;
  for (RepairScheme scheme : {RepairScheme::Paper, RepairScheme::Survey}) {
    PlanningSettings s = free_distance(paper.settings);
    s.repair = scheme;
    PlanningProblem cached(paper.robot, paper.scene, s);
    s.cache_entries = 0;
    PlanningProblem uncached(paper.robot, paper.scene, s);
    PlanningSettings probe_settings = s;
    probe_settings.repair_tries = 0;
    PlanningProblem probe(paper.robot, paper.scene, probe_settings);
    std::mt19937_64 rng(11);
    int repaired = 0, moved_distance = 0;
    for (int t = 0; t < 200 && repaired < 25; ++t) {
      const double a = std::uniform_real_distribution<double>(-180, 180)(rng);
      const double b = std::uniform_real_distribution<double>(0, 90)(rng);
      const double r = std::uniform_real_distribution<double>(0.35, 0.6)(rng);
      const Viewpoint v = cached.decode_viewpoint(a, b, {}, r);
      if (!v.repaired) continue;
      ++repaired;
      ASSERT_TRUE(v.valid);
      EXPECT_GE(v.distance, 0.35);
      EXPECT_LE(v.distance, 0.6);
      moved_distance += v.distance != r;
      const Viewpoint again = uncached.decode_viewpoint(a, b, {}, r);
      EXPECT_EQ(again.alpha, v.alpha);
      EXPECT_EQ(again.beta, v.beta);
      EXPECT_EQ(again.distance, v.distance);
      EXPECT_EQ(again.joints, v.joints);
      EXPECT_TRUE(probe.decode_viewpoint(v.alpha, v.beta, {}, v.distance).valid);
    }
    EXPECT_GE(repaired, 10) << repair_scheme_name(scheme);
    EXPECT_GT(moved_distance, 0) << "the repair moves the distance too (" << repair_scheme_name(scheme) << ")";
  }
}

TEST(PlanningFreeDistance, EvaluationIsBitIdenticalForOneAndTwoThreadsAndWriteBackMovesTheDistance) {
  Paper paper;
  PlanningSettings s = free_distance(paper.settings);
  PlanningProblem one(paper.robot, paper.scene, s);
  PlanningProblem two(paper.robot, paper.scene, s);
  // Random plans (most repaired, few feasible) and survey seeds (most feasible).
  RowMatrixXd X(64, one.n_var());
  X << random_plans(one, 32, 23), one.survey_seeds(32, 4);
  RowMatrixXd F1(64, 2), F2(64, 2);
  Eigen::VectorXd V1(64), V2(64);
  one.evaluate(X, F1, V1, 1);
  two.evaluate(X, F2, V2, 2);
  EXPECT_EQ(0, std::memcmp(F1.data(), F2.data(), sizeof(double) * 128));
  EXPECT_EQ(V1, V2);
  EXPECT_GT((V1.array() == 0).count(), 0) << "some plans are feasible";

  s.write_back = 1.0;
  PlanningProblem lamarck(paper.robot, paper.scene, s);
  RowMatrixXd W = X;
  lamarck.repair(W, 2);
  int moved = 0;
  for (int r = 0; r < X.rows(); ++r) {
    const PlanEvaluation e = one.evaluate_plan(X.row(r).transpose());
    for (int i = 0; i < s.cameras; ++i) {
      const Viewpoint& v = e.viewpoints[i];
      if (!v.repaired) continue;
      EXPECT_EQ(W(r, 3 * i + 2), v.distance);
      moved += W(r, 3 * i + 2) != X(r, 3 * i + 2);
    }
  }
  EXPECT_GT(moved, 0);
  RowMatrixXd F3(64, 2);
  Eigen::VectorXd V3(64);
  PlanningProblem fresh(paper.robot, paper.scene, free_distance(paper.settings));
  fresh.evaluate(W, F3, V3, 1);  // the written-back genes evaluate to the same plans
  EXPECT_EQ(F1, F3);
  EXPECT_EQ(V1, V3);
}

TEST(PlanningFreeDistance, SurveySeedsLieInTheRangeAndMostAreFeasible) {
  Paper paper;
  PlanningProblem p(paper.robot, paper.scene, free_distance(paper.settings));
  const RowMatrixXd X = p.survey_seeds(20, 5);
  ASSERT_EQ(X.cols(), 3 * paper.settings.cameras);
  EXPECT_EQ(X, p.survey_seeds(20, 5));
  int feasible = 0;
  for (int r = 0; r < X.rows(); ++r) {
    for (int i = 0; i < paper.settings.cameras; ++i) {
      EXPECT_GE(X(r, 3 * i + 2), 0.35);
      EXPECT_LE(X(r, 3 * i + 2), 0.6);
    }
    feasible += p.evaluate_plan(X.row(r).transpose()).feasible;
  }
  EXPECT_GT(feasible, 10);
}

TEST(PlanningFreeDistance, BadRangesAreRefused) {
  Paper paper;
  for (auto [lo, hi] : std::vector<std::pair<double, double>>{
           {0.0, 0.5}, {-0.1, 0.5}, {0.5, 0.5}, {0.6, 0.5}, {0.3, std::nan("")}, {0.3, HUGE_VAL}}) {
    EXPECT_THROW(PlanningProblem(paper.robot, paper.scene, free_distance(paper.settings, lo, hi)), InvalidArgument)
        << lo << ", " << hi;
  }
  PlanningSettings s = free_distance(paper.settings);
  s.radius_levels = 1;
  EXPECT_THROW(PlanningProblem(paper.robot, paper.scene, s), InvalidArgument);
  PlanningProblem p(paper.robot, paper.scene, free_distance(paper.settings));
  EXPECT_THROW(p.decode_viewpoint(0, 45, {}), InvalidArgument);       // the distance must be given
  EXPECT_THROW(p.decode_viewpoint(0, 45, {}, 0.7), InvalidArgument);  // outside the range
  Eigen::VectorXd x = p.lower();
  x[5] = 0.3;  // camera 1's distance below the range
  EXPECT_THROW(p.evaluate_plan(x), InvalidArgument);
}

}  // namespace
}  // namespace sensorplan
