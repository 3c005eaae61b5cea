// deploy/src/stm32_machine.cc against deploy/src/stm32_emulator.cc over a real pty, with the
// "real" machine (assets/machines/real.yaml): claims, motion, refusals, watchdog, faults, handoff.
#include "autodig/deploy/stm32_machine.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include "autodig/core/files.h"
#include "autodig/deploy/stm32_emulator.h"

namespace autodig::deploy {
namespace {

using core::CommandMode;
using core::Lifecycle;

// Steady-state cylinder speed (command direction, SI) the hydraulics model predicts for a
// velocity reference r: v = ValveToSpeed(ff(r) + kp (r - v)), solved by bisection.
double PredictedSpeed(const hydraulics::MachineParams& p, core::Axis a, double r) {
  const auto& c = p.controller;
  const double r_loop = hydraulics::ToLoopUnits(a, r);
  const double ff = r_loop / (r > 0 ? c.ff_full_scale_pos[a] : c.ff_full_scale_neg[a]);
  auto g = [&](double v) {
    const double u = std::clamp(ff + c.kp[a] * (r_loop - hydraulics::ToLoopUnits(a, v)), -1.0, 1.0);
    return hydraulics::ValveToSpeed(p.hydraulics.axis[a], u) - v;
  };
  double lo = 0, hi = 2 * std::abs(r);
  if (r < 0) std::swap(lo, hi), lo = -2 * std::abs(r), hi = 0;
  for (int i = 0; i < 100; ++i) {
    const double mid = 0.5 * (lo + hi);
    (g(mid) > 0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

class LinkTest : public ::testing::Test {
 protected:
  void SetUp() override {
    params_ = hydraulics::LoadMachineParams(core::AssetPath("machines/real.yaml"));
    PtyPair p = OpenPty();
    slave_path_ = p.slave_path;
    keep_slave_ = std::move(p.slave);
    emu_ = std::make_unique<Stm32Emulator>(params_, std::move(p.master));
    emu_->Start();
    m_ = std::make_unique<Stm32Machine>(OpenSerial(slave_path_), params_);
  }
  void TearDown() override {
    m_.reset();
    emu_->Stop();
  }
  core::MachineState State() {
    core::MachineState s;
    EXPECT_TRUE(m_->Read(&s));
    return s;
  }
  void Claim(CommandMode mode) {
    std::string why;
    ASSERT_TRUE(m_->Activate(mode, &why)) << why;
  }
  // Cycles until the command `seq` is acknowledged (at most `max` rows).
  bool CycleUntilAcked(std::uint32_t seq, int max = 6) {
    for (int i = 0; i < max && !m_->AckTime(seq); ++i) m_->Cycle();
    return m_->AckTime(seq).has_value();
  }

  hydraulics::MachineParams params_;
  std::string slave_path_;
  Fd keep_slave_;
  std::unique_ptr<Stm32Emulator> emu_;
  std::unique_ptr<Stm32Machine> m_;
};

TEST_F(LinkTest, ClaimIsAcknowledged) {
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kInactive);
  Claim(CommandMode::kVelocity);
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kActive);
  const std::uint32_t seq = m_->last_command_seq();
  ASSERT_TRUE(m_->SentTime(seq) && m_->AckTime(seq));
  const double latency = *m_->AckTime(seq) - *m_->SentTime(seq);
  EXPECT_GT(latency, 0.0);
  EXPECT_LT(latency, 0.12);  // within the next control period or two
  const core::MachineState s = State();
  EXPECT_EQ(s.lifecycle, Lifecycle::kActive);
  EXPECT_EQ(s.mode, CommandMode::kVelocity);
  EXPECT_EQ(s.command_rx_seq, seq);
  EXPECT_EQ(s.fault_flags, 0u);
  EXPECT_EQ(emu_->snapshot().controller.mode, hydraulics::ControlMode::kVelocity);
  EXPECT_TRUE(m_->fault().empty());
}

TEST_F(LinkTest, StateMapsEncodersThroughTheLinkage) {
  m_->Cycle();
  m_->Cycle();
  const core::MachineState s = State();
  // The emulator starts at (0.135, 0.14, 0.11) m, yaw 0; encoders quantized to 0.0125 mm and
  // printed with 3 decimals.
  EXPECT_NEAR(s.cyl_pos_m[0], 0.135, 1e-6);
  EXPECT_NEAR(s.cyl_pos_m[1], 0.140, 1e-6);
  EXPECT_NEAR(s.cyl_pos_m[2], 0.110, 1e-6);
  const hydraulics::Linkage link(params_.linkage);
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(s.joint_rad[a], link.JointFromCylinder(core::Axis(a), s.cyl_pos_m[a]), 1e-12);
  const core::FkResult fk =
      core::Kinematics::Default().Fk({s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], s.swing_rad});
  EXPECT_NEAR((s.tip_pos_m - fk.tip).norm(), 0.0, 1e-12);
  EXPECT_NEAR(s.bucket_pitch_rad, fk.pitch, 1e-12);
  EXPECT_EQ(s.lifecycle, Lifecycle::kInactive);
  // The reported stick angle is 180 deg - theta of the stick triangle.
  EXPECT_NEAR(m_->last_row()->arm_angle_deg,
              core::RadToDeg(link.StickReportedAngle(s.cyl_pos_m[1])), 1e-3);
}

TEST_F(LinkTest, VelocityMoveMatchesTheHydraulicsModel) {
  Claim(CommandMode::kVelocity);
  const double r_stick = 0.020, r_boom = 0.015;
  core::MachineState a, b;
  for (int i = 0; i < 32; ++i) {
    ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {r_boom, r_stick, 0, 0}, 0}))
        << m_->write_error();
    m_->Cycle();
    if (i == 12) a = State();
  }
  b = State();
  ASSERT_EQ(b.lifecycle, Lifecycle::kActive) << m_->fault();
  const double dt = b.stamp_s - a.stamp_s;
  ASSERT_GT(dt, 0.8);
  const double v_stick = (b.cyl_pos_m[1] - a.cyl_pos_m[1]) / dt;
  const double v_boom = (b.cyl_pos_m[0] - a.cyl_pos_m[0]) / dt;
  const double p_stick = PredictedSpeed(params_, core::kStick, r_stick);
  const double p_boom = PredictedSpeed(params_, core::kBoom, r_boom);
  // Sanity of the prediction itself (STM32 loop without integral: under the reference).
  EXPECT_GT(p_stick, 0.4 * r_stick);
  EXPECT_LT(p_stick, r_stick);
  std::printf("velocity move: stick %.2f mm/s (model %.2f), boom %.2f mm/s (model %.2f)\n",
              v_stick * 1e3, p_stick * 1e3, v_boom * 1e3, p_boom * 1e3);
  EXPECT_NEAR(v_stick, p_stick, 0.1 * p_stick) << "predicted " << p_stick;
  EXPECT_NEAR(v_boom, p_boom, 0.1 * p_boom) << "predicted " << p_boom;
  EXPECT_NEAR(b.cyl_pos_m[2], 0.110, 1e-5);  // bucket not commanded
  // The reported encoder rate agrees too.
  EXPECT_NEAR(b.cyl_vel_mps[1], p_stick, 0.15 * p_stick);
  // Tip velocity is a finite difference of the tip over sensor samples: nonzero, bounded.
  EXPECT_GT(b.tip_vel_mps.norm(), 1e-3);
  EXPECT_LT(b.tip_vel_mps.norm(), 0.2);
}

TEST_F(LinkTest, CommandsAreClampedToTheActuatorLimits) {
  Claim(CommandMode::kVelocity);
  ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {-1.0, 1.0, 0.0, 5.0}, 0}));
  ASSERT_TRUE(CycleUntilAcked(m_->last_command_seq()));
  const auto ctrl = emu_->snapshot().controller;
  const auto& h = params_.hydraulics.axis;
  EXPECT_DOUBLE_EQ(ctrl.command[0], -h[0].negative.speed_limit);
  EXPECT_DOUBLE_EQ(ctrl.command[1], h[1].positive.speed_limit);
  EXPECT_DOUBLE_EQ(ctrl.command[3], h[3].positive.speed_limit);
}

TEST_F(LinkTest, NonzeroBeforeTheClaimIsRefusedAndNeverSent) {
  m_->Cycle();
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
  EXPECT_NE(m_->write_error().find("Activate"), std::string::npos) << m_->write_error();
  EXPECT_EQ(m_->last_command_seq(), 0u);
  m_->Cycle();
  m_->Cycle();
  EXPECT_EQ(emu_->snapshot().commands_received, 0u);
  EXPECT_EQ(emu_->snapshot().controller.mode, hydraulics::ControlMode::kSafeZero);
  // Of the other mode after a claim: refused, zero sent, safe zero.
  Claim(CommandMode::kVelocity);
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kNormalized, {0.5, 0, 0, 0}, 0}));
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kSafeZero);
  ASSERT_TRUE(CycleUntilAcked(m_->last_command_seq()));
  const auto snap = emu_->snapshot();
  EXPECT_EQ(snap.controller.mode, hydraulics::ControlMode::kVelocity);  // only zeros arrived
  EXPECT_EQ(snap.controller.command, (core::AxisArray{0, 0, 0, 0}));
}

TEST_F(LinkTest, NanSendsZeroAndGoesToSafeZero) {
  Claim(CommandMode::kVelocity);
  for (int i = 0; i < 4; ++i) {
    ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
    m_->Cycle();
  }
  const std::uint32_t before = m_->last_command_seq();
  EXPECT_FALSE(m_->Write(core::Command{
      CommandMode::kVelocity, {0, std::numeric_limits<double>::quiet_NaN(), 0, 0}, 0}));
  EXPECT_NE(m_->write_error().find("non-finite stick"), std::string::npos) << m_->write_error();
  EXPECT_EQ(m_->last_command_seq(), before + 1);  // the zero
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kSafeZero);
  ASSERT_TRUE(CycleUntilAcked(before + 1));
  EXPECT_EQ(emu_->snapshot().controller.command, (core::AxisArray{0, 0, 0, 0}));
  EXPECT_EQ(emu_->snapshot().malformed_lines, 0u);  // no NaN ever went out
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.01, 0, 0}, 0}));
  EXPECT_EQ(State().lifecycle, Lifecycle::kSafeZero);
}

TEST_F(LinkTest, WatchdogDropsToSafeZeroAndIsReported) {
  Claim(CommandMode::kVelocity);
  ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
  const std::uint32_t last = m_->last_command_seq();
  ASSERT_TRUE(CycleUntilAcked(last));
  double dropped_s = -1;
  for (int i = 0; i < 12 && dropped_s < 0; ++i) {
    m_->Cycle();
    if (State().lifecycle == Lifecycle::kSafeZero) dropped_s = m_->last_row_time_s();
  }
  ASSERT_GT(dropped_s, 0) << "no drop to safe zero";
  const double after = dropped_s - *m_->AckTime(last);
  EXPECT_GT(after, 0.25);
  EXPECT_LT(after, 0.40);
  const core::MachineState s = State();
  EXPECT_TRUE(s.command_timed_out);
  EXPECT_EQ(m_->last_row()->control_mode, 3u);
  EXPECT_TRUE(m_->fault().empty()) << m_->fault();  // a watchdog drop is not a latched fault
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
  Claim(CommandMode::kVelocity);  // and a new claim recovers
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kActive);
}

TEST_F(LinkTest, EstopIsALatchedFault) {
  Claim(CommandMode::kVelocity);
  ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
  m_->Cycle();
  emu_->SetEstop(true);
  for (int i = 0; i < 4 && !m_->faulted(); ++i) m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("estop"), std::string::npos) << m_->fault();
  const core::MachineState s = State();
  EXPECT_EQ(s.lifecycle, Lifecycle::kSafeZero);
  EXPECT_NE(s.fault_flags & kDeployFaultFlag, 0u);
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
  std::string why;
  EXPECT_FALSE(m_->Activate(CommandMode::kVelocity, &why));
  EXPECT_NE(why.find("estop"), std::string::npos) << why;
  EXPECT_EQ(emu_->snapshot().controller.valve, (core::AxisArray{0, 0, 0, 0}));
  // Released and cleared by the operator: the claim works again.
  emu_->SetEstop(false);
  m_->Cycle();  // a row from before the release may still be in flight
  m_->Cycle();
  m_->ClearFault();
  Claim(CommandMode::kVelocity);
}

TEST_F(LinkTest, GarbageRowIsAFault) {
  Claim(CommandMode::kVelocity);
  m_->Cycle();
  emu_->EmitGarbageRow();
  for (int i = 0; i < 4 && !m_->faulted(); ++i) m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("did not parse"), std::string::npos) << m_->fault();
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kSafeZero);
}

TEST_F(LinkTest, FrozenSensorIsAFault) {
  Claim(CommandMode::kVelocity);
  m_->Cycle();
  emu_->FreezeSensors(true);
  for (int i = 0; i < 10 && !m_->faulted(); ++i) m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("stale sensors"), std::string::npos) << m_->fault();
}

TEST_F(LinkTest, ControllerFaultFlagsAreAFault) {
  m_->Cycle();
  emu_->SetFaultFlags(0x4);
  for (int i = 0; i < 4 && !m_->faulted(); ++i) m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("fault_flags 0x4"), std::string::npos) << m_->fault();
  EXPECT_EQ(State().fault_flags, 0x4u | kDeployFaultFlag);
}

TEST_F(LinkTest, AnotherSenderTakingTheControllerIsAFault) {
  Claim(CommandMode::kVelocity);
  m_->Cycle();
  // A second process claims manual mode on the same port.
  Fd other(::open(slave_path_.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC));
  ASSERT_TRUE(other.valid());
  WireCommand claim;
  claim.mode = CommandMode::kNormalized;
  claim.seq = m_->last_command_seq() + 100;
  ASSERT_TRUE(WriteAll(other.get(), EncodeCommand(claim) + "\n", 0.1, nullptr));
  for (int i = 0; i < 4 && !m_->faulted(); ++i) m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("unexpected control_mode 1"), std::string::npos) << m_->fault();
}

TEST_F(LinkTest, TelemetryTimeoutIsAFault) {
  Claim(CommandMode::kVelocity);
  emu_->Stop();
  m_->Cycle();  // may still take a row in flight
  m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("no telemetry row"), std::string::npos) << m_->fault();
}

TEST_F(LinkTest, HandoffVelocityToManual) {
  Claim(CommandMode::kVelocity);
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
    m_->Cycle();
  }
  // RL: terminal zero, acknowledged.
  ASSERT_TRUE(m_->Write(core::Command::Zero(CommandMode::kVelocity)));
  const std::uint32_t zero_seq = m_->last_command_seq();
  ASSERT_TRUE(CycleUntilAcked(zero_seq));
  // ACT: manual claim (Activate waits for its acknowledgment), then the first nonzero.
  Claim(CommandMode::kNormalized);
  EXPECT_EQ(State().mode, CommandMode::kNormalized);
  ASSERT_TRUE(m_->Write(core::Command{CommandMode::kNormalized, {0.5, 0, 0, 0}, 0}))
      << m_->write_error();
  const std::uint32_t first = m_->last_command_seq();
  ASSERT_TRUE(CycleUntilAcked(first));
  EXPECT_TRUE(m_->fault().empty()) << m_->fault();
  const double handoff = *m_->AckTime(first) - *m_->AckTime(zero_seq);
  std::printf("handoff velocity -> manual: %.1f ms (terminal-zero ack to first-nonzero ack)\n",
              handoff * 1e3);
  EXPECT_GT(handoff, 0.0);
  EXPECT_LT(handoff, 0.25);
  const auto snap = emu_->snapshot();
  EXPECT_EQ(snap.controller.mode, hydraulics::ControlMode::kManual);
  EXPECT_EQ(snap.controller.command, (core::AxisArray{0.5, 0, 0, 0}));
  EXPECT_EQ(snap.malformed_lines, 0u);
  EXPECT_EQ(snap.controller.rejected_count, 0u);
  // The velocity schema is now the wrong one.
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
}

TEST_F(LinkTest, ANewSessionNumbersAboveTheControllersLastSeq) {
  Claim(CommandMode::kVelocity);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(m_->Write(core::Command::Zero(CommandMode::kVelocity)));
    m_->Cycle();
  }
  const std::uint32_t old_seq = m_->last_command_seq();
  m_ = std::make_unique<Stm32Machine>(OpenSerial(slave_path_), params_);
  Claim(CommandMode::kVelocity);
  EXPECT_GT(m_->last_command_seq(), old_seq);
  EXPECT_EQ(emu_->snapshot().controller.rejected_count, 0u);
}

TEST(EmulatorConfig, BadFieldIsNamed) {
  PtyPair p = OpenPty();
  EmulatorConfig c;
  c.sensor_period_s = 0.01;
  try {
    Stm32Emulator e(hydraulics::DefaultMachineParams(), std::move(p.master), c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("sensor_period_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace autodig::deploy
