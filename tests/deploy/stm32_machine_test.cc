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
  // A fresh emulator with `c` (and a fresh Stm32Machine on it).
  void Restart(const EmulatorConfig& c) {
    m_.reset();
    emu_->Stop();
    emu_.reset();
    PtyPair p = OpenPty();
    slave_path_ = p.slave_path;
    keep_slave_ = std::move(p.slave);
    emu_ = std::make_unique<Stm32Emulator>(params_, std::move(p.master), c);
    emu_->Start();
    m_ = std::make_unique<Stm32Machine>(OpenSerial(slave_path_), params_);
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
  EXPECT_EQ(emu_->snapshot().firmware.control_mode, 2u);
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
  // Clamped in the project's signs, sent in the wire's (velocity boom and stick negated), read
  // by the firmware as floats.
  const auto cmd = emu_->snapshot().firmware.command;
  const auto& h = params_.hydraulics.axis;
  EXPECT_FLOAT_EQ(cmd.axis[0], float(h[0].negative.speed_limit));
  EXPECT_FLOAT_EQ(cmd.axis[1], float(-h[1].positive.speed_limit));
  EXPECT_FLOAT_EQ(cmd.axis[3], float(-h[3].positive.speed_limit));  // mirrored swing
}

TEST_F(LinkTest, NonzeroBeforeTheClaimIsRefusedAndNeverSent) {
  m_->Cycle();
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0.02, 0, 0}, 0}));
  EXPECT_NE(m_->write_error().find("Activate"), std::string::npos) << m_->write_error();
  EXPECT_EQ(m_->last_command_seq(), 0u);
  m_->Cycle();
  m_->Cycle();
  EXPECT_EQ(emu_->snapshot().commands_received, 0u);
  EXPECT_EQ(emu_->snapshot().firmware.control_mode, 3u);
  // Of the other mode after a claim: refused, zero sent, safe zero.
  Claim(CommandMode::kVelocity);
  EXPECT_FALSE(m_->Write(core::Command{CommandMode::kNormalized, {0.5, 0, 0, 0}, 0}));
  EXPECT_EQ(m_->lifecycle(), Lifecycle::kSafeZero);
  ASSERT_TRUE(CycleUntilAcked(m_->last_command_seq()));
  const auto snap = emu_->snapshot();
  EXPECT_EQ(snap.firmware.control_mode, 2u);  // only zeros arrived
  EXPECT_EQ(snap.firmware.command.axis, (std::array<float, 4>{0, 0, 0, 0}));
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
  EXPECT_EQ(emu_->snapshot().firmware.command.axis, (std::array<float, 4>{0, 0, 0, 0}));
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
  // The controller times out 300 ms after it took the command; the ack is seen here one row
  // later at most, so on a loaded host `after` may read up to a period (50 ms) short of 0.30.
  const double after = dropped_s - *m_->AckTime(last);
  EXPECT_GT(after, 0.24);
  EXPECT_LT(after, 0.40);
  const core::MachineState s = State();
  EXPECT_TRUE(s.command_timed_out);
  EXPECT_EQ(m_->last_row()->control_mode, 3u);
  // The controller's idle state: fault bit 0x10 and command_timed_out, not a latched fault, and
  // not passed on as a machine fault.
  EXPECT_EQ(m_->last_row()->fault_flags, kFaultCommandTimeout);
  EXPECT_EQ(m_->last_row()->command_timed_out, 1u);
  EXPECT_EQ(s.fault_flags, 0u);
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
  EXPECT_EQ(emu_->snapshot().firmware.valve, (core::AxisArray{0, 0, 0, 0}));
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
  EXPECT_EQ(snap.firmware.control_mode, 1u);
  EXPECT_EQ(snap.firmware.command.axis, (std::array<float, 4>{0.5f, 0, 0, 0}));  // manual: as is
  EXPECT_EQ(snap.malformed_lines, 0u);
  EXPECT_EQ(snap.firmware.invalid_frames, 0u);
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
  EXPECT_EQ(emu_->snapshot().firmware.invalid_frames, 0u);
}

// The wire itself, without Stm32Machine: a command line out, telemetry rows in.
class RawLink {
 public:
  explicit RawLink(const std::string& path) : fd_(OpenSerial(path)), reader_(fd_.get()) {}
  void Send(CommandMode mode, const core::AxisArray& wire) {
    WireCommand w;
    w.mode = mode;
    w.value = wire;
    w.seq = ++seq_;
    ASSERT_TRUE(WriteAll(fd_.get(), EncodeCommand(w) + "\n", 0.1, nullptr));
  }
  // The next telemetry row (the header and a cut first line skipped).
  TelemetryRow Row() {
    std::string line;
    for (int i = 0; i < 20; ++i) {
      if (reader_.ReadLine(&line, 0.5) != LineReader::Result::kLine) continue;
      if (auto r = ParseTelemetry(line, nullptr)) return *r;
    }
    ADD_FAILURE() << "no telemetry row";
    return {};
  }
  // Sends `wire` once per row for `rows` rows; the row before and the last one.
  std::pair<TelemetryRow, TelemetryRow> Hold(CommandMode mode, const core::AxisArray& wire,
                                             int rows) {
    std::string line;  // rows already waiting are old: the first one counted is fresh
    while (reader_.ReadLine(&line, 0.0) == LineReader::Result::kLine) {
    }
    const TelemetryRow first = Row();
    TelemetryRow last = first;
    for (int i = 0; i < rows; ++i) {
      Send(mode, wire);
      last = Row();
    }
    return {first, last};
  }

 private:
  Fd fd_;
  LineReader reader_;
  std::uint32_t seq_ = 0;
};

// Which way each reading moves for a positive value on the wire (STM32-LINK.md sign table):
// +1 the cylinder lengthens / the reported yaw increases, -1 the cylinder shortens.
struct SchemaCase {
  CommandMode mode;
  const char* name;
  core::AxisArray value;     // the positive value sent for each axis
  core::AxisArray expected;  // direction of [boom, stick, bucket] position and yaw
};
const SchemaCase kSchemaCases[] = {
    {CommandMode::kNormalized, "manual", {0.6, 0.6, 0.6, 0.6}, {+1, +1, -1, +1}},
    {CommandMode::kVelocity, "velocity", {0.01, 0.01, 0.02, 0.3}, {-1, -1, -1, +1}},
};

double Reading(const TelemetryRow& r, int axis) {
  return axis < 3 ? r.pos_mm[axis] : UnwrapSwingDeg(r.swing_angle_deg, std::nullopt);
}

TEST_F(LinkTest, EachAxisMovesTheWayTheWireSignTableSaysInBothSchemas) {
  m_.reset();  // the test reads the rows itself
  RawLink link(slave_path_);
  for (const SchemaCase& c : kSchemaCases) {
    SCOPED_TRACE(c.name);
    link.Hold(c.mode, {0, 0, 0, 0}, 2);  // the claim
    for (int a = 0; a < 4; ++a) {
      SCOPED_TRACE(core::kAxisNames[a]);
      core::AxisArray v{0, 0, 0, 0};
      v[a] = c.value[a];
      const auto [before, during] = link.Hold(c.mode, v, 12);
      EXPECT_EQ(during.control_mode, c.mode == CommandMode::kNormalized ? 1u : 2u);
      if (c.mode == CommandMode::kVelocity) {
        // The loop's target in telemetry carries the wire command's sign; pid_out the valve's.
        EXPECT_GT(during.v_ref[a], 0.0);
        EXPECT_EQ(during.pid_out[a] > 0, c.expected[a] * (a == 2 ? -1 : 1) > 0)
            << "pid_out " << during.pid_out[a];
      }
      // Zeros until it has stopped (valve lag, and the encoders refresh at 10 Hz).
      const auto [moving, after] = link.Hold(c.mode, {0, 0, 0, 0}, 6);
      const double moved = Reading(after, a) - Reading(before, a);
      std::printf("%s %s +%g: %+.3f %s\n", c.name, core::kAxisNames[a].data(), c.value[a], moved,
                  a < 3 ? "mm" : "deg");
      EXPECT_GT(moved * c.expected[a], a < 3 ? 0.5 : 1.0) << "moved " << moved;
      // The reported swing angle is the URDF joint: its increase turns the arm to the right,
      // i.e. the emulated machine's yaw (left positive) falls.
      if (a == 3) {
        EXPECT_LT(emu_->snapshot().position[core::kSwing], 0.0);
      }
      for (int b = 0; b < 4; ++b) {
        if (b != a) {
          // Coasting: 0.6 mm on a cylinder; the swing (50 deg/s at full drive, a 0.25-s lag)
          // coasts up to a degree after a manual +0.6 before the next axis starts.
          EXPECT_NEAR(Reading(after, b), Reading(before, b), b == 3 ? 1.0 : 0.6) << b;
        }
      }
    }
  }
  // 1 s at boom_mps = +0.01: the boom cylinder shortens.
  link.Hold(CommandMode::kVelocity, {0, 0, 0, 0}, 1);
  const double truth0 = emu_->snapshot().position[0];
  const auto [before, during] = link.Hold(CommandMode::kVelocity, {0.01, 0, 0, 0}, 20);
  const double truth1 = emu_->snapshot().position[0];
  const auto [moving, after] = link.Hold(CommandMode::kVelocity, {0, 0, 0, 0}, 6);
  const double moved = after.pos_mm[0] - before.pos_mm[0];
  std::printf(
      "1 s at boom_mps +0.01: boom cylinder %+.2f mm in the 20 commanded periods (truth), %+.2f mm "
      "in telemetry until stopped (%.2f -> %.2f mm); v_ref %.3f mm/s, pid_out %.4f, valve %.1f "
      "deg\n",
      (truth1 - truth0) * 1e3, moved, before.pos_mm[0], after.pos_mm[0], during.v_ref[0],
      during.pid_out[0], during.valve_deg[0]);
  EXPECT_LT(moved, -2.0);
  EXPECT_NEAR(during.v_ref[0], 10.0, 1e-3);
}

TEST_F(LinkTest, StateMovesTheInternalWayInBothSchemas) {
  // The project's convention: positive boom / stick lengthen, positive bucket shortens (its
  // encoder decreases), positive swing increases the angle, in both modes.
  const core::AxisArray internal_dir{+1, +1, -1, +1};
  for (const SchemaCase& c : kSchemaCases) {
    SCOPED_TRACE(c.name);
    Claim(c.mode);
    for (int a = 0; a < 4; ++a) {
      SCOPED_TRACE(core::kAxisNames[a]);
      core::AxisArray v{0, 0, 0, 0};
      v[a] = c.value[a];
      emu_->RecordCommands(true);
      const core::MachineState s0 = State();
      for (int i = 0; i < 12; ++i) {
        ASSERT_TRUE(m_->Write(core::Command{c.mode, v, 0})) << m_->write_error();
        m_->Cycle();
      }
      for (int i = 0; i < 6; ++i) {
        ASSERT_TRUE(m_->Write(core::Command::Zero(c.mode)));
        m_->Cycle();
      }
      const core::MachineState s1 = State();
      const double moved = a < 3 ? (s1.cyl_pos_m[a] - s0.cyl_pos_m[a]) * 1e3
                                 : core::RadToDeg(s1.swing_rad - s0.swing_rad);
      EXPECT_GT(moved * internal_dir[a], a < 3 ? 0.5 : 1.0) << "moved " << moved;
      // On the wire: velocity boom and stick negated, the swing mirrored in both schemas.
      const auto cmds = emu_->recorded_commands();
      ASSERT_FALSE(cmds.empty());
      const double sent = cmds.front().value[a];
      const double sign = (c.mode == CommandMode::kVelocity && a < 2) || a == 3 ? -1.0 : 1.0;
      EXPECT_NEAR(sent, sign * c.value[a], 1e-6);
    }
  }
  EXPECT_TRUE(m_->fault().empty()) << m_->fault();
}

TEST_F(LinkTest, TheIdleFlagIsNotAFaultOtherFlagsStillAre) {
  Claim(CommandMode::kVelocity);
  for (int i = 0; i < 10; ++i) m_->Cycle();  // the watchdog: 0x10, command_timed_out
  ASSERT_EQ(m_->last_row()->fault_flags, kFaultCommandTimeout);
  EXPECT_FALSE(m_->faulted()) << m_->fault();
  // A new session starts on the idle state: no fault, and it claims.
  m_ = std::make_unique<Stm32Machine>(OpenSerial(slave_path_), params_);
  m_->Cycle();
  m_->Cycle();
  EXPECT_FALSE(m_->faulted()) << m_->fault();
  EXPECT_EQ(State().fault_flags, 0u);
  EXPECT_TRUE(State().command_timed_out);
  Claim(CommandMode::kVelocity);
  EXPECT_EQ(m_->last_row()->fault_flags, 0u);
  // Any other bit, also next to 0x10, is a fault.
  for (int i = 0; i < 10; ++i) m_->Cycle();
  emu_->SetFaultFlags(0x8);
  for (int i = 0; i < 4 && !m_->faulted(); ++i) m_->Cycle();
  ASSERT_TRUE(m_->faulted());
  EXPECT_NE(m_->fault().find("fault_flags 0x18"), std::string::npos) << m_->fault();
  EXPECT_EQ(State().fault_flags, 0x8u | kDeployFaultFlag);
}

TEST_F(LinkTest, SwingIsUnwrappedFromANegativeStartAndAcrossZero) {
  EmulatorConfig c;
  c.initial_yaw_rad = core::DegToRad(-10.0);  // 10 deg to the right
  Restart(c);
  m_->Cycle();
  m_->Cycle();
  // The controller reports the URDF swing joint (+10 deg to the right); back to yaw -10 deg.
  EXPECT_NEAR(m_->last_row()->swing_angle_deg, 10.0, 1e-3);
  EXPECT_NEAR(core::RadToDeg(State().swing_rad), -10.0, 1e-3);
  Claim(CommandMode::kVelocity);
  double prev = core::RadToDeg(State().swing_rad);
  double max_step = 0;
  bool wrapped_seen = false;
  for (int i = 0; i < 100 && prev < 6.0; ++i) {  // ~7 deg/s
    ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0, 0, 0.3}, 0}));
    m_->Cycle();
    const double deg = core::RadToDeg(State().swing_rad);
    max_step = std::max(max_step, std::abs(deg - prev));
    EXPECT_GE(deg, prev - 1e-3);
    prev = deg;
    const double raw = m_->last_row()->swing_angle_deg;
    EXPECT_GE(raw, 0.0);
    EXPECT_LT(raw, 360.0);
    wrapped_seen |= raw > 180.0;
  }
  EXPECT_TRUE(wrapped_seen);  // the reported angle went through 0 into [350, 360)
  EXPECT_GT(prev, 5.0);
  EXPECT_LT(max_step, 3.0);
  // The truth agrees with the unwrapped angle.
  EXPECT_NEAR(core::RadToDeg(emu_->snapshot().position[core::kSwing]), prev, 2.0);
  // And back below zero.
  for (int i = 0; i < 100 && prev > -6.0; ++i) {
    ASSERT_TRUE(m_->Write(core::Command{CommandMode::kVelocity, {0, 0, 0, -0.3}, 0}));
    m_->Cycle();
    prev = core::RadToDeg(State().swing_rad);
  }
  EXPECT_LT(prev, -5.0);
  EXPECT_LT(m_->last_row()->swing_angle_deg, 20.0);
  EXPECT_GT(m_->last_row()->swing_angle_deg, 5.0);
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
