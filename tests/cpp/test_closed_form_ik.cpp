// Closed-form IK (closed_form_ik.hpp, opw_ik.hpp, ur_ik.hpp): which family a chain gets, FK round
// trips on random configurations (every solution checked by the chain's own FK, the original among
// the enumerated branches), refusals of unreachable goals, and agreement with the numeric solver.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "kinematics_fixtures.hpp"
#include "sensorplan/closed_form_ik.hpp"
#include "sensorplan/ik.hpp"
#include "sensorplan/robot.hpp"

using namespace sensorplan;
using namespace kinematics_fixtures;

namespace {

const std::string kErd = std::string(SENSORPLAN_DATA_DIR) + "/../../../tests/data/example-robot-data/robots";

Robot real_ur5() { return Robot::from_urdf_file(kErd + "/ur_description/urdf/ur5_robot.urdf", "base_link", "tool0"); }
Robot panda() {
  return Robot::from_urdf_file(kErd + "/panda_description/urdf/panda.urdf", "panda_link0", "panda_hand_tcp");
}

// The PUMA 560 of python/sensorplan/data/robots/puma560.json as a DH table (limits in degrees there).
std::vector<DhRow> puma_rows() {
  const double d = M_PI / 180.0;
  std::vector<DhRow> rows(6);
  const double a[6] = {0, 0.4318, 0.0203, 0, 0, 0}, alpha[6] = {M_PI / 2, 0, -M_PI / 2, M_PI / 2, -M_PI / 2, 0};
  const double dd[6] = {0, 0, 0.15005, 0.4318, 0, 0};
  const double lo[6] = {-160, -45, -225, -110, -100, -266}, hi[6] = {160, 225, 45, 170, 100, 266};
  for (int i = 0; i < 6; ++i) rows[i] = {a[i], alpha[i], dd[i], 0.0, lo[i] * d, hi[i] * d, 2.0};
  return rows;
}

// UR5 DH (Universal Robots' published table), +-360 degrees.
std::vector<DhRow> ur5_rows() {
  std::vector<DhRow> rows(6);
  const double a[6] = {0, -0.425, -0.39225, 0, 0, 0}, alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, -M_PI / 2, 0};
  const double dd[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  for (int i = 0; i < 6; ++i) rows[i] = {a[i], alpha[i], dd[i], 0.0, -2 * M_PI, 2 * M_PI, 3.0};
  return rows;
}

Eigen::Isometry3d camera_tool(double off_axis) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() << 0.0, off_axis, 0.09;
  t.linear() = Eigen::AngleAxisd(0.7, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return t;
}

struct Case {
  std::string label;
  Robot robot;
  std::string family;
};

std::vector<Case> robots() {
  std::vector<Case> out;
  out.push_back({"puma560 urdf", bundled("puma560"), "opw"});
  out.push_back({"ur5 urdf", bundled("ur5"), "ur"});
  out.push_back({"real ur5", real_ur5(), "ur"});
  out.push_back({"puma dh on-axis", Robot::from_dh(puma_rows(), camera_tool(0.0)), "opw"});
  out.push_back({"puma dh off-axis", Robot::from_dh(puma_rows(), camera_tool(0.06)), "opw"});
  out.push_back({"ur5 dh", Robot::from_dh(ur5_rows(), camera_tool(0.0)), "ur"});
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() << 0.03, -0.05, 0.04;
  mount.linear() = Eigen::AngleAxisd(-0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();  // tilted camera
  out.push_back({"real ur5 tilted camera", real_ur5().with_camera_mount("tool0", mount), "ur"});
  return out;
}

double wrapped_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double s = 0.0;
  for (int i = 0; i < a.size(); ++i) s += std::pow(std::remainder(a[i] - b[i], 2.0 * M_PI), 2);
  return std::sqrt(s);
}

// A camera goal in and around the workspace: a position in the cube of half-side `half`, any direction.
Eigen::Isometry3d random_goal(std::mt19937_64& rng, double half) {
  std::uniform_real_distribution<double> u(-half, half);
  Eigen::Isometry3d goal = Eigen::Isometry3d::Identity();
  goal.translation() << u(rng), u(rng), u(rng);
  goal.linear() = Eigen::Quaterniond::UnitRandom().toRotationMatrix();
  return goal;
}

}  // namespace

TEST(ClosedFormIk, DetectedFromGeometry) {
  for (const Case& c : robots()) EXPECT_EQ(c.robot.ik_solver(), c.family) << c.label;
  EXPECT_EQ(panda().ik_solver(), "numeric");
  EXPECT_EQ(bundled("puma560").with_ik_solver("numeric").ik_solver(), "numeric");
  EXPECT_EQ(bundled("puma560").with_ik_solver("numeric").with_ik_solver("auto").ik_solver(), "opw");
  EXPECT_THROW((void)bundled("puma560").with_ik_solver("fast"), std::exception);
  // Perturbed chains: a wrist whose axes no longer meet, a shoulder whose axes are not perpendicular,
  // an elbow axis not parallel to the shoulder's.
  for (int which = 0; which < 3; ++which) {
    auto rows = puma_rows();
    if (which == 0) rows[4].d = 0.01;
    if (which == 1) rows[0].alpha += 0.01;
    if (which == 2) rows[1].alpha = 0.01;
    EXPECT_EQ(Robot::from_dh(rows).ik_solver(), "numeric") << which;
    auto ur = ur5_rows();
    if (which == 0) ur[4].a = 0.01;
    if (which == 1) ur[1].alpha = 0.02;
    if (which == 2) ur[0].a = 0.05;
    EXPECT_EQ(Robot::from_dh(ur).ik_solver(), "numeric") << which;
  }
  // Five joints: numeric.
  auto five = puma_rows();
  five.pop_back();
  EXPECT_EQ(Robot::from_dh(five).ik_solver(), "numeric");
}

TEST(ClosedFormIk, TipXAxisIsTheFkColumnBitForBit) {
  // The roll search starts from the seed's x axis, computed without the translations: it must be the
  // model FK's first column exactly (the same products in the same order), or the answers would move.
  for (const Case& c : robots()) {
    const ClosedFormIk* cf = c.robot.closed_form();
    ASSERT_NE(cf, nullptr) << c.label;
    std::mt19937_64 rng(9);
    for (int k = 0; k < 2000; ++k) {
      const Eigen::VectorXd q = random_configuration(c.robot, rng);
      Joints6 j;
      for (int i = 0; i < 6; ++i) j[i] = q[i];
      const Eigen::Vector3d x = cf->tip_x_axis(j), expected = cf->fk(j).linear().col(0);
      for (int i = 0; i < 3; ++i) ASSERT_EQ(x[i], expected[i]) << c.label << " configuration " << k << " entry " << i;
    }
  }
}

TEST(ClosedFormIk, OneSlotOfUrSolveIsTheFullSolvesBits) {
  // The roll search solves one branch at a time (ur_solve with one wanted slot computes one elbow's
  // theta2): each slot must be the full solve's, bit for bit, and UrStages' elbows asked for one by
  // one the same as both at once.
  const UrGeometry g{-0.425, -0.39225, 0.10915, 0.09465};
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> angle(-M_PI, M_PI);
  int compared = 0;
  for (int k = 0; k < 500; ++k) {
    Joints6 theta;
    for (double& t : theta) t = angle(rng);
    const Eigen::Isometry3d flange = ur_fk(g, theta);
    std::array<Joints6, 8> all, one, split;
    const unsigned mask = ur_solve(g, flange, theta, all);
    ASSERT_NE(mask, 0u) << k;
    for (int slot = 0; slot < 8; ++slot) {
      const unsigned found = ur_solve(g, flange, theta, one, 1u << slot);
      ASSERT_EQ((found >> slot) & 1u, (mask >> slot) & 1u) << k << " slot " << slot;
      if (!(mask & (1u << slot))) continue;
      for (int j = 0; j < 6; ++j) EXPECT_EQ(one[slot][j], all[slot][j]) << k << " slot " << slot << " joint " << j;
      ++compared;
    }
    UrStages stages(g, flange, theta, split);
    for (int s = 0; s < 2; ++s) {
      stages.shoulder(s);
      for (int w = 0; w < 2; ++w) {
        if (!stages.wrist(s, w)) continue;
        const int slot = 4 * s + 2 * w;
        EXPECT_EQ(stages.elbow(s, w, 2u), 2u << slot);
        EXPECT_EQ(stages.elbow(s, w, 1u), 3u << slot);
        EXPECT_EQ(stages.elbow(s, w), 3u << slot);
        for (int e = 0; e < 2; ++e) {
          for (int j = 0; j < 6; ++j) EXPECT_EQ(split[slot + e][j], all[slot + e][j]) << k << " slot " << slot + e;
        }
      }
    }
  }
  EXPECT_GT(compared, 2000);
}

TEST(ClosedFormIk, EveryBranchIsAnFkSolutionAndTheOriginalIsAmongThem) {
  for (const Case& c : robots()) {
    const ClosedFormIk* cf = c.robot.closed_form();
    ASSERT_NE(cf, nullptr) << c.label;
    std::mt19937_64 rng(5);
    int found_original = 0;
    const int n = 300;
    for (int k = 0; k < n; ++k) {
      const Eigen::VectorXd q0 = random_configuration(c.robot, rng);
      const Eigen::Isometry3d goal = c.robot.fk(q0);
      std::array<Joints6, 8> sol;
      const unsigned mask = cf->solve_pose(goal, Eigen::VectorXd::Zero(6), sol);
      bool original = false;
      for (int b = 0; b < 8; ++b) {
        if (!(mask & (1u << b))) continue;
        const Eigen::VectorXd q = Eigen::Map<const Eigen::VectorXd>(sol[b].data(), 6);
        const Eigen::Isometry3d reached = c.robot.fk(q);  // KDL, independent of the closed form
        const double dp = (reached.translation() - goal.translation()).norm();
        const double dr = Eigen::AngleAxisd(reached.linear().transpose() * goal.linear()).angle();
        EXPECT_LE(dp, 1e-9) << c.label << " branch " << b;
        EXPECT_LE(dr, 1e-9) << c.label << " branch " << b;
        original = original || wrapped_distance(q, q0) < 1e-7;
      }
      found_original += original;
    }
    EXPECT_EQ(found_original, n) << c.label;
  }
}

TEST(ClosedFormIk, SolvesEveryReachableCameraGoalNearestTheSeed) {
  for (const Case& c : robots()) {
    KinematicsSolver solver(c.robot);
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> roll(-M_PI, M_PI);
    const int n = 500;
    int solved = 0, closed = 0, back_home = 0;
    for (int k = 0; k < n; ++k) {
      const Eigen::VectorXd q0 = random_configuration(c.robot, rng);
      Eigen::Isometry3d goal = c.robot.fk(q0);
      goal.linear() = goal.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
      for (int warm = 0; warm < 2; ++warm) {
        const Eigen::VectorXd seed = warm ? q0 : random_configuration(c.robot, rng);
        const auto q = solver.ik(goal, seed);
        if (!q) continue;
        solved += warm;
        closed += warm && solver.last_closed_form();
        EXPECT_TRUE(c.robot.within_limits(*q)) << c.label;
        const Eigen::Isometry3d reached = c.robot.fk(*q);
        EXPECT_LE((reached.translation() - goal.translation()).norm(), 1e-9) << c.label;
        EXPECT_LE(axis_angle(reached.linear().col(2), goal.linear().col(2)), 1e-9) << c.label;
        // Seeded at the configuration that made the goal, the nearest solution is that configuration.
        if (warm) back_home += (*q - q0).norm() < 1e-5;
      }
    }
    EXPECT_EQ(solved, n) << c.label;
    EXPECT_EQ(closed, n) << c.label;
    EXPECT_EQ(back_home, n) << c.label;
  }
}

TEST(ClosedFormIk, ChoosesTheNearestBranchWithinTheLimits) {
  // Full poses: the answer is the nearest to the seed of every branch (independently FK-checked),
  // each wrapped by 2 pi into the limits in every way possible (brute force over +-2 turns).
  for (const Case& c : robots()) {
    KinematicsSolver solver(c.robot);
    const ClosedFormIk* cf = c.robot.closed_form();
    std::mt19937_64 rng(9);
    for (int k = 0; k < 200; ++k) {
      const Eigen::VectorXd q0 = random_configuration(c.robot, rng), seed = random_configuration(c.robot, rng);
      const Eigen::Isometry3d goal = c.robot.fk(q0);
      std::array<Joints6, 8> sol;
      const unsigned mask = cf->solve_pose(goal, seed, sol);
      double best = INFINITY;
      for (int b = 0; b < 8; ++b) {
        if (!(mask & (1u << b))) continue;
        double d2 = 0.0;
        for (int j = 0; j < 6; ++j) {
          double nearest = INFINITY;
          for (int t = -2; t <= 2; ++t) {
            const double v = sol[b][j] + 2.0 * M_PI * t;
            if (v >= c.robot.lower()[j] - 1e-12 && v <= c.robot.upper()[j] + 1e-12)
              nearest = std::min(nearest, std::abs(v - seed[j]));
          }
          d2 += nearest * nearest;
        }
        best = std::min(best, std::sqrt(d2));
      }
      const auto q = solver.ik(goal, seed, false);
      ASSERT_TRUE(q.has_value()) << c.label;
      EXPECT_NEAR((*q - seed).norm(), best, 1e-9) << c.label;
    }
  }
}

TEST(ClosedFormIk, RefusesUnreachableGoalsLikeTheNumericSolver) {
  for (const Case& c : robots()) {
    KinematicsSolver closed(c.robot);
    const Robot numeric_robot = c.robot.with_ik_solver("numeric");
    KinematicsSolver numeric(numeric_robot);
    std::mt19937_64 rng(13);
    int numeric_solved = 0, closed_solved = 0, missed = 0;
    for (int k = 0; k < 300; ++k) {
      const Eigen::Isometry3d goal = random_goal(rng, 1.2);
      const Eigen::VectorXd seed = random_configuration(c.robot, rng);
      const auto a = closed.ik(goal, seed);
      const auto b = numeric.ik(goal, seed);
      numeric_solved += b.has_value();
      closed_solved += a.has_value();
      missed += b.has_value() && !a.has_value();
      if (a) {
        const Eigen::Isometry3d reached = c.robot.fk(*a);
        EXPECT_LE((reached.translation() - goal.translation()).norm(), 1e-7) << c.label;
        EXPECT_LE(axis_angle(reached.linear().col(2), goal.linear().col(2)), 1e-7) << c.label;
        EXPECT_TRUE(c.robot.within_limits(*a)) << c.label;
      }
    }
    EXPECT_EQ(missed, 0) << c.label << ": numeric solved " << numeric_solved << ", closed form " << closed_solved;
    EXPECT_GT(numeric_solved, 10) << c.label;
  }
}

TEST(ClosedFormIk, RefusesGoalsReachableOnlyOutsideTheLimits) {
  // Joint 1 limited to a window that holds neither shoulder solution of the goal.
  auto rows = puma_rows();
  const Robot free_robot = Robot::from_dh(rows);
  std::mt19937_64 rng(3);
  int refused = 0;
  for (int k = 0; k < 100; ++k) {
    const Eigen::VectorXd q0 = random_configuration(free_robot, rng);
    const Eigen::Isometry3d goal = free_robot.fk(q0);
    std::array<Joints6, 8> sol;
    const unsigned mask = free_robot.closed_form()->solve_pose(goal, q0, sol);
    // A window of 0.4 rad for joint 1 clear of every branch's joint 1 (mod 2 pi).
    double lo = 0.0;
    for (; lo < 2.0 * M_PI; lo += 0.05) {
      bool clear = true;
      for (int b = 0; b < 8; ++b) {
        if (!(mask & (1u << b))) continue;
        const double t = std::remainder(sol[b][0] - (lo + 0.2), 2.0 * M_PI);
        clear = clear && std::abs(t) > 0.3;
      }
      if (clear) break;
    }
    auto limited = rows;
    limited[0].lower = std::remainder(lo, 2.0 * M_PI);
    limited[0].upper = limited[0].lower + 0.4;
    const Robot robot = Robot::from_dh(limited);
    KinematicsSolver solver(robot);
    Eigen::VectorXd seed = q0;
    seed[0] = limited[0].lower + 0.2;
    EXPECT_FALSE(solver.ik(goal, seed, false).has_value());
    refused += !solver.ik(goal, seed, false).has_value();
  }
  EXPECT_EQ(refused, 100);
}

TEST(ClosedFormIk, OffAxisRollIsTheBruteForceOptimumNearTheSeed) {
  // The roll search is local (Newton from the seed's roll along the promising branches): seeded
  // 0.05 rad from the configuration that made the goal, its answer must be the nearest solution over
  // every roll (a brute force: 720 rolls, every branch and wrapping by ClosedFormIk::solve, then a
  // golden-section refinement) for nearly every goal, and never nearer than that optimum.
  std::vector<Case> off_axis;
  for (Case& c : robots()) {
    if (!c.robot.closed_form()->roll_is_last_joint()) off_axis.push_back(c);
  }
  ASSERT_GE(off_axis.size(), 4u);
  for (const Case& c : off_axis) {
    KinematicsSolver solver(c.robot);
    const ClosedFormIk* cf = c.robot.closed_form();
    const ClosedFormIk::Limits limits{c.robot.lower(), c.robot.upper()};
    std::mt19937_64 rng(21);
    std::uniform_real_distribution<double> roll(-M_PI, M_PI);
    std::normal_distribution<double> jitter(0.0, 0.05);
    const int n = 60;
    int optimal = 0;
    for (int k = 0; k < n; ++k) {
      const Eigen::VectorXd q0 = random_configuration(c.robot, rng);
      Eigen::Isometry3d goal = c.robot.fk(q0);
      goal.linear() = goal.linear() * Eigen::AngleAxisd(roll(rng), Eigen::Vector3d::UnitZ());
      Eigen::VectorXd seed = q0;
      for (int j = 0; j < seed.size(); ++j) seed[j] += jitter(rng);
      seed = seed.cwiseMax(c.robot.lower()).cwiseMin(c.robot.upper());
      std::array<ClosedFormIk::Vector6, 8> candidates;
      bool exhaustive = true;
      const auto nearest_at = [&](double phi) {
        Eigen::Isometry3d g = goal;
        g.linear() = goal.linear() * Eigen::AngleAxisd(phi, Eigen::Vector3d::UnitZ());
        const int m = cf->solve(g, seed, limits, false, candidates, exhaustive);
        return m > 0 ? (candidates[0] - seed).norm() : INFINITY;
      };
      double brute = INFINITY, brute_phi = 0.0;
      for (int i = 0; i < 720; ++i) {
        const double phi = -M_PI + 2.0 * M_PI * i / 720, d = nearest_at(phi);
        if (d < brute) {
          brute = d;
          brute_phi = phi;
        }
      }
      double lo = brute_phi - 2.0 * M_PI / 720, hi = brute_phi + 2.0 * M_PI / 720;
      for (int it = 0; it < 60; ++it) {
        const double a = hi - 0.618033988749895 * (hi - lo), b = lo + 0.618033988749895 * (hi - lo);
        if (nearest_at(a) < nearest_at(b)) {
          hi = b;
        } else {
          lo = a;
        }
      }
      brute = std::min(brute, nearest_at(0.5 * (lo + hi)));
      const auto q = solver.ik(goal, seed);
      ASSERT_TRUE(q.has_value()) << c.label;
      const double d = (*q - seed).norm();
      EXPECT_GE(d, brute - 1e-7) << c.label << " goal " << k;
      optimal += d <= brute + 1e-6;
    }
    EXPECT_GE(optimal, n * 9 / 10) << c.label;
  }
}

TEST(ClosedFormIk, NearestOnlyIsTheFirstOfTheFullRanking) {
  // The branch and bound of solve(..., nearest_only) against the full enumeration and ranking: the
  // same first candidate, bit for bit, for full poses and rolls on joint 6's axis; seeds near the
  // goal's configuration and anywhere; wrists at the singularity (theta5 = 0) among them.
  int compared = 0;
  for (const Case& c : robots()) {
    const ClosedFormIk* cf = c.robot.closed_form();
    ASSERT_NE(cf, nullptr) << c.label;
    const ClosedFormIk::Limits limits{c.robot.lower(), c.robot.upper()};
    std::mt19937_64 rng(21);
    std::normal_distribution<double> jitter(0.0, 0.05);
    for (int k = 0; k < 300; ++k) {
      Eigen::VectorXd q0 = random_configuration(c.robot, rng);
      if (k % 10 == 0) q0[4] = 0.0;
      Eigen::VectorXd seed = random_configuration(c.robot, rng);
      if (k % 2 == 0) {
        for (int j = 0; j < 6; ++j) seed[j] = std::clamp(q0[j] + jitter(rng), c.robot.lower()[j], c.robot.upper()[j]);
      }
      const Eigen::Isometry3d goal = c.robot.fk(q0);
      for (const bool free_roll : {false, true}) {
        if (free_roll && !cf->roll_is_last_joint()) continue;  // off the axis: the roll search
        std::array<ClosedFormIk::Vector6, 8> all, nearest;
        bool exhaustive_all = true, exhaustive_nearest = true;
        const int n_all = cf->solve(goal, seed, limits, free_roll, all, exhaustive_all, false);
        const int n_nearest = cf->solve(goal, seed, limits, free_roll, nearest, exhaustive_nearest, true);
        ASSERT_EQ(n_nearest, n_all > 0 ? 1 : 0) << c.label << " goal " << k;
        EXPECT_EQ(exhaustive_nearest, exhaustive_all) << c.label << " goal " << k;
        if (n_all == 0) continue;
        for (int j = 0; j < 6; ++j) {
          EXPECT_EQ(nearest[0][j], all[0][j]) << c.label << " goal " << k << " joint " << j;
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 1500);
}

// A refusal reported as holding for every seed (the reach check or the roll certificates) must be
// one: the same goal refused by the closed form from many other seeds, and by the numeric solver
// (its own restarts) from some. The planner remembers such refusals by the goal alone.
TEST(ClosedFormIk, RefusalsForEverySeedHoldFromOtherSeeds) {
  for (const Case& c : robots()) {
    KinematicsSolver closed(c.robot), other(c.robot);
    const Robot numeric_robot = c.robot.with_ik_solver("numeric");
    KinematicsSolver numeric(numeric_robot);
    std::mt19937_64 rng(29);
    int proven = 0, certified = 0, solved = 0;
    for (int k = 0; k < 400; ++k) {
      const Eigen::Isometry3d goal = random_goal(rng, 0.9);
      const auto q = closed.ik(goal, random_configuration(c.robot, rng));
      solved += q.has_value();
      if (q) EXPECT_FALSE(closed.last_refused_for_every_seed()) << c.label;
      if (!closed.last_refused_for_every_seed()) continue;
      ++proven;
      if (closed.may_reach(goal)) {  // refused past the reach check: by a certificate
        ++certified;
        // Brute force over the roll: no full pose of the goal turned about its z axis is reachable.
        for (int r = 0; r < 720; ++r) {
          Eigen::Isometry3d rolled = goal;
          rolled.linear() = goal.linear() * Eigen::AngleAxisd(r * M_PI / 360.0, Eigen::Vector3d::UnitZ());
          EXPECT_FALSE(other.ik(rolled, random_configuration(c.robot, rng), false).has_value())
              << c.label << " goal " << k << " roll " << r;
        }
      }
      for (int s = 0; s < 24; ++s) {
        const Eigen::VectorXd seed = random_configuration(c.robot, rng);
        EXPECT_FALSE(other.ik(goal, seed).has_value()) << c.label << " goal " << k << " seed " << s;
        if (s < 3) EXPECT_FALSE(numeric.ik(goal, seed).has_value()) << c.label << " goal " << k << " seed " << s;
      }
    }
    EXPECT_GT(solved, 20) << c.label;
    EXPECT_GT(proven, 20) << c.label;
    if (c.family == "opw" && !c.robot.closed_form()->roll_is_last_joint())
      EXPECT_GT(certified, 5) << c.label << ": the certificates refused too few goals to test";
    std::printf("%s: %d solved, %d refused for every seed (%d by a certificate)\n", c.label.c_str(), solved, proven,
                certified);
  }
}
