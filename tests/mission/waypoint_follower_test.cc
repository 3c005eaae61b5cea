// mission::WaypointFollower on a kinematic test double: coordinated straight-line motion in
// stroke space, arrival within tolerance, dead-zone compensation, timeouts.
#include "autodig/mission/waypoint_follower.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/hydraulics/machine_params.h"
#include "fake_machine.h"

namespace autodig::mission {
namespace {

class FollowerTest : public ::testing::Test {
 protected:
  FollowerTest()
      : params_(hydraulics::DefaultMachineParams()), linkage_(params_.linkage), m_(linkage_) {
    m_.Set(start_);
  }
  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  testing::FakeMachine m_;
  core::AxisArray start_{0.10, 0.10, 0.12, 0.0};
};

TEST_F(FollowerTest, AxesMoveTogetherOnAStraightLineAndArriveWithinTolerance) {
  const core::AxisArray goal{0.16, 0.18, 0.08, -1.0};
  FollowerConfig cfg;
  WaypointFollower f({{goal, 1.0, 0.0, "goal"}}, cfg);
  ASSERT_TRUE(m_.Activate(core::CommandMode::kVelocity));
  core::MachineState s;
  double worst_spread = 0;
  for (int k = 0; k < 5000; ++k) {
    m_.Read(&s);
    const core::Command c = f.Step(s);
    if (f.done()) break;
    // Fraction of the way covered by each axis: equal on a straight line.
    double lo = 1e9, hi = -1e9;
    for (int a = 0; a < 4; ++a) {
      const double u = (m_.pos()[a] - start_[a]) / (goal[a] - start_[a]);
      lo = std::min(lo, u), hi = std::max(hi, u);
    }
    worst_spread = std::max(worst_spread, hi - lo);
    ASSERT_TRUE(m_.Write(c));
    m_.Cycle();
  }
  ASSERT_TRUE(f.done());
  EXPECT_EQ(f.timeouts(), 0);
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(m_.pos()[a], goal[a], cfg.final_tolerance_m);
  EXPECT_NEAR(m_.pos()[3], goal[3], cfg.final_tolerance_rad);
  // Braking near the goal gives the axes slightly different shares (each keeps its minimum
  // speed); measured spread 0.04 on this double.
  EXPECT_LT(worst_spread, 0.08);
}

TEST_F(FollowerTest, PassesIntermediateWaypointsWithoutStopping) {
  std::vector<JointWaypoint> w;
  for (int k = 1; k <= 5; ++k) {
    JointWaypoint p;
    p.pos = {0.10 + 0.01 * k, 0.10 + 0.015 * k, 0.12, 0.0};
    w.push_back(p);
  }
  WaypointFollower f(w);
  ASSERT_TRUE(m_.Activate(core::CommandMode::kVelocity));
  core::MachineState s;
  int zero_cmds = 0, cycles = 0;
  for (; cycles < 5000; ++cycles) {
    m_.Read(&s);
    const core::Command c = f.Step(s);
    if (f.done()) break;
    if (c.IsZero()) ++zero_cmds;
    m_.Write(c);
    m_.Cycle();
  }
  ASSERT_TRUE(f.done());
  EXPECT_EQ(zero_cmds, 0);
  EXPECT_NEAR(m_.pos()[1], 0.175, FollowerConfig{}.final_tolerance_m);
}

TEST_F(FollowerTest, DeadZoneCompensationLiftsSmallShares) {
  const planning::AxisLimits lim = planning::AxisLimitsFromParams(params_);
  // Boom moves far, the stick a little: the stick's raw share would sit in the dead zone.
  const core::AxisArray goal{0.16, 0.102, 0.12, 0.0};
  WaypointFollower raw({{goal, 1.0, 0.0, ""}, {goal, 1.0, 0.0, ""}});
  WaypointFollower comp({{goal, 1.0, 0.0, ""}, {goal, 1.0, 0.0, ""}}, {}, lim);
  core::MachineState s;
  m_.Read(&s);
  const core::Command a = raw.Step(s), b = comp.Step(s);
  ASSERT_GT(a.value[1], 0.0);
  const double d = FollowerConfig{}.dead_zone_margin * lim.dead_zone_pos[1];
  EXPECT_LT(a.value[1] / lim.speed_pos[1], d);
  EXPECT_GE(b.value[1] / lim.speed_pos[1], d - 1e-12);
  // Compensation is monotone: the leading axis still gets the larger command.
  EXPECT_GT(b.value[0] / lim.speed_pos[0], b.value[1] / lim.speed_pos[1]);
}

TEST_F(FollowerTest, AStalledAxisTimesOut) {
  m_.frozen[0] = true;
  FollowerConfig cfg;
  cfg.timeout_s = 2.0;
  WaypointFollower f({{{0.16, 0.12, 0.12, 0.0}, 1.0, 0.0, ""}}, cfg);
  const FollowRun r = RunFollower(&m_, &f);
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.timeouts, 1);
  EXPECT_NEAR(r.duration_s, 2.0, 1e-9);
}

}  // namespace
}  // namespace autodig::mission
