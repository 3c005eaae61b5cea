// mission::SetpointRoutine, Fixed Dig and Fixed Dump stage logic on a kinematic test double.
#include "autodig/mission/setpoint_routine.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/hydraulics/machine_params.h"
#include "autodig/mission/fixed_dig.h"
#include "fake_machine.h"

namespace autodig::mission {
namespace {

using core::kBoom;
using core::kBucket;
using core::kStick;
using core::kSwing;

class FixedDigTest : public ::testing::Test {
 protected:
  FixedDigTest()
      : params_(hydraulics::DefaultMachineParams()),
        linkage_(params_.linkage),
        limits_(planning::AxisLimitsFromParams(params_)),
        m_(linkage_) {
    // A pre-dig-like start in the runtime's units (+1 at the short end): boom n -0.5 (long,
    // raised), stick 0.3, bucket 0.0.
    m_.Set({linkage_.Denormalize(kBoom, -0.5), linkage_.Denormalize(kStick, 0.3),
            linkage_.Denormalize(kBucket, 0.0), 0.2});
  }
  double N(core::Axis a) const { return linkage_.Normalize(a, m_.pos()[a]); }
  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  planning::AxisLimits limits_;
  testing::FakeMachine m_;
};

// The curl's bucket target -0.89 lies beyond the 160-mm stroke (error 0.072 at the stroke
// end): with the stroke of the shipped machine the curl cannot complete. These tests use a
// curl target inside the stroke unless they test exactly that.
FixedDigConfig Reachable() {
  FixedDigConfig c;
  c.curl_bucket = -0.80;
  return c;
}

TEST_F(FixedDigTest, StagesReachThePaperSetpointsInOrder) {
  const FixedDigConfig cfg = Reachable();
  SetpointRoutine dig = MakeFixedDig(cfg, linkage_, limits_);
  ASSERT_EQ(dig.stages().size(), 3u);
  const RoutineRun run = RunRoutine(&m_, &dig);
  ASSERT_TRUE(run.ok) << run.error;
  ASSERT_EQ(dig.reports().size(), 3u);
  EXPECT_EQ(dig.reports()[0].name, "entry");
  EXPECT_EQ(dig.reports()[1].name, "curl");
  EXPECT_EQ(dig.reports()[2].name, "lift");
  EXPECT_FALSE(dig.any_timed_out());
  EXPECT_FALSE(dig.failed());
  // Final pose: curl targets on stick/bucket, lift target on the boom, each within 0.07 (the
  // fake moves at most 0.05 s x speed past the tolerance edge before the check sees it).
  EXPECT_NEAR(N(kBoom), cfg.lift_boom, cfg.servo.tolerance);
  EXPECT_NEAR(N(kStick), cfg.curl_stick, cfg.servo.tolerance);
  EXPECT_NEAR(N(kBucket), cfg.curl_bucket, cfg.servo.tolerance);
  // The swing is never commanded; every command is a velocity reference.
  EXPECT_DOUBLE_EQ(m_.pos()[kSwing], 0.2);
  for (const auto& c : m_.log) {
    EXPECT_EQ(c.mode, core::CommandMode::kVelocity);
    EXPECT_EQ(c.value[kSwing], 0.0);
  }
}

TEST_F(FixedDigTest, ActiveAxesGetHalfTheirDirectionsSpeedLimitInactiveAndCompletedZero) {
  SetpointRoutine dig = MakeFixedDig({}, linkage_, limits_);
  core::MachineState s;
  ASSERT_TRUE(m_.Activate(core::CommandMode::kVelocity));
  m_.Read(&s);
  core::Command c = dig.Step(s);
  // Entry from n = (-0.5, 0.3, 0.0) to (0.26, 0.07, 0.90): the boom's n must rise (shorten the
  // cylinder: a negative boom command), the stick's fall (lengthen: positive), the bucket's rise
  // (shorten, open: a POSITIVE bucket command, positive shortens it). 0.5 x the direction's
  // speed limit each.
  EXPECT_DOUBLE_EQ(c.value[kBoom], -0.5 * limits_.speed_neg[kBoom]);
  EXPECT_DOUBLE_EQ(c.value[kStick], 0.5 * limits_.speed_pos[kStick]);
  EXPECT_DOUBLE_EQ(c.value[kBucket], 0.5 * limits_.speed_pos[kBucket]);
  EXPECT_DOUBLE_EQ(c.value[kSwing], 0.0);
  // Run until the first axis completes; from then on it must receive zero for the whole stage,
  // even though the others are still moving.
  std::array<bool, 4> done{};
  bool saw_partial = false;
  for (int k = 0; k < 1000 && dig.stage_index() == 0 && !dig.holding(); ++k) {
    m_.Write(c);
    m_.Cycle();
    m_.Read(&s);
    c = dig.Step(s);
    if (dig.stage_index() != 0 || dig.holding()) break;
    int moving = 0;
    for (int a = 0; a < 3; ++a) {
      if (done[a]) {
        EXPECT_EQ(c.value[a], 0.0) << "axis " << a << " restarted after completing";
      }
      if (c.value[a] == 0.0) {
        done[a] = true;
      } else {
        ++moving;
        const double lim = c.value[a] > 0 ? limits_.speed_pos[a] : limits_.speed_neg[a];
        EXPECT_DOUBLE_EQ(std::abs(c.value[a]), 0.5 * lim);
      }
    }
    if (moving > 0 && moving < 3) saw_partial = true;
  }
  EXPECT_TRUE(saw_partial) << "the axes finished in the same period; test start is not useful";
}

TEST_F(FixedDigTest, EachStageEndsWithAZeroHoldOfThreePeriods) {
  SetpointRoutine dig = MakeFixedDig(Reachable(), linkage_, limits_);
  const RoutineRun run = RunRoutine(&m_, &dig);
  ASSERT_TRUE(run.ok) << run.error;
  // Count the runs of all-zero commands: one per stage hold (0.15 s at 20 Hz = 3 periods),
  // the last one ending the routine.
  std::vector<int> zero_runs;
  int cur = 0;
  for (const auto& c : m_.log) {
    if (c.IsZero()) {
      ++cur;
    } else if (cur > 0) {
      zero_runs.push_back(cur);
      cur = 0;
    }
  }
  if (cur > 0) zero_runs.push_back(cur);
  ASSERT_EQ(zero_runs.size(), 3u);
  for (int r : zero_runs) EXPECT_EQ(r, 3);
}

TEST_F(FixedDigTest, AStageTimeoutIsTerminal) {
  m_.frozen[kStick] = true;  // the stick cannot reach the entry target
  SetpointRoutine dig = MakeFixedDig(Reachable(), linkage_, limits_);
  const RoutineRun run = RunRoutine(&m_, &dig);
  EXPECT_FALSE(run.ok);
  EXPECT_NE(run.error.find("stage 'entry' not complete after 10.0 s (terminal)"), std::string::npos)
      << run.error;
  EXPECT_TRUE(dig.failed());
  EXPECT_TRUE(dig.done());
  // It stopped at the entry: no curl, no lift.
  ASSERT_EQ(dig.reports().size(), 1u);
  EXPECT_TRUE(dig.reports()[0].timed_out);
  EXPECT_NEAR(dig.reports()[0].duration_s, 10.0, 1e-9);
  EXPECT_GT(std::abs(dig.reports()[0].final_error[kStick]), 0.07);
  EXPECT_TRUE(m_.log.back().IsZero());
}

TEST_F(FixedDigTest, ThePapersCurlTargetBeyondTheStrokeTimesOut) {
  // Bucket -0.89 = 164 mm; the stroke ends at 160 mm (n = -0.818): the curl cannot complete.
  EXPECT_NEAR(linkage_.Denormalize(kBucket, -0.89), 0.16395, 1e-6);
  SetpointRoutine dig = MakeFixedDig({}, linkage_, limits_);
  const RoutineRun run = RunRoutine(&m_, &dig);
  EXPECT_FALSE(run.ok);
  ASSERT_EQ(dig.reports().size(), 2u);
  EXPECT_EQ(dig.reports()[1].name, "curl");
  EXPECT_TRUE(dig.reports()[1].timed_out);
  EXPECT_NEAR(dig.reports()[1].final_error[kBucket], -0.89 - (-0.818182), 1e-3);
}

TEST_F(FixedDigTest, TargetsAreClampedAndBadStagesRejected) {
  SetpointStage s;
  s.name = "x";
  s.target[kBoom] = 3.0;
  SetpointRoutine r({s}, linkage_, limits_);
  EXPECT_EQ(r.stages()[0].target[kBoom], 1.0);
  s.min_speed = 0.0;
  EXPECT_THROW(SetpointRoutine({s}, linkage_, limits_), std::invalid_argument);
  s.min_speed = 0.6;  // above max_speed
  EXPECT_THROW(SetpointRoutine({s}, linkage_, limits_), std::invalid_argument);
  s.min_speed = 0.5;
  s.timeout_s = -1;
  EXPECT_THROW(SetpointRoutine({s}, linkage_, limits_), std::invalid_argument);
}

TEST_F(FixedDigTest, ServoSpeedFollowsTheClampedProportionalLaw) {
  SetpointStage s;
  s.name = "p";
  s.target[kBoom] = 0.5;
  s.gain = 1.5;
  s.min_speed = 0.2;
  s.max_speed = 0.9;
  SetpointRoutine r({s}, linkage_, limits_);
  m_.Set({linkage_.Denormalize(kBoom, 0.2), m_.pos()[kStick], m_.pos()[kBucket], 0.0});
  core::MachineState st;
  ASSERT_TRUE(m_.Activate(core::CommandMode::kVelocity));
  m_.Read(&st);
  // e = 0.3: 1.5 x 0.3 = 0.45 of the boom's shortening (negative command) limit.
  EXPECT_NEAR(r.Step(st).value[kBoom], -0.45 * limits_.speed_neg[kBoom], 1e-12);
}

TEST_F(FixedDigTest, FixedDumpIsOneStageThatOpensTheBucket) {
  m_.Set({linkage_.Denormalize(kBoom, -0.3), linkage_.Denormalize(kStick, -0.2),
          linkage_.Denormalize(kBucket, -0.80), -1.5});
  FixedDumpConfig cfg;
  SetpointRoutine dump = MakeFixedDump(cfg, linkage_, limits_);
  ASSERT_EQ(dump.stages().size(), 1u);
  EXPECT_EQ(dump.stages()[0].name, "dump");
  const RoutineRun run = RunRoutine(&m_, &dump);
  ASSERT_TRUE(run.ok) << run.error;
  EXPECT_NEAR(N(kBucket), cfg.open_bucket, cfg.servo.tolerance);
  // Open = short bucket cylinder.
  EXPECT_LT(m_.pos()[kBucket], 0.07);
  for (const auto& c : m_.log) {
    EXPECT_EQ(c.value[kBoom], 0.0);
    EXPECT_EQ(c.value[kStick], 0.0);
    EXPECT_EQ(c.value[kSwing], 0.0);
  }
}

}  // namespace
}  // namespace autodig::mission
