// The tracker_obs.v2 contract index by index, from a known state (MACHINE-FACTS "The tracker's
// 38-D observation"): every value, its normalizer and its clamp.
#include <gtest/gtest.h>

#include <cmath>

#include "autodig/policy/tracker.h"

namespace autodig::policy {
namespace {

constexpr double kPi = 3.141592653589793;

class TrackerObsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    task.points = {{0.9, 0.0, -0.3}, {1.0, 0.2, -0.2}, {1.1, 0.3, -0.1}};
    task.mode = TaskMode::kTransport;
    task.target_pitch_rad = kPi;  // 180 deg
    task.intermediate_tol_m = 0.05;
    task.endpoint_tol_m = 0.05;
    s.cyl_pos_m = {0.100, 0.135, 0.175};        // n: 0.5, 0, below -1 (clamped)
    s.cyl_vel_mps = {0.00925, -0.0222, 1.0};    // lengthening boom, shortening stick
    s.swing_rad = 0.3;
    s.swing_rate_radps = -0.17;
    s.tip_pos_m = {0.9, 0.0, -0.3};
    s.tip_vel_mps = {0.03, -0.06, 0.09};
    s.bucket_pitch_rad = 2.0;
    s.bucket_pitch_rate_radps = -7.0;  // beyond 180 deg/s: clamped
    progress.Reset(task, s.tip_pos_m);
    // Move the tip off the first leg's axis, 6 cm to the side: still tracking point 1.
    s.tip_pos_m = {0.9, 0.0, -0.24};
    progress.Update(task, s.tip_pos_m);
    ASSERT_EQ(progress.target_index(), 1);
    ASSERT_TRUE(BuildTrackerObservation(cfg, s, task, progress, 1.7, {0.2, -2.0, 0.0, 1.0}, o));
  }
  TrackerObsConfig cfg;
  core::MachineState s;
  TrackerTask task;
  TrackerProgress progress;
  float o[kTrackerObsDim] = {};
};

TEST_F(TrackerObsTest, CylinderPositionsInTheRuntimesUnitsPlusOneAtTheShortEnd) {
  EXPECT_NEAR(o[0], 0.5, 1e-6);   // boom 100 mm of 70-190
  EXPECT_NEAR(o[1], 0.0, 1e-6);   // stick 135 mm of 60-210
  EXPECT_NEAR(o[2], -1.0, 1e-6);  // bucket 175 mm beyond 170: clamped
}

TEST_F(TrackerObsTest, CylinderVelocitiesOverTheirDirectionsLimitWithTheSignOfN) {
  EXPECT_NEAR(o[3], -0.5, 1e-5);  // +0.00925 m/s lengthens: n falls; / 0.0185
  EXPECT_NEAR(o[4], 0.5, 1e-5);   // -0.0222 m/s shortens: n rises; / 0.0444
  EXPECT_NEAR(o[5], -1.0, 1e-6);  // clamped
}

TEST_F(TrackerObsTest, SwingSinCosAndRate) {
  EXPECT_NEAR(o[6], std::sin(0.3), 1e-6);
  EXPECT_NEAR(o[7], std::cos(0.3), 1e-6);
  EXPECT_NEAR(o[8], -0.5, 1e-6);  // -0.17 / 0.34
}

TEST_F(TrackerObsTest, TipPositionAndVelocity) {
  EXPECT_NEAR(o[9], 0.9 / 1.5, 1e-6);
  EXPECT_NEAR(o[10], 0.0, 1e-6);
  EXPECT_NEAR(o[11], -0.24 / 1.5, 1e-6);
  EXPECT_NEAR(o[12], 0.1, 1e-6);
  EXPECT_NEAR(o[13], -0.2, 1e-6);
  EXPECT_NEAR(o[14], 0.3, 1e-6);
}

TEST_F(TrackerObsTest, ErrorsToTheTrackedTheNextAndTheFinalWaypoint) {
  const Eigen::Vector3d tip(0.9, 0.0, -0.24);
  const int idx[3] = {1, 2, 2};
  // The tracked waypoint's error compressed to tanh(|e| / 0.1) along e; the others / 1.5.
  const Eigen::Vector3d e1 = task.points[1] - tip;
  const double g1 = std::tanh(e1.norm() / 0.10) / e1.norm();
  for (int j = 0; j < 3; ++j)
    for (int i = 0; i < 3; ++i) {
      const double e = task.points[std::size_t(idx[j])][i] - tip[i];
      EXPECT_NEAR(o[15 + 3 * j + i], j == 0 ? e * g1 : e / 1.5, 1e-6)
          << "error vector " << j << " component " << i;
    }
}

TEST_F(TrackerObsTest, TrackedErrorIsLinearNearTheWaypointAndAUnitVectorFarAway) {
  task.points = {{0.9, 0.0, -0.24}, {0.9, 0.02, -0.24}, {0.9, 0.02, -0.24}};
  task.intermediate_tol_m = task.endpoint_tol_m = 0.001;
  progress.Reset(task, s.tip_pos_m);
  ASSERT_TRUE(BuildTrackerObservation(cfg, s, task, progress, 0.5, {0, 0, 0, 0}, o));
  EXPECT_NEAR(o[16], std::tanh(0.2), 1e-6);  // 2 cm: 0.197, almost 2 cm / 10 cm
  task.points = {{0.9, 0.0, -0.24}, {0.9, 3.0, -0.24}, {0.9, 3.0, -0.24}};
  progress.Reset(task, s.tip_pos_m);
  ASSERT_TRUE(BuildTrackerObservation(cfg, s, task, progress, 0.5, {0, 0, 0, 0}, o));
  EXPECT_NEAR(o[16], 1.0, 1e-6);       // 3 m: the direction only
  EXPECT_NEAR(o[22], 3.0 / 1.5, 1e-6);  // the final waypoint's error stays linear
  cfg.tracked_error_scale_m = 0;        // linear
  ASSERT_TRUE(BuildTrackerObservation(cfg, s, task, progress, 0.5, {0, 0, 0, 0}, o));
  EXPECT_NEAR(o[16], 2.0, 1e-6);
}

TEST_F(TrackerObsTest, ProgressTubeTerminalFlagAndTask) {
  EXPECT_NEAR(o[24], 0.0, 1e-6);  // no arrival yet
  EXPECT_NEAR(o[25], progress.path_distance() / 0.04, 1e-5);
  EXPECT_GT(progress.path_distance(), 0.01);
  EXPECT_EQ(o[26], 0.0f);  // tracking point 1 of 2
  EXPECT_EQ(o[27], 0.0f);  // not approach
  EXPECT_EQ(o[28], 1.0f);  // transport
  EXPECT_EQ(o[29], 1.0f);  // episode progress 1.7: clamped
}

TEST_F(TrackerObsTest, PreviousActionClampedAndPitchTerms) {
  EXPECT_NEAR(o[30], 0.2, 1e-6);
  EXPECT_EQ(o[31], -1.0f);
  EXPECT_EQ(o[32], 0.0f);
  EXPECT_EQ(o[33], 1.0f);
  EXPECT_NEAR(o[34], 2.0 / kPi, 1e-6);
  EXPECT_NEAR(std::abs(o[35]), 1.0, 1e-6);  // 180 deg, either wrap
  EXPECT_NEAR(o[36], (2.0 - kPi) / kPi, 1e-6);
  EXPECT_EQ(o[37], -1.0f);  // -7 rad/s over 180 deg/s, clamped
}

TEST_F(TrackerObsTest, TubeDeviationClampedAtTen) {
  s.tip_pos_m = {0.9, 0.0, 0.5};  // 0.8 m off the first leg: 20 tubes
  progress.Update(task, s.tip_pos_m);
  ASSERT_TRUE(BuildTrackerObservation(cfg, s, task, progress, 0.5, {0, 0, 0, 0}, o));
  EXPECT_EQ(o[25], 10.0f);
  EXPECT_NEAR(o[29], 0.5, 1e-6);
}

TEST_F(TrackerObsTest, NonFiniteStateIsRefusedAndLeavesTheOutputUntouched) {
  float before[kTrackerObsDim];
  std::copy(o, o + kTrackerObsDim, before);
  s.swing_rad = std::nan("");
  EXPECT_FALSE(BuildTrackerObservation(cfg, s, task, progress, 0.5, {0, 0, 0, 0}, o));
  for (int i = 0; i < kTrackerObsDim; ++i) EXPECT_EQ(o[i], before[i]) << i;
}

TEST(TrackerObsContract, NameIsV2) { EXPECT_STREQ(kTrackerObsContract, "tracker_obs.v2"); }

}  // namespace
}  // namespace autodig::policy
