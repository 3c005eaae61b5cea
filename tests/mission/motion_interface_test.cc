// mission::MotionInterface on the kinematic test double with its STM32 link model
// (fake_machine.h): handoff order on the wire, acknowledgment timing, shared limits, watchdog,
// faults and bounded waits.
#include "autodig/mission/motion_interface.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <new>

#include "autodig/core/config.h"
#include "autodig/hydraulics/machine_params.h"
#include "fake_machine.h"

// Allocation counter for the "does not allocate" contract of Send() and Cycle(): the global
// operator new of this test binary counts while enabled (malloc/free underneath; GCC cannot see
// that the pair matches).
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_count_allocations{false};
}  // namespace
void* operator new(std::size_t n) {
  if (g_count_allocations.load(std::memory_order_relaxed)) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace autodig::mission {
namespace {

using core::CommandMode;
using Frame = testing::FakeMachine::Frame;

constexpr double kPeriod = 0.05;
// The injected monotonic clock runs on the fake's time with an offset, so that agreement
// between the two clocks is not an accident of both starting at zero.
constexpr double kClockOffset = 1000.0;

core::Command Cmd(CommandMode mode, core::AxisArray v) { return core::Command{mode, v, 0}; }

class MotionInterfaceTest : public ::testing::Test {
 protected:
  MotionInterfaceTest()
      : params_(hydraulics::DefaultMachineParams()), linkage_(params_.linkage), m_(linkage_) {}

  // Creates the interface (after the test has configured the fake and the config).
  MotionInterface& Mi() {
    if (!mi_)
      mi_ = std::make_unique<MotionInterface>(&m_, params_, cfg_,
                                              [this] { return m_.time() + kClockOffset; });
    return *mi_;
  }
  // `n` periods of Send(owner, value) + Cycle; false at the first one that fails.
  bool Drive(const char* owner, CommandMode mode, core::AxisArray v, int n) {
    for (int k = 0; k < n; ++k) {
      if (Mi().Send(owner, Cmd(mode, v)) != SendResult::kSent) return false;
      if (!Mi().Cycle()) return false;
    }
    return true;
  }
  // An owner in normalized mode that has moved the machine (a handoff from it has an outgoing
  // terminal zero).
  void StartWithAct() {
    ASSERT_TRUE(Mi().Handoff("act", CommandMode::kNormalized));
    ASSERT_TRUE(Drive("act", CommandMode::kNormalized, {0.4, -0.3, 0.2, 0.0}, 5));
  }
  int Index(std::uint32_t seq) const {
    for (std::size_t i = 0; i < m_.wire.size(); ++i)
      if (m_.wire[i].cmd.seq == seq) return int(i);
    return -1;
  }

  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  testing::FakeMachine m_;
  MotionInterfaceConfig cfg_;
  std::unique_ptr<MotionInterface> mi_;
};

// The wire invariant of STM32-LINK.md: no nonzero frame of a mode is written before the latest
// claim of that mode was acknowledged (and the claim must exist).
void ExpectNoNonzeroBeforeClaimAck(const std::vector<Frame>& wire) {
  const Frame* claim = nullptr;
  for (const Frame& f : wire) {
    if (f.claim) {
      claim = &f;
      continue;
    }
    if (f.cmd.IsZero()) continue;
    ASSERT_NE(claim, nullptr) << "nonzero seq " << f.cmd.seq << " before any claim";
    EXPECT_EQ(f.cmd.mode, claim->cmd.mode) << "seq " << f.cmd.seq;
    ASSERT_FALSE(std::isnan(claim->acked_s)) << "claim seq " << claim->cmd.seq << " never acked";
    EXPECT_GE(f.written_s, claim->acked_s - 1e-12) << "nonzero seq " << f.cmd.seq;
  }
}

TEST_F(MotionInterfaceTest, HandoffOrderOnTheWireIsZeroAckedThenClaimThenNonzero) {
  m_.ack_latency = 2;
  StartWithAct();
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  ASSERT_TRUE(Drive("rl", CommandMode::kVelocity, {0.01, 0.0, -0.01, 0.1}, 6));
  ExpectNoNonzeroBeforeClaimAck(m_.wire);

  ASSERT_EQ(Mi().handoffs().size(), 2u);
  const HandoffReport& r = Mi().handoffs()[1];
  ASSERT_TRUE(r.ok) << r.error;
  EXPECT_EQ(r.from, "act");
  EXPECT_EQ(r.to, "rl");
  EXPECT_EQ(r.from_mode, CommandMode::kNormalized);
  EXPECT_TRUE(r.terminal_zero);
  const int z = Index(r.zero_seq), c = Index(r.claim_seq), n = Index(r.first_nonzero_seq);
  ASSERT_GE(z, 0);
  ASSERT_GT(c, z);
  ASSERT_GT(n, c);
  // The terminal zero follows the outgoing owner's last nonzero and is of its mode.
  EXPECT_EQ(m_.wire[z].cmd.mode, CommandMode::kNormalized);
  EXPECT_TRUE(m_.wire[z].cmd.IsZero());
  EXPECT_FALSE(m_.wire[z - 1].cmd.IsZero());
  // Between it and the claim: only zeros of the old mode; the claim after the zero's ack.
  for (int i = z; i < c; ++i) {
    EXPECT_TRUE(m_.wire[i].cmd.IsZero());
    EXPECT_EQ(m_.wire[i].cmd.mode, CommandMode::kNormalized);
  }
  EXPECT_TRUE(m_.wire[c].claim);
  EXPECT_EQ(m_.wire[c].cmd.mode, CommandMode::kVelocity);
  EXPECT_GE(m_.wire[c].written_s, m_.wire[z].acked_s);
  // Between the claim and the first nonzero: only zeros of the new mode; the nonzero after the
  // claim's ack.
  for (int i = c + 1; i < n; ++i) {
    EXPECT_TRUE(m_.wire[i].cmd.IsZero());
    EXPECT_EQ(m_.wire[i].cmd.mode, CommandMode::kVelocity);
  }
  EXPECT_GE(m_.wire[n].written_s, m_.wire[c].acked_s);
  // The report's ack times are the fake's.
  EXPECT_DOUBLE_EQ(r.zero_ack.machine_s, m_.wire[z].acked_s);
  EXPECT_DOUBLE_EQ(r.claim_ack.machine_s, m_.wire[c].acked_s);
  EXPECT_DOUBLE_EQ(r.first_nonzero_ack.machine_s, m_.wire[n].acked_s);
}

// With an ack latency of L periods the claim takes L periods to be acknowledged and the first
// nonzero another L: handoff time = 2 L periods (the paper's RL -> ACT median, 200 ms, is
// L = 2 at 20 Hz). Both clocks measure it.
TEST_F(MotionInterfaceTest, MeasuredHandoffTimeEqualsTheInjectedLatency) {
  for (int latency : {1, 2, 3, 5}) {
    SCOPED_TRACE(latency);
    testing::FakeMachine m(linkage_);
    m.ack_latency = latency;
    MotionInterface mi(&m, params_, cfg_, [&m] { return m.time() + kClockOffset; });
    ASSERT_TRUE(mi.Handoff("act", CommandMode::kNormalized));
    for (int k = 0; k < 4; ++k) {
      ASSERT_EQ(mi.Send("act", Cmd(CommandMode::kNormalized, {0.5, 0, 0, 0})), SendResult::kSent);
      ASSERT_TRUE(mi.Cycle());
    }
    const double t_zero_written = m.time();
    ASSERT_TRUE(mi.Handoff("rl", CommandMode::kVelocity));
    for (int k = 0; k < 2 * latency + 2; ++k) {
      ASSERT_EQ(mi.Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})), SendResult::kSent);
      ASSERT_TRUE(mi.Cycle());
    }
    const HandoffReport& r = mi.handoffs().back();
    ASSERT_TRUE(r.complete());
    EXPECT_EQ(r.zero_wait_periods, latency);
    EXPECT_EQ(r.claim_wait_periods, latency);
    EXPECT_NEAR(r.zero_ack.machine_s - t_zero_written, latency * kPeriod, 1e-9);
    EXPECT_NEAR(r.claim_ack.machine_s - r.zero_ack.machine_s, latency * kPeriod, 1e-9);
    EXPECT_NEAR(r.handoff_s(), 2 * latency * kPeriod, 1e-9);
    EXPECT_NEAR(r.handoff_monotonic_s(), 2 * latency * kPeriod, 1e-9);
    EXPECT_NEAR(r.zero_ack.monotonic_s - r.zero_ack.machine_s, kClockOffset, 1e-9);
    ExpectNoNonzeroBeforeClaimAck(m.wire);
  }
}

TEST_F(MotionInterfaceTest, LeadingZerosOfTheNewOwnerCountInTheHandoffTime) {
  m_.ack_latency = 2;
  StartWithAct();
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  ASSERT_TRUE(Drive("rl", CommandMode::kVelocity, {0, 0, 0, 0}, 3));
  EXPECT_FALSE(std::isfinite(Mi().handoffs().back().handoff_s()));  // no nonzero yet
  ASSERT_TRUE(Drive("rl", CommandMode::kVelocity, {0.0, 0.02, 0, 0}, 3));
  EXPECT_NEAR(Mi().handoffs().back().handoff_s(), (2 * 2 + 3) * kPeriod, 1e-9);
}

TEST_F(MotionInterfaceTest, FirstClaimFromAnInactiveMachineHasNoTerminalZero) {
  m_.ack_latency = 1;
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  const HandoffReport& r = Mi().handoffs()[0];
  EXPECT_TRUE(r.ok);
  EXPECT_FALSE(r.terminal_zero);
  EXPECT_TRUE(r.from.empty());
  EXPECT_TRUE(r.claim_ack.seen());
  ASSERT_EQ(m_.wire.size(), 1u);
  EXPECT_TRUE(m_.wire[0].claim);
  ASSERT_TRUE(Drive("rl", CommandMode::kVelocity, {0.01, 0, 0, 0}, 2));
  EXPECT_TRUE(Mi().handoffs()[0].first_nonzero_ack.seen());
  EXPECT_FALSE(Mi().handoffs()[0].complete());  // no outgoing zero: no handoff time
}

TEST_F(MotionInterfaceTest, NonFiniteCommandSendsZeroAndRevokes) {
  for (double bad : {std::nan(""), std::numeric_limits<double>::infinity(),
                     -std::numeric_limits<double>::infinity()}) {
    testing::FakeMachine m(linkage_);
    MotionInterface mi(&m, params_);
    ASSERT_TRUE(mi.Handoff("act", CommandMode::kNormalized));
    ASSERT_EQ(mi.Send("act", Cmd(CommandMode::kNormalized, {0.5, 0.5, 0, 0})), SendResult::kSent);
    ASSERT_TRUE(mi.Cycle());
    ASSERT_EQ(mi.Send("act", Cmd(CommandMode::kNormalized, {0.5, bad, 0, 0})),
              SendResult::kNonFinite);
    // A zero went out instead, the controller holds zero in safe zero, nobody owns it.
    ASSERT_FALSE(m.wire.empty());
    EXPECT_TRUE(m.wire.back().cmd.IsZero());
    EXPECT_FALSE(m.wire.back().claim);
    for (const Frame& f : m.wire)
      for (double v : f.cmd.value) EXPECT_TRUE(std::isfinite(v));
    EXPECT_EQ(m.controller_lifecycle(), core::Lifecycle::kSafeZero);
    EXPECT_EQ(m.held(), (core::AxisArray{0, 0, 0, 0}));
    EXPECT_FALSE(mi.owned());
    EXPECT_EQ(mi.fault().kind, FaultKind::kNonFinite);
    EXPECT_EQ(mi.fault().owner, "act");
    EXPECT_NE(mi.fault().reason.find("stick"), std::string::npos) << mi.fault().reason;
    // Authority is gone: the owner's next command is refused and nothing is written.
    const std::size_t n = m.wire.size();
    EXPECT_EQ(mi.Send("act", Cmd(CommandMode::kNormalized, {0.5, 0, 0, 0})),
              SendResult::kNoAuthority);
    EXPECT_EQ(m.wire.size(), n);
    const core::AxisArray pos = m.pos();
    mi.Cycle();
    EXPECT_EQ(m.pos(), pos);
  }
}

TEST_F(MotionInterfaceTest, WatchdogZerosAndRevokesAfterTheConfiguredSilence) {
  for (double watchdog : {0.3, 0.1}) {
    SCOPED_TRACE(watchdog);
    testing::FakeMachine m(linkage_);
    m.command_timeout_s = 10.0;  // the interface, not the controller, must notice
    MotionInterfaceConfig cfg;
    cfg.watchdog_s = watchdog;
    MotionInterface mi(&m, params_, cfg);
    ASSERT_TRUE(mi.Handoff("rl", CommandMode::kVelocity));
    ASSERT_EQ(mi.Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})), SendResult::kSent);
    const double t_send = m.time();
    int ok_cycles = 0;
    while (mi.Cycle() && ok_cycles < 100) ++ok_cycles;
    EXPECT_EQ(ok_cycles, int(std::lround(watchdog / kPeriod)) - 1);
    EXPECT_NEAR(m.time() - t_send, watchdog, 1e-9);
    EXPECT_EQ(mi.fault().kind, FaultKind::kWatchdog);
    EXPECT_NE(mi.fault().reason.find("watchdog_s"), std::string::npos) << mi.fault().reason;
    EXPECT_TRUE(m.wire.back().cmd.IsZero());
    EXPECT_EQ(m.controller_lifecycle(), core::Lifecycle::kSafeZero);
    EXPECT_FALSE(mi.owned());
  }
}

TEST_F(MotionInterfaceTest, ZeroCommandsFeedTheWatchdog) {
  m_.command_timeout_s = 10.0;
  ASSERT_TRUE(Mi().Handoff("act", CommandMode::kNormalized));
  EXPECT_TRUE(Drive("act", CommandMode::kNormalized, {0, 0, 0, 0}, 40));
  EXPECT_TRUE(Mi().owned());
  EXPECT_EQ(Mi().fault_count(), 0);
}

TEST_F(MotionInterfaceTest, SendByAnotherOwnerOrInAnotherModeIsRefusedAndWritesNothing) {
  EXPECT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})),
            SendResult::kNoAuthority);
  EXPECT_TRUE(m_.wire.empty());
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  const std::size_t n = m_.wire.size();
  EXPECT_EQ(Mi().Send("act", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})),
            SendResult::kWrongOwner);
  EXPECT_EQ(Mi().Send("rl", Cmd(CommandMode::kNormalized, {0.5, 0, 0, 0})), SendResult::kWrongMode);
  EXPECT_EQ(m_.wire.size(), n);
  // The owner keeps authority and its own commands go through.
  EXPECT_TRUE(Mi().owned());
  EXPECT_EQ(Mi().owner(), "rl");
  EXPECT_EQ(Mi().fault_count(), 0);
  EXPECT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})), SendResult::kSent);
  EXPECT_EQ(m_.wire.size(), n + 1);
  // After a handoff the outgoing owner is refused.
  ASSERT_TRUE(Mi().Cycle());
  ASSERT_TRUE(Mi().Handoff("act", CommandMode::kNormalized));
  EXPECT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})), SendResult::kWrongOwner);
}

TEST_F(MotionInterfaceTest, LimitsClampBothCommandPaths) {
  ASSERT_TRUE(Mi().Handoff("act", CommandMode::kNormalized));
  ASSERT_EQ(Mi().Send("act", Cmd(CommandMode::kNormalized, {1.7, -3.0, 0.5, -1.0})),
            SendResult::kSent);
  EXPECT_EQ(m_.log.back().value, (core::AxisArray{1.0, -1.0, 0.5, -1.0}));
  EXPECT_EQ(Mi().clamped_count(), 1);
  ASSERT_TRUE(Mi().Cycle());
  ASSERT_EQ(Mi().Send("act", Cmd(CommandMode::kNormalized, {0.9, -0.9, 0.0, 1.0})),
            SendResult::kSent);
  EXPECT_EQ(m_.log.back().value, (core::AxisArray{0.9, -0.9, 0.0, 1.0}));
  EXPECT_EQ(Mi().clamped_count(), 1);
  ASSERT_TRUE(Mi().Cycle());

  // Velocity: per axis and direction, the machine's speed limits (boom 35.1 mm/s extending,
  // 18.5 retracting in the paper).
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  const auto& ax = params_.hydraulics.axis;
  ASSERT_NE(ax[0].positive.speed_limit, ax[0].negative.speed_limit);
  ASSERT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {1.0, -1.0, 1.0, -5.0})),
            SendResult::kSent);
  EXPECT_EQ(m_.log.back().value,
            (core::AxisArray{ax[0].positive.speed_limit, -ax[1].negative.speed_limit,
                             ax[2].positive.speed_limit, -ax[3].negative.speed_limit}));
  ASSERT_TRUE(Mi().Cycle());
  ASSERT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {-1.0, 1.0, -1.0, 5.0})),
            SendResult::kSent);
  EXPECT_EQ(m_.log.back().value,
            (core::AxisArray{-ax[0].negative.speed_limit, ax[1].positive.speed_limit,
                             -ax[2].negative.speed_limit, ax[3].positive.speed_limit}));
  const core::AxisArray inside{0.5 * ax[0].positive.speed_limit, -0.5 * ax[1].negative.speed_limit,
                               0.0, 0.1};
  ASSERT_TRUE(Mi().Cycle());
  ASSERT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, inside)), SendResult::kSent);
  EXPECT_EQ(m_.log.back().value, inside);
  EXPECT_EQ(Mi().clamped_count(), 3);
}

TEST_F(MotionInterfaceTest, TerminalZeroNeverAcknowledgedFailsCleanlyWithinTheBound) {
  m_.ack_latency = 1;
  StartWithAct();
  m_.drop = [](const Frame&) { return true; };  // the link stops delivering
  m_.command_timeout_s = 100.0;                 // keep the controller from noticing first
  const double t0 = m_.time();
  std::string why;
  EXPECT_FALSE(Mi().Handoff("rl", CommandMode::kVelocity, &why));
  const int bound = int(std::ceil(cfg_.zero_ack_timeout_s / kPeriod - 1e-9));
  EXPECT_NEAR(m_.time() - t0, bound * kPeriod, 1e-9);
  const HandoffReport& r = Mi().handoffs().back();
  EXPECT_FALSE(r.ok);
  EXPECT_EQ(r.zero_wait_periods, bound);
  EXPECT_NE(why.find("terminal zero"), std::string::npos) << why;
  EXPECT_NE(why.find("not acknowledged"), std::string::npos) << why;
  EXPECT_FALSE(r.error.empty());
  EXPECT_EQ(r.claim_seq, 0u);  // never claimed
  for (const Frame& f : m_.wire) EXPECT_TRUE(f.cmd.mode == CommandMode::kNormalized);
  EXPECT_EQ(m_.controller_lifecycle(), core::Lifecycle::kSafeZero);
  EXPECT_FALSE(Mi().owned());
  EXPECT_EQ(Mi().fault().kind, FaultKind::kHandoffFailed);
  EXPECT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})),
            SendResult::kNoAuthority);
}

TEST_F(MotionInterfaceTest, ClaimNeverAcknowledgedFailsCleanlyAndNothingNonzeroIsWritten) {
  m_.ack_latency = 2;
  cfg_.claim_ack_timeout_s = 0.4;
  StartWithAct();
  // Every velocity frame is lost: the old mode's zero is acknowledged, the claim never.
  m_.drop = [](const Frame& f) { return f.cmd.mode == CommandMode::kVelocity; };
  m_.command_timeout_s = 100.0;
  std::string why;
  EXPECT_FALSE(Mi().Handoff("rl", CommandMode::kVelocity, &why));
  const HandoffReport& r = Mi().handoffs().back();
  EXPECT_TRUE(r.zero_ack.seen());
  EXPECT_FALSE(r.claim_ack.seen());
  EXPECT_EQ(r.claim_wait_periods, 8);
  EXPECT_NE(why.find("mode claim"), std::string::npos) << why;
  for (const Frame& f : m_.wire) {
    if (f.cmd.mode == CommandMode::kVelocity) {
      EXPECT_TRUE(f.cmd.IsZero());
    }
  }
  EXPECT_EQ(m_.controller_lifecycle(), core::Lifecycle::kSafeZero);
  EXPECT_EQ(Mi().Send("rl", Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0})),
            SendResult::kNoAuthority);
  // A later handoff on a working link recovers from safe zero.
  m_.drop = nullptr;
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity, &why)) << why;
  EXPECT_FALSE(Mi().handoffs().back().terminal_zero);  // the machine was in safe zero
  EXPECT_TRUE(Drive("rl", CommandMode::kVelocity, {0.01, 0, 0, 0}, 5));
  ExpectNoNonzeroBeforeClaimAck(m_.wire);
}

TEST_F(MotionInterfaceTest, RefusedClaimFailsWithTheMachinesReason) {
  StartWithAct();
  m_.refuse_activate = true;
  std::string why;
  EXPECT_FALSE(Mi().Handoff("rl", CommandMode::kVelocity, &why));
  EXPECT_NE(why.find("the fake refuses activation"), std::string::npos) << why;
  EXPECT_EQ(m_.controller_lifecycle(), core::Lifecycle::kSafeZero);
}

TEST_F(MotionInterfaceTest, ASingleDroppedAckIsCoveredByTheNextZero) {
  m_.ack_latency = 2;
  StartWithAct();
  // Lose exactly the terminal zero (the next frame).
  const std::uint32_t lost = m_.last_command_seq() + 1;
  m_.drop = [lost](const Frame& f) { return f.cmd.seq == lost; };
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  const HandoffReport& r = Mi().handoffs().back();
  EXPECT_EQ(r.zero_seq, lost);
  EXPECT_EQ(r.zero_wait_periods, 3);  // the zero rewritten one period later, acked 2 after
}

TEST_F(MotionInterfaceTest, MachineFaultsStopMotionAndAreReported) {
  // fault_flags while owned.
  StartWithAct();
  m_.fault_flags = 0x4;
  EXPECT_FALSE(Drive("act", CommandMode::kNormalized, {0.5, 0, 0, 0}, 1));
  EXPECT_EQ(Mi().fault().kind, FaultKind::kMachineFault);
  EXPECT_NE(Mi().fault().reason.find("0x4"), std::string::npos) << Mi().fault().reason;
  EXPECT_EQ(m_.controller_lifecycle(), core::Lifecycle::kSafeZero);
  EXPECT_FALSE(Mi().owned());
  // A handoff is refused while the machine reports the fault, without a claim on the wire.
  const std::size_t n = m_.wire.size();
  std::string why;
  EXPECT_FALSE(Mi().Handoff("rl", CommandMode::kVelocity, &why));
  EXPECT_NE(why.find("fault_flags"), std::string::npos) << why;
  for (std::size_t i = n; i < m_.wire.size(); ++i) EXPECT_FALSE(m_.wire[i].claim);
  m_.fault_flags = 0;

  // The controller drops to safe zero on its own.
  ASSERT_TRUE(Mi().Handoff("act", CommandMode::kNormalized));
  ASSERT_TRUE(Drive("act", CommandMode::kNormalized, {0.5, 0, 0, 0}, 2));
  m_.InjectSafeZero();
  EXPECT_FALSE(Drive("act", CommandMode::kNormalized, {0.5, 0, 0, 0}, 1));
  EXPECT_EQ(Mi().fault().kind, FaultKind::kLifecycle);
  EXPECT_NE(Mi().fault().reason.find("safe_zero"), std::string::npos) << Mi().fault().reason;
  EXPECT_FALSE(Mi().owned());
}

TEST_F(MotionInterfaceTest, StalledAcknowledgmentsRevoke) {
  m_.ack_latency = 1;
  m_.command_timeout_s = 100.0;
  cfg_.ack_timeout_s = 0.2;
  StartWithAct();
  m_.drop = [](const Frame&) { return true; };
  int ok = 0;
  while (Drive("act", CommandMode::kNormalized, {0.5, 0, 0, 0}, 1) && ok < 100) ++ok;
  EXPECT_EQ(ok, 3);  // acks stop after the last delivered frame; 0.2 s later: revoked
  EXPECT_EQ(Mi().fault().kind, FaultKind::kAckTimeout);
  EXPECT_NE(Mi().fault().reason.find("command_rx_seq"), std::string::npos);
}

TEST_F(MotionInterfaceTest, ReleaseConfirmsTheZeroAndOnlyTheOwnerMayRelease) {
  m_.ack_latency = 2;
  StartWithAct();
  std::string why;
  EXPECT_FALSE(Mi().Release("rl", &why));
  EXPECT_TRUE(Mi().owned());  // no effect
  EXPECT_NE(why.find("'act'"), std::string::npos) << why;
  ASSERT_TRUE(Mi().Release("act", &why)) << why;
  const HandoffReport& r = Mi().handoffs().back();
  EXPECT_TRUE(r.to.empty());
  EXPECT_TRUE(r.terminal_zero);
  EXPECT_TRUE(r.zero_ack.seen());
  EXPECT_EQ(r.zero_wait_periods, 2);
  EXPECT_EQ(m_.held(), (core::AxisArray{0, 0, 0, 0}));
  EXPECT_EQ(Mi().Send("act", Cmd(CommandMode::kNormalized, {0.5, 0, 0, 0})),
            SendResult::kNoAuthority);
}

TEST_F(MotionInterfaceTest, BadConfigIsRejectedNamingTheField) {
  cfg_.watchdog_s = 0.0;
  try {
    Mi();
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("watchdog_s"), std::string::npos) << e.what();
  }
  // And from YAML, with the key and the range.
  EXPECT_THROW(core::LoadConfigFromString<MotionInterfaceConfig>("ack_timeout_s: -1\n"),
               core::ConfigError);
  EXPECT_THROW(core::LoadConfigFromString<MotionInterfaceConfig>("watchdog: 0.3\n"),
               core::ConfigError);
  EXPECT_DOUBLE_EQ(core::LoadConfigFromString<MotionInterfaceConfig>("").watchdog_s, 0.3);
}

TEST_F(MotionInterfaceTest, SendAndCycleDoNotAllocate) {
  m_.log.reserve(1000);
  m_.wire.reserve(1000);
  ASSERT_TRUE(Mi().Handoff("rl", CommandMode::kVelocity));
  const core::Command c = Cmd(CommandMode::kVelocity, {0.01, -0.5, 0.0, 0.1});  // one clamped
  g_allocations = 0;
  g_count_allocations = true;
  bool ok = true;
  for (int k = 0; k < 200 && ok; ++k) ok = Mi().Send("rl", c) == SendResult::kSent && Mi().Cycle();
  g_count_allocations = false;
  ASSERT_TRUE(ok);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace autodig::mission
