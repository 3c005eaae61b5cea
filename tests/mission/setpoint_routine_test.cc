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
  FixedDigTest() : linkage_(hydraulics::DefaultMachineParams().linkage), m_(linkage_) {
    // A pre-dig-like start: boom up, stick mid, bucket mid (normalized -0.5, 0.3, 0.0).
    m_.Set({linkage_.Denormalize(kBoom, -0.5), linkage_.Denormalize(kStick, 0.3),
            linkage_.Denormalize(kBucket, 0.0), 0.2});
  }
  double N(core::Axis a) const { return linkage_.Normalize(a, m_.pos()[a]); }
  hydraulics::Linkage linkage_;
  testing::FakeMachine m_;
};

TEST_F(FixedDigTest, StagesReachThePaperSetpointsInOrder) {
  FixedDigConfig cfg;
  SetpointRoutine dig = MakeFixedDig(cfg, linkage_);
  ASSERT_EQ(dig.stages().size(), 3u);
  const RoutineRun run = RunRoutine(&m_, &dig);
  ASSERT_TRUE(run.ok) << run.error;
  ASSERT_EQ(dig.reports().size(), 3u);
  EXPECT_EQ(dig.reports()[0].name, "entry");
  EXPECT_EQ(dig.reports()[1].name, "curl");
  EXPECT_EQ(dig.reports()[2].name, "lift");
  EXPECT_FALSE(dig.any_timed_out());
  // Final pose: curl targets on stick/bucket, lift target on the boom, each within 0.07 (the
  // fake moves at most 0.05 s x speed past the tolerance edge before the check sees it).
  EXPECT_NEAR(N(kBoom), cfg.lift_boom, cfg.tolerance);
  EXPECT_NEAR(N(kStick), cfg.curl_stick, cfg.tolerance);
  EXPECT_NEAR(N(kBucket), cfg.curl_bucket, cfg.tolerance);
  // The swing is never commanded.
  EXPECT_DOUBLE_EQ(m_.pos()[kSwing], 0.2);
  for (const auto& c : m_.log) {
    EXPECT_EQ(c.mode, core::CommandMode::kNormalized);
    EXPECT_EQ(c.value[kSwing], 0.0);
  }
}

TEST_F(FixedDigTest, ActiveAxesGetSignedHalfActionsInactiveAndCompletedAxesZero) {
  SetpointRoutine dig = MakeFixedDig({}, linkage_);
  core::MachineState s;
  ASSERT_TRUE(m_.Activate(core::CommandMode::kNormalized));
  m_.Read(&s);
  core::Command c = dig.Step(s);
  // Entry from (-0.5, 0.3, 0.0): boom must lengthen (+), stick shorten (-), and the bucket
  // cylinder lengthen (open), which is a NEGATIVE bucket command (positive shortens it).
  EXPECT_DOUBLE_EQ(c.value[kBoom], 0.5);
  EXPECT_DOUBLE_EQ(c.value[kStick], -0.5);
  EXPECT_DOUBLE_EQ(c.value[kBucket], -0.5);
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
        EXPECT_DOUBLE_EQ(std::abs(c.value[a]), 0.5);
      }
    }
    if (moving > 0 && moving < 3) saw_partial = true;
  }
  EXPECT_TRUE(saw_partial) << "the axes finished in the same period; test start is not useful";
}

TEST_F(FixedDigTest, EachStageEndsWithAZeroHoldOfThreePeriods) {
  SetpointRoutine dig = MakeFixedDig({}, linkage_);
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

TEST_F(FixedDigTest, AStuckAxisTimesOutAfterTenSecondsAndTheNextStageRuns) {
  m_.frozen[kStick] = true;  // the stick cannot reach the entry target
  SetpointRoutine dig = MakeFixedDig({}, linkage_);
  const RoutineRun run = RunRoutine(&m_, &dig);
  ASSERT_TRUE(run.ok) << run.error;
  ASSERT_EQ(dig.reports().size(), 3u);
  EXPECT_TRUE(dig.reports()[0].timed_out);
  EXPECT_NEAR(dig.reports()[0].duration_s, 10.0, 1e-9);
  EXPECT_GT(std::abs(dig.reports()[0].final_error[kStick]), 0.07);
  // Curl also needs the stick: it times out too; lift (boom only) completes.
  EXPECT_TRUE(dig.reports()[1].timed_out);
  EXPECT_FALSE(dig.reports()[2].timed_out);
  EXPECT_NEAR(N(kBoom), -0.30, 0.07);
}

TEST_F(FixedDigTest, TargetsAreClampedAndBadStagesRejected) {
  SetpointStage s;
  s.name = "x";
  s.target[kBoom] = 3.0;
  SetpointRoutine r({s}, linkage_);
  EXPECT_EQ(r.stages()[0].target[kBoom], 1.0);
  s.action = 0.0;
  EXPECT_THROW(SetpointRoutine({s}, linkage_), std::invalid_argument);
  s.action = 0.5;
  s.timeout_s = -1;
  EXPECT_THROW(SetpointRoutine({s}, linkage_), std::invalid_argument);
}

TEST_F(FixedDigTest, FixedDumpOpensDwellsAndCurlsBack) {
  m_.Set({linkage_.Denormalize(kBoom, -0.3), linkage_.Denormalize(kStick, -0.2),
          linkage_.Denormalize(kBucket, -0.89), -1.5});
  FixedDumpConfig cfg;
  SetpointRoutine dump = MakeFixedDump(cfg, linkage_);
  double open_max = -1;
  core::MachineState s;
  ASSERT_TRUE(m_.Activate(core::CommandMode::kNormalized));
  int zero_after_open = 0;
  for (int k = 0; k < 2000; ++k) {
    m_.Read(&s);
    const core::Command c = dump.Step(s);
    if (dump.done()) break;
    open_max = std::max(open_max, N(kBucket));
    if (dump.stage_index() == 0 && dump.holding()) {
      ++zero_after_open;
      EXPECT_TRUE(c.IsZero());
    }
    EXPECT_EQ(c.value[kBoom], 0.0);
    EXPECT_EQ(c.value[kStick], 0.0);
    EXPECT_EQ(c.value[kSwing], 0.0);
    m_.Write(c);
    m_.Cycle();
  }
  ASSERT_TRUE(dump.done());
  EXPECT_NEAR(open_max, cfg.open_bucket, cfg.tolerance + 0.02);
  EXPECT_EQ(zero_after_open, int(std::lround(cfg.dwell_s / m_.control_period_s())));
  EXPECT_NEAR(N(kBucket), cfg.return_bucket, cfg.tolerance + 0.02);
}

}  // namespace
}  // namespace autodig::mission
