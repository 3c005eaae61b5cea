// Tests planning/src/ik.cc and the reachability/clipping part of planning/src/plan.cc.
#include "autodig/planning/ik.h"

#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "autodig/core/axes.h"
#include "autodig/planning/plan.h"

namespace autodig::planning {
namespace {

using core::DegToRad;

class IkTest : public ::testing::Test {
 protected:
  const core::Kinematics& kin = core::Kinematics::Default();
  IkConfig cfg;
  JointBounds bounds = BoundsFromKinematics(kin, cfg);
  IkSolver ik{kin, bounds, cfg};

  core::JointArray RandomQ(std::mt19937_64& rng) const {
    core::JointArray q;
    for (std::size_t i = 0; i < 4; ++i)
      q[i] = std::uniform_real_distribution<double>(bounds.lower[i], bounds.upper[i])(rng);
    return q;
  }
};

TEST_F(IkTest, BoundsIncludeTheSwingLimit) {
  EXPECT_NEAR(bounds.upper[core::kSwing], DegToRad(110), 1e-9);
  EXPECT_NEAR(bounds.lower[core::kSwing], -DegToRad(110), 1e-9);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_LT(bounds.lower[i], bounds.upper[i]);
}

// Random reachable configurations -> FK -> IK (cold, no seed) -> FK: within 1 mm and 1 deg.
TEST_F(IkTest, RoundTripFromRandomConfigurations) {
  std::mt19937_64 rng(42);
  const int n = 200;
  int ok = 0;
  double worst_pos = 0, worst_pitch = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) {
    const core::JointArray q = RandomQ(rng);
    const core::FkResult fk = kin.Fk(q);
    const IkResult r = ik.Solve(fk.tip, fk.pitch, std::nullopt, /*require_pitch=*/true);
    ASSERT_TRUE(bounds.Contains(r.q));
    const core::FkResult back = kin.Fk(r.q);
    const double dp = (back.tip - fk.tip).norm();
    const double da = std::abs(core::AngleDiff(back.pitch, fk.pitch));
    EXPECT_NEAR(dp, r.position_residual_m, 1e-9);
    worst_pos = std::max(worst_pos, dp);
    worst_pitch = std::max(worst_pitch, da);
    if (dp <= 1e-3 && da <= DegToRad(1.0) && r.reachable) ++ok;
  }
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::printf("IK round trip: %d/%d, worst %.2e m, %.3f deg, %.3f ms per solve\n", ok, n, worst_pos,
              core::RadToDeg(worst_pitch), ms / n);
  EXPECT_EQ(ok, n);
}

TEST_F(IkTest, WarmStartRoundTrip) {
  std::mt19937_64 rng(7);
  for (int k = 0; k < 50; ++k) {
    const core::JointArray q = RandomQ(rng);
    core::JointArray seed = q;
    for (double& v : seed) v += 0.05;
    const core::FkResult fk = kin.Fk(q);
    const IkResult r = ik.Solve(fk.tip, fk.pitch, bounds.Clamp(seed), true);
    EXPECT_TRUE(r.reachable) << r.reason;
    EXPECT_LE((kin.Tip(r.q) - fk.tip).norm(), 1e-3);
  }
}

TEST_F(IkTest, PositionOnlyLeavesPitchFree) {
  std::mt19937_64 rng(3);
  const core::FkResult fk = kin.Fk(RandomQ(rng));
  const IkResult r = ik.Solve(fk.tip);
  EXPECT_TRUE(r.reachable);
  EXPECT_LE(r.position_residual_m, 1e-3);
  EXPECT_EQ(r.pitch_residual_rad, 0.0);
}

TEST_F(IkTest, FarTargetIsUnreachableWithTheNearestPoint) {
  const Eigen::Vector3d far(3.0, 0.0, -0.2);
  const IkResult r = ik.Solve(far);
  EXPECT_FALSE(r.reachable);
  EXPECT_NE(r.reason.find("out of reach"), std::string::npos) << r.reason;
  EXPECT_NE(r.reason.find("nearest reachable point at distance"), std::string::npos);
  // The reported nearest point is itself reachable and no reachable sample is nearer.
  EXPECT_NEAR((r.tip - far).norm(), r.position_residual_m, 1e-12);
  EXPECT_TRUE(ik.Solve(r.tip).reachable);
  std::mt19937_64 rng(5);
  for (int k = 0; k < 2000; ++k)
    EXPECT_GE((kin.Tip(RandomQ(rng)) - far).norm(), r.position_residual_m - 1e-6);
}

TEST_F(IkTest, SwingLimitMakesTheBackUnreachable) {
  // Straight behind the machine, at a radius the arm reaches in front.
  const core::FkResult front = kin.Fk({0.5, 1.6, 3.0, 0.0});
  const Eigen::Vector3d ax = kin.swing_axis();
  const Eigen::Vector3d behind(2 * ax.x() - front.tip.x(), 0.0, front.tip.z());
  ASSERT_TRUE(ik.Solve(front.tip).reachable);
  const IkResult r = ik.Solve(behind);
  EXPECT_FALSE(r.reachable);
  EXPECT_NE(r.reason.find("swing"), std::string::npos) << r.reason;
}

TEST_F(IkTest, PreDigGoalIsClippedOrRejected) {
  PlannerConfig pc;
  // A goal a little beyond the reach straight ahead (filters off to isolate the clip).
  pc.pre_dig.apply_execution_filters = false;
  const IkResult out = ik.Solve({2.5, 0.0, -0.2});
  ASSERT_FALSE(out.reachable);
  const Eigen::Vector3d dir = (Eigen::Vector3d(2.5, 0.0, -0.2) - out.tip).normalized();
  const Eigen::Vector3d target = out.tip + 0.08 * dir - Eigen::Vector3d(0, 0, 0.6);
  GoalResult g = PreDigGoal(target, ik, pc);
  ASSERT_TRUE(g.ok) << g.reason;
  ASSERT_EQ(g.filters_applied.size(), 1u);
  EXPECT_NE(g.filters_applied[0].find("clipped to the nearest reachable point at distance 0.08"),
            std::string::npos)
      << g.filters_applied[0];
  EXPECT_NEAR((g.executed_target - g.offset_goal).norm(), 0.08, 2e-3);
  EXPECT_TRUE(g.ik.position_reachable);
  // Too far to clip: rejected, with the reason.
  g = PreDigGoal(out.tip + 0.5 * dir - Eigen::Vector3d(0, 0, 0.6), ik, pc);
  EXPECT_FALSE(g.ok);
  EXPECT_NE(g.reason.find("max_clip_distance_m"), std::string::npos) << g.reason;
  // Clipping off: rejected as well.
  pc.pre_dig.clip_to_reachable = false;
  g = PreDigGoal(target, ik, pc);
  EXPECT_FALSE(g.ok);
  EXPECT_NE(g.reason.find("clip_to_reachable is off"), std::string::npos) << g.reason;
}

TEST_F(IkTest, PlanFromCatalogTargetsAndJson) {
  const PlannerConfig pc;
  const core::JointArray q0{0.6, 1.5, 3.2, DegToRad(-80)};
  const Eigen::Vector3d start = kin.Tip(q0);
  for (double y : {0.55, 0.25, -0.05, -0.35, -0.60}) {
    const Eigen::Vector3d target(1.1, y, -0.75);
    const Plan p = PlanFromTarget(target, start, ik, pc, q0);
    ASSERT_TRUE(p.ok) << p.goal.reason;
    EXPECT_EQ(p.goal.raw_target, target);
    EXPECT_NEAR(p.goal.executed_target.z(), -0.2, 1e-9);  // -0.15 after +0.6, then Z <= -0.2
    EXPECT_EQ(p.goal.filters_applied.front(), "max_z");
    ASSERT_EQ(p.waypoints.points.size(), 3u);
    EXPECT_EQ(p.waypoints.points[2], p.goal.executed_target);
    EXPECT_TRUE(p.waypoint_reachable[2]);
    const std::string j = PlanToJson(p);
    for (const char* key : {"\"raw_target\"", "\"executed_target\"", "\"filters_applied\"",
                            "\"waypoints\"", "\"target_pitch_deg\": 70", "\"reachability\""})
      EXPECT_NE(j.find(key), std::string::npos) << key << "\n" << j;
    EXPECT_EQ(std::count(j.begin(), j.end(), '{'), std::count(j.begin(), j.end(), '}'));
    EXPECT_EQ(std::count(j.begin(), j.end(), '['), std::count(j.begin(), j.end(), ']'));
  }
}

TEST_F(IkTest, TransportToTheUnloadingLocation) {
  const PlannerConfig pc;
  const core::JointArray q0{0.7, 1.6, 3.2, DegToRad(10)};
  const Plan p = PlanTransport(kin.Tip(q0), ik, pc, q0);
  ASSERT_TRUE(p.ok) << p.goal.reason;
  // The unloading target of the paper's catalogs (MACHINE-FACTS) lies within reach: it is
  // executed as given, not clipped.
  const Eigen::Vector3d unload(-0.2, -0.9, 0.1);
  EXPECT_LT((p.goal.executed_target - unload).norm(), 1e-6);
  EXPECT_EQ(p.waypoints.mode, TaskMode::kTransport);
  EXPECT_GE(p.waypoints.points[1].z(), p.goal.executed_target.z() - 1e-9);
}

}  // namespace
}  // namespace autodig::planning
