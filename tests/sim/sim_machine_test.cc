// sim::SimMachine: every axis moves at its configured speed limit, nothing moves inside the
// dead zones, the watchdog and NaN handling hold, and loads slow the cylinders.
#include "autodig/sim/sim_machine.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/core/files.h"

namespace autodig::sim {
namespace {

using core::Axis;
using core::Command;
using core::CommandMode;

hydraulics::MachineParams Params() {
  return hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"));
}

class SimMachineTest : public ::testing::Test {
 protected:
  SimMachineTest() : params_(Params()), m_(SimWorld::Default(), params_) {
    m_.Reset({0.135, 0.14, 0.11}, 0.0);
  }
  // Holds a manual action on one axis for `seconds`, returns the mean encoder rate over the
  // second half (after the lag has settled), in the rate frame [m/s] (swing: rad/s).
  double HoldManual(Axis axis, double action, double seconds) {
    EXPECT_TRUE(m_.Activate(CommandMode::kNormalized));
    const int cycles = int(seconds / m_.control_period_s());
    core::MachineState s0, s1;
    for (int c = 0; c < cycles; ++c) {
      Command cmd = Command::Zero(CommandMode::kNormalized);
      cmd.value[axis] = action;
      cmd.seq = 100 + c;
      EXPECT_TRUE(m_.Write(cmd));
      m_.Cycle();
      if (c == cycles / 2) m_.Read(&s0);
    }
    m_.Read(&s1);
    const double dt = s1.stamp_s - s0.stamp_s;
    if (axis == core::kSwing) return (s1.swing_rad - s0.swing_rad) / dt;
    return (s1.cyl_pos_m[axis] - s0.cyl_pos_m[axis]) / dt;
  }
  hydraulics::MachineParams params_;
  SimMachine m_;
};

TEST_F(SimMachineTest, FullManualActionMovesEachAxisAtItsSpeedLimitBothWays) {
  for (int a = 0; a < 4; ++a) {
    for (double sign : {1.0, -1.0}) {
      // Start near the stroke end the motion moves away from, so 2.4 s fit in the stroke.
      core::CylArray start;
      for (int c = 0; c < 3; ++c) {
        const bool lengthen = sign * hydraulics::kCommandToRate[c] > 0;
        start[c] = lengthen ? m_.linkage().StrokeMin(Axis(c)) + 0.005
                            : m_.linkage().StrokeMax(Axis(c)) - 0.005;
      }
      m_.Reset(start, -sign * 0.5);
      // Long enough for the response lag to settle (swing lag 0.25 s).
      const double rate = HoldManual(Axis(a), sign, 2.4);
      const auto& dir =
          sign > 0 ? params_.hydraulics.axis[a].positive : params_.hydraulics.axis[a].negative;
      const double expected = sign * hydraulics::kCommandToRate[a] * dir.valve_speed();
      EXPECT_NEAR(rate, expected, 0.03 * std::abs(expected))
          << core::kAxisNames[a] << " sign " << sign;
    }
  }
}

TEST_F(SimMachineTest, ActionsInsideTheDeadZoneMoveNothing) {
  for (int a = 0; a < 4; ++a) {
    for (double sign : {1.0, -1.0}) {
      m_.Reset({0.135, 0.14, 0.11}, 0.0);
      core::MachineState before;
      m_.Read(&before);
      // Inside the controller's manual dead zone (0.15).
      HoldManual(Axis(a), sign * 0.12, 1.0);
      core::MachineState after;
      m_.Read(&after);
      if (a == core::kSwing)
        EXPECT_NEAR(after.swing_rad, before.swing_rad, 1e-6);
      else
        EXPECT_NEAR(after.cyl_pos_m[a], before.cyl_pos_m[a], 2.5e-5) << core::kAxisNames[a];
    }
  }
}

TEST_F(SimMachineTest, VelocityReferenceIsTrackedByTheStm32Loop) {
  ASSERT_TRUE(m_.Activate(CommandMode::kVelocity));
  core::MachineState s0, s1;
  for (int c = 0; c < 30; ++c) {
    Command cmd = Command::Zero(CommandMode::kVelocity);
    cmd.value[core::kStick] = 0.02;  // 20 mm/s, lengthening
    cmd.seq = 10 + c;
    m_.Write(cmd);
    m_.Cycle();
    if (c == 15) m_.Read(&s0);
  }
  m_.Read(&s1);
  const double rate = (s1.cyl_pos_m[1] - s0.cyl_pos_m[1]) / (s1.stamp_s - s0.stamp_s);
  // Static feedforward + P without integral settles where the loop's valve opening and the valve
  // characteristic agree: u = v_ref/ff + kp (v_ref - v), v = vmax (u - dz) / (1 - dz) (mm/s).
  const auto& dir = params_.hydraulics.axis[1].positive;
  const double vref = 20.0, ff = params_.controller.ff_full_scale_pos[1],
               kp = params_.controller.kp[1], vmax = dir.speed_limit * 1e3, dz = dir.dead_zone;
  const double g = vmax / (1 - dz);
  const double v = g * (vref / ff + kp * vref - dz) / (1 + g * kp);
  EXPECT_NEAR(rate * 1e3, v, 0.05 * v);
  EXPECT_GT(rate, 0.0);
}

TEST_F(SimMachineTest, WatchdogStopsTheMachineWithoutCommands) {
  ASSERT_TRUE(m_.Activate(CommandMode::kNormalized));
  Command cmd = Command::Zero(CommandMode::kNormalized);
  cmd.value[core::kBoom] = 1.0;
  cmd.seq = 5;
  m_.Write(cmd);
  for (int c = 0; c < 20; ++c) m_.Cycle();  // 1 s with no new command
  core::MachineState a, b;
  m_.Read(&a);
  for (int c = 0; c < 10; ++c) m_.Cycle();
  m_.Read(&b);
  EXPECT_TRUE(b.command_timed_out);
  EXPECT_NEAR(b.cyl_pos_m[0], a.cyl_pos_m[0], 2.5e-5);
}

TEST_F(SimMachineTest, NanCommandDropsToSafeZero) {
  ASSERT_TRUE(m_.Activate(CommandMode::kVelocity));
  Command cmd = Command::Zero(CommandMode::kVelocity);
  cmd.value[core::kBoom] = std::nan("");
  cmd.seq = 3;
  EXPECT_FALSE(m_.Write(cmd));
  core::MachineState a, b;
  m_.Cycle();
  m_.Read(&a);
  for (int c = 0; c < 10; ++c) m_.Cycle();
  m_.Read(&b);
  EXPECT_EQ(b.lifecycle, core::Lifecycle::kSafeZero);
  EXPECT_NEAR(b.cyl_pos_m[0], a.cyl_pos_m[0], 2.5e-5);
}

TEST_F(SimMachineTest, PayloadSlowsTheBoomRaise) {
  // Raising the boom (positive boom command lengthens the cylinder) against a payload.
  m_.Reset({0.12, 0.14, 0.09}, 0.0);
  const double empty = HoldManual(core::kBoom, 1.0, 1.2);
  m_.Reset({0.12, 0.14, 0.09}, 0.0);
  m_.set_payload_kg(30.0);
  const double loaded = HoldManual(core::kBoom, 1.0, 1.2);
  EXPECT_GT(loaded, 0.0);
  EXPECT_LT(std::abs(loaded), 0.99 * std::abs(empty));
}

TEST_F(SimMachineTest, ReportedTipFollowsMujocoWithinServoError) {
  ASSERT_TRUE(m_.Activate(CommandMode::kNormalized));
  for (int c = 0; c < 20; ++c) {
    Command cmd = Command::Zero(CommandMode::kNormalized);
    cmd.value = {0.8, -0.7, 0.6, 0.5};
    cmd.seq = 20 + c;
    m_.Write(cmd);
    m_.Cycle();
  }
  core::MachineState s;
  m_.Read(&s);
  // URDF FK of the quantized encoders vs the MuJoCo tip: encoder quantization and servo lag
  // (the swing turns at about 0.38 rad/s here: some 13 ms of servo lag is 5-6 mm at the tip).
  EXPECT_LT((s.tip_pos_m - m_.truth().tip).norm(), 0.007);
  EXPECT_EQ(MujocoWarningCount(), 0);
}

}  // namespace
}  // namespace autodig::sim
