// Link faults on the emulator over a real pty (no mocks): the deployment side
// (mission::MotionInterface over deploy::Stm32Machine, as autodig-deploy runs them) drives a
// velocity motion stream while the emulator injects one fault. Each test checks that
//  - the machine ends at zero: the deployment side commanded zero (or the controller did so on
//    its own) and the emulated valves are neutral, within the contract's bound, measured on the
//    steady clock from the fault to the control step that left every valve neutral;
//  - the reason is available (the link's fault / stop reason, the interface's fault);
//  - nothing nonzero is sent afterwards without a fresh claim (MotionInterface::Handoff, which
//    is Stm32Machine::Activate's acknowledged all-zero claim), and where the fault is gone a
//    fresh claim recovers.
// The measured times are printed ("[link fault] ...") and recorded as test properties.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>

#include "autodig/core/files.h"
#include "autodig/deploy/stm32_emulator.h"
#include "autodig/deploy/stm32_machine.h"
#include "autodig/mission/motion_interface.h"

namespace autodig::deploy {
namespace {

using core::CommandMode;
using mission::FaultKind;
using mission::SendResult;

constexpr const char* kOwner = "rl_tracker";
// The STM32's command timeout and control period (STM32-LINK.md).
constexpr double kTimeoutS = 0.3;
constexpr double kPeriodS = 0.05;
// Scheduling slack for a loaded test machine on top of the contract's bounds; where the
// controller's own timeout is the mechanism, one period (as LinkTest's watchdog test allows).
constexpr double kSlackS = 0.03;
constexpr double kTimeoutSlackS = 0.05;

const core::Command kMove{CommandMode::kVelocity, {0.0, 0.02, 0.0, 0.0}, 0};

class LinkFaultTest : public ::testing::Test {
 protected:
  void SetUp() override {
    params_ = hydraulics::LoadMachineParams(core::AssetPath("machines/real.yaml"));
    PtyPair p = OpenPty();
    slave_path_ = p.slave_path;
    other_writer_ = std::move(p.slave);  // also a second writer on the port (noise)
    emu_ = std::make_unique<Stm32Emulator>(params_, std::move(p.master));
    emu_->RecordCommands(true);
    emu_->Start();
    link_ = std::make_unique<Stm32Machine>(OpenSerial(slave_path_), params_);
    motion_ = std::make_unique<mission::MotionInterface>(link_.get(), params_);
  }
  void TearDown() override {
    motion_.reset();
    link_.reset();
    emu_->Stop();
  }

  // The fresh claim, then a few periods of motion (the valves open).
  void ArmAndMove() {
    core::MachineState s;
    for (int i = 0; i < 10 && !link_->Read(&s); ++i) link_->WaitRow(0.1);  // the first row
    ASSERT_TRUE(link_->Read(&s)) << "no telemetry";
    std::string why;
    ASSERT_TRUE(motion_->Handoff(kOwner, CommandMode::kVelocity, &why)) << why;
    for (int i = 0; i < 6; ++i) {
      ASSERT_EQ(motion_->Send(kOwner, kMove), SendResult::kSent);
      ASSERT_TRUE(motion_->Cycle()) << motion_->fault().reason;
    }
    ASSERT_TRUE(std::isnan(emu_->snapshot().neutral_since_s)) << "the valves should be open";
  }

  struct Stop {
    double detect_s = NAN;              // when the motion loop stopped (Stm32Machine::Now())
    std::uint32_t last_motion_seq = 0;  // the last nonzero command the loop sent
    int periods = 0;
    std::string how;        // "send refused" / "cycle fault"
    double inject_s = NAN;  // when inject() ran
  };
  // The motion loop (Send, Cycle) with `inject` run before the first period, until the
  // interface stops it (at most max_periods).
  Stop MoveUntilStopped(const std::function<void()>& inject, int max_periods = 30) {
    Stop st;
    st.last_motion_seq = link_->last_command_seq();
    st.inject_s = Stm32Machine::Now();
    inject();
    for (; st.periods < max_periods; ++st.periods) {
      const SendResult r = motion_->Send(kOwner, kMove);
      if (r != SendResult::kSent) {
        st.how = std::string("send refused (") + mission::SendResultName(r) + ")";
        break;
      }
      st.last_motion_seq = link_->last_command_seq();
      if (!motion_->Cycle()) {
        st.how = "cycle fault";
        break;
      }
    }
    st.detect_s = Stm32Machine::Now();
    return st;
  }

  // Waits (not touching the link) until the emulator's valves are all neutral after the fault
  // was injected at `st`.
  Stm32Emulator::Snapshot AwaitNeutral(const Stop& st, double timeout_s = 1.0) {
    const double t0 = Stm32Machine::Now();
    Stm32Emulator::Snapshot s = emu_->snapshot();
    while (Stm32Machine::Now() - t0 < timeout_s) {
      s = emu_->snapshot();
      if (std::isfinite(s.neutral_since_s) && s.neutral_since_s >= st.inject_s - 1e-3) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return s;
  }

  // Prints and records fault -> zero (valves neutral) and fault -> detected; asserts the bound.
  // `fault_s`: the emulator's record of when the fault took effect unless given; `since_s`:
  // the reference of the bound if not the fault (the last command the controller accepted).
  void ReportAndCheck(const char* name, const Stm32Emulator::Snapshot& s, const Stop& st,
                      double bound_s, const char* bound_what, double since_s = NAN,
                      double fault_s = NAN, double slack_s = kSlackS) {
    if (std::isnan(fault_s)) fault_s = s.fault_s;
    ASSERT_TRUE(std::isfinite(fault_s)) << "the emulator did not record the fault";
    ASSERT_TRUE(std::isfinite(s.neutral_since_s)) << "the valves did not return to neutral";
    const double ref = std::isfinite(since_s) ? since_s : fault_s;
    const double to_zero = s.neutral_since_s - ref;
    const double fault_to_zero = s.neutral_since_s - fault_s;
    const double to_detect = st.detect_s - fault_s;
    std::printf(
        "[link fault] %s: fault -> valves neutral %.1f ms%s, fault -> deployment side stopped "
        "%.1f ms (%s after %d periods); bound %.0f ms (%s)\n",
        name, fault_to_zero * 1e3,
        std::isfinite(since_s) ? (" (last accepted command -> neutral " +
                                  std::to_string(std::lround(to_zero * 1e3)) + " ms)")
                                     .c_str()
                               : "",
        to_detect * 1e3, st.how.c_str(), st.periods, bound_s * 1e3, bound_what);
    RecordProperty("fault_to_zero_ms", std::to_string(fault_to_zero * 1e3));
    RecordProperty("fault_to_detect_ms", std::to_string(to_detect * 1e3));
    EXPECT_GE(fault_to_zero, -kPeriodS - 1e-3);
    EXPECT_LE(to_zero, bound_s + slack_s) << bound_what;
  }

  // After the stop: no nonzero command goes out, through either layer, and none reached the
  // controller after the last one the loop sent before it stopped.
  void ExpectNoMotionWithoutAClaim(const Stop& st) {
    EXPECT_FALSE(motion_->owned());
    EXPECT_EQ(motion_->Send(kOwner, kMove), SendResult::kNoAuthority);
    EXPECT_FALSE(link_->Write(kMove));
    EXPECT_FALSE(link_->write_error().empty());
    for (int i = 0; i < 3; ++i) link_->WaitRow(0.06);
    for (const WireCommand& c : emu_->recorded_commands()) {
      if (static_cast<std::int32_t>(c.seq - st.last_motion_seq) > 0) {
        EXPECT_TRUE(c.IsZero()) << "seq " << c.seq << " after the stop";
      }
    }
  }

  // The fault removed (and a latched one cleared by the operator): a fresh claim moves again.
  void ExpectAFreshClaimRecovers() {
    std::string why;
    if (link_->faulted()) {
      EXPECT_FALSE(motion_->Handoff(kOwner, CommandMode::kVelocity, &why));
      std::string act;
      EXPECT_FALSE(link_->Activate(CommandMode::kVelocity, &act));
      EXPECT_NE(act.find("a fault is latched"), std::string::npos) << act;
      link_->ClearFault();
    }
    ASSERT_TRUE(motion_->Handoff(kOwner, CommandMode::kVelocity, &why)) << why;
    for (int i = 0; i < 4; ++i) {
      ASSERT_EQ(motion_->Send(kOwner, kMove), SendResult::kSent);
      ASSERT_TRUE(motion_->Cycle()) << motion_->fault().reason;
    }
    EXPECT_EQ(emu_->snapshot().firmware.control_mode, 2u);
  }

  hydraulics::MachineParams params_;
  std::string slave_path_;
  Fd other_writer_;
  std::unique_ptr<Stm32Emulator> emu_;
  std::unique_ptr<Stm32Machine> link_;
  std::unique_ptr<mission::MotionInterface> motion_;
};

// (a) The port vanishes mid-motion: the client's reads hang up; nothing can be sent, so the
// zero is the controller's own, 300 ms after the last command it accepted.
TEST_F(LinkFaultTest, PortVanishesMidMotion) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] { emu_->Disconnect(); });
  EXPECT_EQ(st.how, "cycle fault");
  EXPECT_LE(st.periods, 2);
  ASSERT_TRUE(link_->faulted());
  EXPECT_NE(link_->fault().find("link: the serial port closed (hang-up)"), std::string::npos)
      << link_->fault();
  EXPECT_EQ(motion_->fault().kind, FaultKind::kMachineFault) << motion_->fault().reason;
  const auto s = AwaitNeutral(st);
  EXPECT_FALSE(s.linked);
  // The controller's watchdog: 300 ms after the last accepted command, noticed at its next
  // 50-ms control step.
  ReportAndCheck("port vanishes", s, st, kTimeoutS + kPeriodS,
                 "the controller's 300-ms command timeout at its 50-ms control step",
                 s.last_accepted_s, NAN, kTimeoutSlackS);
  EXPECT_EQ(s.firmware.control_mode, 3u);
  EXPECT_FALSE(link_->Write(kMove));
  EXPECT_NE(link_->write_error().find("serial port closed"), std::string::npos)
      << link_->write_error();
  std::string why;
  EXPECT_FALSE(motion_->Handoff(kOwner, CommandMode::kVelocity, &why));
  link_->ClearFault();
  EXPECT_FALSE(link_->Activate(CommandMode::kVelocity, &why));  // nobody on the wire
  for (const WireCommand& c : emu_->recorded_commands())
    EXPECT_LE(c.seq, st.last_motion_seq) << "nothing can arrive after the port vanished";
}

// (b) Telemetry stalls: the controller keeps the port open and takes commands but sends no
// rows. The link faults after row_timeout_s (250 ms) and sends the zero; the valves close at
// the controller's next step.
TEST_F(LinkFaultTest, TelemetryStall) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] { emu_->StallTelemetry(true); });
  ASSERT_TRUE(link_->faulted());
  EXPECT_NE(link_->fault().find("no telemetry row for 250 ms"), std::string::npos)
      << link_->fault();
  EXPECT_EQ(motion_->fault().kind, FaultKind::kMachineFault) << motion_->fault().reason;
  const auto s = AwaitNeutral(st);
  ReportAndCheck("telemetry stall", s, st, kTimeoutS, "the 300-ms watchdog");
  // The zero went out and the controller took it (before its own timeout).
  const auto cmds = emu_->recorded_commands();
  ASSERT_FALSE(cmds.empty());
  EXPECT_TRUE(cmds.back().IsZero());
  EXPECT_GT(cmds.back().seq, st.last_motion_seq);
  ExpectNoMotionWithoutAClaim(st);
  emu_->StallTelemetry(false);
  ExpectAFreshClaimRecovers();
}

std::string Garbage(std::uint64_t seed) {
  // Three lines of random bytes (NUL, 0xff, commas ... but no newline), each shorter than the
  // firmware's 383-byte frame, then one without a newline (it runs into the next line).
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255), len(20, 120);
  std::string g;
  for (int line = 0; line < 4; ++line) {
    for (int i = len(rng); i > 0; --i) {
      char c = char(byte(rng));
      g += c == '\n' ? 'x' : c;
    }
    if (line < 3) g += '\n';
  }
  return g;
}

// (c) A burst of garbage bytes on the telemetry line.
TEST_F(LinkFaultTest, GarbageBurstOnTheTelemetryLine) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] { emu_->InjectBytes(Garbage(7)); });
  ASSERT_TRUE(link_->faulted());
  EXPECT_NE(link_->fault().find("telemetry row did not parse"), std::string::npos)
      << link_->fault();
  const auto s = AwaitNeutral(st);
  ReportAndCheck("garbage on the telemetry line", s, st, kTimeoutS, "the 300-ms watchdog");
  ExpectNoMotionWithoutAClaim(st);
  ExpectAFreshClaimRecovers();
}

// (c) ... and on the command line (another writer on the port): the controller rejects the
// malformed frames and drops to safe zero itself; the link sees control_mode 3 and stops.
TEST_F(LinkFaultTest, GarbageBurstOnTheCommandLine) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] {
    const std::string g = Garbage(11) + "\n";
    ASSERT_TRUE(WriteAll(other_writer_.get(), g, 0.1, nullptr));
  });
  EXPECT_FALSE(link_->faulted()) << link_->fault();  // the controller's own safe zero
  EXPECT_NE(link_->stop_reason().find("the controller dropped to safe zero on its own"),
            std::string::npos)
      << link_->stop_reason();
  EXPECT_EQ(motion_->fault().kind, FaultKind::kLifecycle) << motion_->fault().reason;
  EXPECT_NE(motion_->fault().reason.find("safe_zero"), std::string::npos);
  const auto s = AwaitNeutral(st);
  EXPECT_GT(s.firmware.parse_failures, 0u);
  ReportAndCheck("garbage on the command line", s, st, kTimeoutS, "the 300-ms watchdog", NAN,
                 st.inject_s);
  ExpectNoMotionWithoutAClaim(st);
  EXPECT_NE(link_->write_error().find("safe zero: the controller dropped"), std::string::npos)
      << link_->write_error();
  ExpectAFreshClaimRecovers();
}

// (d) A row arrives late, behind a newer one (an old control_seq): a fault, and the old row is
// not taken into the state.
TEST_F(LinkFaultTest, LateOutOfOrderRow) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] { emu_->DelayNextRow(1); });
  ASSERT_TRUE(link_->faulted());
  EXPECT_NE(link_->fault().find("a late or out-of-order row: control_seq "), std::string::npos)
      << link_->fault();
  EXPECT_EQ(link_->old_rows(), 1u);
  const auto s = AwaitNeutral(st);
  ReportAndCheck("late / out-of-order row", s, st, kTimeoutS, "the 300-ms watchdog");
  ASSERT_TRUE(link_->last_row());
  const std::uint32_t newest = link_->last_row()->control_seq;
  ExpectNoMotionWithoutAClaim(st);
  EXPECT_GT(link_->last_row()->control_seq, newest);  // newer rows are still taken in
  ExpectAFreshClaimRecovers();
}

// (e) The STM32 reboots: its outputs go neutral at once, its sequence numbers (and the IMU's
// swing angle) restart from zero and it sends its header again. The link latches the reboot.
TEST_F(LinkFaultTest, ControllerReboots) {
  ArmAndMove();
  const std::uint32_t seq_before = link_->last_row()->control_seq;
  const Stop st = MoveUntilStopped([&] { emu_->Reboot(0.1); });
  ASSERT_TRUE(link_->faulted());
  EXPECT_NE(link_->fault().find("the controller rebooted"), std::string::npos) << link_->fault();
  const auto s = AwaitNeutral(st);
  EXPECT_EQ(s.boots, 2u);
  ReportAndCheck("controller reboot", s, st, kTimeoutS, "the 300-ms watchdog");
  ExpectNoMotionWithoutAClaim(st);
  // The new boot's rows are taken in (sequence restarted), the machine is in safe zero.
  ASSERT_TRUE(link_->last_row());
  EXPECT_LT(link_->last_row()->control_seq, seq_before);
  EXPECT_EQ(link_->last_row()->control_mode, 3u);
  ExpectAFreshClaimRecovers();
}

// (f) The controller drops to safe zero on its own, because of its 300-ms command timeout: the
// commands stop reaching it (a broken TX wire) while its telemetry goes on.
TEST_F(LinkFaultTest, ControllerCommandTimeoutCommandsLost) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] { emu_->DropCommands(true); });
  EXPECT_FALSE(link_->faulted()) << link_->fault();
  EXPECT_NE(link_->stop_reason().find("the controller dropped to safe zero on its own"),
            std::string::npos)
      << link_->stop_reason();
  EXPECT_NE(link_->stop_reason().find("command_timed_out 1"), std::string::npos)
      << link_->stop_reason();
  EXPECT_EQ(motion_->fault().kind, FaultKind::kLifecycle) << motion_->fault().reason;
  const auto s = AwaitNeutral(st);
  ReportAndCheck("controller command timeout (commands lost)", s, st, kTimeoutS + kPeriodS,
                 "the controller's 300-ms command timeout at its 50-ms control step",
                 s.last_accepted_s, NAN, kTimeoutSlackS);
  ExpectNoMotionWithoutAClaim(st);
  emu_->DropCommands(false);
  ExpectAFreshClaimRecovers();
}

// (f) ... because the deployment loop itself stalled for longer than the timeout (a hiccup of
// the Jetson): the next command must not be a nonzero one sent into the controller's safe zero.
TEST_F(LinkFaultTest, ControllerCommandTimeoutDeploymentLoopStalled) {
  ArmAndMove();
  const std::uint32_t rejected_before = emu_->snapshot().firmware.invalid_frames;
  const Stop st =
      MoveUntilStopped([&] { std::this_thread::sleep_for(std::chrono::milliseconds(420)); });
  EXPECT_EQ(st.periods, 0);
  EXPECT_EQ(st.how, "send refused (machine_refused)");
  EXPECT_FALSE(link_->faulted()) << link_->fault();
  // Either the row reporting safe zero was already there, or the timeout is known from the clock.
  const bool row_seen =
      link_->stop_reason().find("dropped to safe zero on its own") != std::string::npos;
  const bool timed = link_->stop_reason().find("no command sent for") != std::string::npos;
  EXPECT_TRUE(row_seen || timed) << link_->stop_reason();
  EXPECT_EQ(motion_->fault().kind, FaultKind::kRefused) << motion_->fault().reason;
  const auto s = AwaitNeutral(st);
  ReportAndCheck("deployment loop stalled past the command timeout", s, st, kTimeoutS + kPeriodS,
                 "the controller's 300-ms command timeout at its 50-ms control step",
                 s.last_accepted_s, st.inject_s, kTimeoutSlackS);
  ExpectNoMotionWithoutAClaim(st);
  // Nothing nonzero reached the timed-out controller (it would have rejected it).
  EXPECT_EQ(emu_->snapshot().firmware.invalid_frames, rejected_before);
  ExpectAFreshClaimRecovers();
}

// (f) ... or a reported safe / zero state: the controller leaves its mode by itself
// (control_mode 3, command_timed_out 1, fault bit 0x10: its idle state, not a hardware fault).
TEST_F(LinkFaultTest, ControllerReportsSafeZeroOnItsOwn) {
  ArmAndMove();
  const Stop st = MoveUntilStopped([&] { emu_->DropToSafeZero(); });
  EXPECT_FALSE(link_->faulted()) << link_->fault();
  EXPECT_NE(link_->stop_reason().find("the controller dropped to safe zero on its own"),
            std::string::npos)
      << link_->stop_reason();
  EXPECT_EQ(motion_->fault().kind, FaultKind::kLifecycle) << motion_->fault().reason;
  EXPECT_NE(motion_->fault().reason.find("lifecycle safe_zero"), std::string::npos)
      << motion_->fault().reason;
  const auto s = AwaitNeutral(st);
  ReportAndCheck("controller reports safe zero", s, st, kTimeoutS, "the 300-ms watchdog");
  ExpectNoMotionWithoutAClaim(st);
  ExpectAFreshClaimRecovers();
}

}  // namespace
}  // namespace autodig::deploy
