// Tests for hydraulics/controller.h: the STM32 state machine (STM32-LINK "Modes and
// transitions"), manual mapping, velocity loop, final limits, watchdog, derived dead zones.
#include "autodig/hydraulics/controller.h"

#include <gtest/gtest.h>

#include <cmath>

#include "alloc_counter.h"

namespace autodig::hydraulics {
namespace {

using core::Command;
using core::CommandMode;
constexpr double kDt = 0.01;
const core::AxisArray kZero{0, 0, 0, 0};

// A controller + actuator pair with the positions held mid-stroke (no stops reached).
struct Rig {
  ControllerParams cp;
  HydraulicParams hp;
  ControllerState cs;
  ActuatorState as;
  std::uint32_t seq = 0;

  core::AxisArray Send(CommandMode mode, core::AxisArray value) {
    Command c{mode, value, ++seq};
    return Step(&c);
  }
  core::AxisArray Step(const Command* c = nullptr) {
    const core::AxisArray u = ControllerStep(cp, &cs, c, as.velocity, kDt);
    core::AxisArray x{};
    for (std::size_t i = 0; i < core::kNumAxes; ++i)
      x[i] = 0.5 * (hp.axis[i].end_stop_min + hp.axis[i].end_stop_max);
    ActuatorStep(hp, &as, u, kZero, x, kDt);
    return u;
  }
  // Sends `value` at 20 Hz for `seconds` (physics at 100 Hz).
  void Drive(CommandMode mode, core::AxisArray value, double seconds) {
    for (int k = 0; k < int(std::lround(seconds / kDt)); ++k) {
      if (k % 5 == 0)
        Send(mode, value);
      else
        Step();
    }
  }
};

TEST(ControllerTest, BootsInSafeZeroAndNeedsAZeroClaim) {
  Rig r;
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {0.8, 0, 0, 0}), kZero);
  EXPECT_EQ(r.cs.last_result, CommandResult::kRejectedMode);
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  r.Send(CommandMode::kNormalized, kZero);
  EXPECT_EQ(r.cs.last_result, CommandResult::kClaimed);
  EXPECT_EQ(r.cs.mode, ControlMode::kManual);
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {0.8, 0, 0, 0})[0], 0.8);
  EXPECT_EQ(r.cs.last_result, CommandResult::kAccepted);
  EXPECT_EQ(r.cs.rx_seq, r.seq);
}

TEST(ControllerTest, ManualModeSoftwareDeadZoneThenDirectMapping) {
  Rig r;
  r.Send(CommandMode::kNormalized, kZero);
  const core::AxisArray u = r.Send(CommandMode::kNormalized, {0.15, -0.149, 0.151, -0.6});
  EXPECT_EQ(u[0], 0.0);
  EXPECT_EQ(u[1], 0.0);
  EXPECT_EQ(u[2], 0.151);
  EXPECT_EQ(u[3], -0.6);
  // Final actuator limits.
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {1.7, -3, 0, 0})[0], 1.0);
  EXPECT_EQ(r.cs.valve[1], -1.0);
  EXPECT_EQ(r.cs.pid_out[0], 1.7);
}

TEST(ControllerTest, ManualActionInsideTheDeadZonesMovesNothing) {
  Rig r;
  r.Send(CommandMode::kNormalized, kZero);
  // Just inside each direction's effective dead zone (software or valve, whichever is larger).
  core::AxisArray a{}, b{};
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    a[i] = 0.99 * std::max(r.cp.manual_dead_zone[i], r.hp.axis[i].positive.dead_zone);
    b[i] = -0.99 * std::max(r.cp.manual_dead_zone[i], r.hp.axis[i].negative.dead_zone);
  }
  r.Drive(CommandMode::kNormalized, a, 2.0);
  EXPECT_EQ(r.as.velocity, kZero);
  r.Drive(CommandMode::kNormalized, b, 2.0);
  EXPECT_EQ(r.as.velocity, kZero);
}

TEST(ControllerTest, FullManualActionReachesEachDirectionsSpeedLimit) {
  for (double sign : {1.0, -1.0}) {
    Rig r;
    r.Send(CommandMode::kNormalized, kZero);
    r.Drive(CommandMode::kNormalized, {sign, sign, sign, sign}, 6.0);  // swing lag 0.25 s
    for (std::size_t i = 0; i < core::kNumAxes; ++i) {
      const double limit = r.hp.axis[i].dir(sign > 0).valve_speed();
      EXPECT_NEAR(r.as.velocity[i] * kCommandToRate[i], sign * limit, 1e-9 * limit)
          << core::kAxisNames[i];
    }
  }
}

// Steady state of the STM32 loop u = r/ff + kp (r - v), v = g(u), solved by bisection
// (loop units, command direction, r > 0 or r < 0).
double LoopFixedPoint(const ControllerParams& cp, const HydraulicParams& hp, core::Axis a,
                      double r_si) {
  const double r = ToLoopUnits(a, r_si);
  const double ff = r > 0 ? cp.ff_full_scale_pos[a] : cp.ff_full_scale_neg[a];
  auto g = [&](double v) {
    const double u = std::clamp(r / ff + cp.kp[a] * (r - v), -1.0, 1.0);
    return ToLoopUnits(a, ValveToSpeed(hp.axis[a], u));
  };
  double lo = -1e4, hi = 1e4;  // g(v) - v is decreasing in v
  for (int k = 0; k < 200; ++k) {
    const double m = 0.5 * (lo + hi);
    (g(m) - m > 0 ? lo : hi) = m;
  }
  return FromLoopUnits(a, 0.5 * (lo + hi));
}

// The firmware clamps the swing reference to 0.34 rad/s, and its feedforward (1/50 per deg/s)
// is calibrated to the swing's full-drive speed: the swing settles close to its reference (at
// the old 0.35-rad/s full drive it settled near half of it; now within the dead zone's 15 %).
TEST(ControllerTest, SwingReferenceIsCappedAndTracked) {
  for (double ref : {0.34, 0.6, -0.34, -2.0}) {
    Rig r;
    r.Send(CommandMode::kVelocity, kZero);
    r.Drive(CommandMode::kVelocity, {0, 0, 0, ref}, 4.0);
    const double capped = std::clamp(ref, -0.34, 0.34);
    EXPECT_EQ(r.cs.v_ref_loop[core::kSwing], ToLoopUnits(core::kSwing, capped)) << ref;
    EXPECT_NEAR(r.as.velocity[core::kSwing], capped, 0.2 * 0.34) << ref;
    EXPECT_NEAR(r.as.velocity[core::kSwing], LoopFixedPoint(r.cp, r.hp, core::kSwing, capped), 1e-6)
        << ref;
  }
}

TEST(ControllerTest, VelocityModeSettlesAtTheLoopsFixedPoint) {
  for (double frac : {0.5, 0.8, -0.5, -0.8}) {
    Rig r;
    r.Send(CommandMode::kVelocity, kZero);
    core::AxisArray ref{};
    for (std::size_t i = 0; i < core::kNumAxes; ++i)
      ref[i] = frac * r.hp.axis[i].dir(frac > 0).speed_limit;
    r.Drive(CommandMode::kVelocity, ref, 4.0);
    for (std::size_t i = 0; i < core::kNumAxes; ++i) {
      const auto a = static_cast<core::Axis>(i);
      const double expect = LoopFixedPoint(r.cp, r.hp, a, ref[i]);
      EXPECT_NEAR(r.as.velocity[i] * kCommandToRate[i], expect, 1e-6 * std::abs(ref[i]))
          << core::kAxisNames[i] << " at " << frac;
      EXPECT_EQ(r.cs.v_ref_loop[i], ToLoopUnits(a, ref[i]));
    }
  }
}

TEST(ControllerTest, VelocityModeTracksExactlyWhereTheFeedforwardInvertsTheValve) {
  // The real STM32 has no integral term, so P + static feedforward leaves the error that the
  // dead zone and the feedforward/valve mismatch make (see the fixed-point test). Where
  // r / ff equals the valve opening that gives r, the error and so the P term vanish:
  // r* = dz / (1/ff - (1 - dz) / vmax) (boom -, shortening: 15.2 mm/s; boom + has none, its
  // 18.5 mm/s limit is below the feedforward's 30 mm/s full scale).
  Rig r;
  const DirectionParams& d = r.hp[core::kBoom].negative;
  const double vmax = d.speed_limit * 1e3;
  const double rstar = d.dead_zone / (1.0 / r.cp.ff_full_scale_neg[0] - (1 - d.dead_zone) / vmax);
  ASSERT_GT(rstar, 0.0);
  r.Send(CommandMode::kVelocity, kZero);
  r.Drive(CommandMode::kVelocity, {-rstar * 1e-3, 0, 0, 0}, 4.0);
  EXPECT_NEAR(r.as.velocity[0], -rstar * 1e-3, 1e-9);
  EXPECT_NEAR(r.cs.pid_out[0], -rstar / r.cp.ff_full_scale_neg[0], 1e-6);
}

TEST(ControllerTest, VelocityModeWithIntegralTracksWithin1Percent) {
  // With an integral gain (not on the real STM32, off by default) every axis tracks to < 1 %.
  Rig q;
  q.cp.ki = {0.05, 0.05, 0.05, 0.05};
  q.Send(CommandMode::kVelocity, kZero);
  // Command direction: boom -, stick +, bucket -, swing +.
  const core::AxisArray ref{-0.6 * 0.0185, 0.7 * 0.0444, -0.6 * 0.0419, 0.5 * 0.35};
  q.Drive(CommandMode::kVelocity, ref, 20.0);
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    EXPECT_NEAR(q.as.velocity[i] * kCommandToRate[i], ref[i], 0.01 * std::abs(ref[i]))
        << core::kAxisNames[i];
}

TEST(ControllerTest, WatchdogZeroesAfterTheTimeoutUntilANewClaim) {
  Rig r;
  r.Send(CommandMode::kNormalized, kZero);
  r.Send(CommandMode::kNormalized, {0.5, 0, 0, 0});
  // 0.29 s of silence: still driving.
  for (int k = 0; k < 29; ++k) EXPECT_EQ(r.Step()[0], 0.5) << k;
  EXPECT_FALSE(r.cs.timed_out);
  // At 0.30 s: safe zero.
  EXPECT_EQ(r.Step()[0], 0.0);
  EXPECT_TRUE(r.cs.timed_out);
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  // A nonzero command of the old mode is not enough to resume (STM32-LINK: claim first).
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {0.5, 0, 0, 0})[0], 0.0);
  EXPECT_EQ(r.cs.last_result, CommandResult::kRejectedMode);
  r.Send(CommandMode::kNormalized, kZero);
  EXPECT_FALSE(r.cs.timed_out);
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {0.5, 0, 0, 0})[0], 0.5);
  // Commands at 20 Hz keep it alive indefinitely.
  r.Drive(CommandMode::kNormalized, {0.5, 0, 0, 0}, 5.0);
  EXPECT_EQ(r.cs.mode, ControlMode::kManual);
}

TEST(ControllerTest, NonFiniteCommandsAndMeasurementsGiveZeroValves) {
  Rig r;
  r.Send(CommandMode::kNormalized, kZero);
  r.Send(CommandMode::kNormalized, {0.5, 0.5, 0.5, 0.5});
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {std::nan(""), 0.5, 0.5, 0.5}), kZero);
  EXPECT_EQ(r.cs.last_result, CommandResult::kMalformed);
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  r.Send(CommandMode::kVelocity, kZero);
  r.Send(CommandMode::kVelocity, {0.01, 0, 0, INFINITY});
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  // A NaN velocity measurement leaves a finite (feedforward-only) valve.
  r.Send(CommandMode::kVelocity, kZero);
  Command c{CommandMode::kVelocity, {0.012, 0, 0, 0}, ++r.seq};
  const core::AxisArray u = ControllerStep(r.cp, &r.cs, &c, {std::nan(""), 0, 0, 0}, kDt);
  EXPECT_NEAR(u[0], 12.0 / 30.0, 1e-12);
  ControllerRejectMalformed(&r.cs);
  EXPECT_EQ(r.Step(), kZero);
}

TEST(ControllerTest, ModeTransitionsPerStm32Link) {
  Rig r;
  // RL (velocity) active.
  r.Send(CommandMode::kVelocity, kZero);
  EXPECT_EQ(r.cs.mode, ControlMode::kVelocity);
  EXPECT_NE(r.Send(CommandMode::kVelocity, {0.02, 0, 0, 0})[0], 0.0);
  // A nonzero command of the other mode is rejected and drops to safe zero.
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {0.5, 0, 0, 0}), kZero);
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  EXPECT_EQ(r.cs.last_result, CommandResult::kRejectedMode);
  EXPECT_EQ(r.cs.rejected_count, 1u);
  // Handoff RL -> ACT: terminal velocity zero, manual zero claims mode 1, then nonzero actions.
  r.Send(CommandMode::kVelocity, kZero);
  EXPECT_EQ(r.cs.mode, ControlMode::kVelocity);
  r.Send(CommandMode::kVelocity, kZero);  // an all-zero command of the active mode: accepted
  EXPECT_EQ(r.cs.last_result, CommandResult::kAccepted);
  r.Send(CommandMode::kNormalized, kZero);
  EXPECT_EQ(r.cs.mode, ControlMode::kManual);
  EXPECT_EQ(r.cs.last_result, CommandResult::kClaimed);
  EXPECT_EQ(r.Send(CommandMode::kNormalized, {0, 0.4, 0, 0})[1], 0.4);
  // And back ACT -> RL.
  r.Send(CommandMode::kNormalized, kZero);
  r.Send(CommandMode::kVelocity, kZero);
  EXPECT_EQ(r.cs.mode, ControlMode::kVelocity);
  // Safe zero on request.
  ControllerSafeZero(&r.cs);
  EXPECT_EQ(r.Send(CommandMode::kVelocity, {0.01, 0, 0, 0}), kZero);
}

TEST(ControllerTest, PidStateIsResetOnModeChange) {
  Rig r;
  r.cp.ki = {0.05, 0, 0, 0};
  r.Send(CommandMode::kVelocity, kZero);
  r.Drive(CommandMode::kVelocity, {0.005, 0, 0, 0}, 1.0);
  EXPECT_NE(r.cs.integral[0], 0.0);
  r.Send(CommandMode::kVelocity, kZero);
  r.Send(CommandMode::kNormalized, kZero);
  EXPECT_EQ(r.cs.integral[0], 0.0);
  EXPECT_EQ(r.cs.command, kZero);
}

TEST(ControllerTest, StaleSequenceNumbersAreRejectedAndWrapIsAccepted) {
  Rig r;
  r.seq = 0xFFFFFFFDu;
  r.Send(CommandMode::kNormalized, kZero);
  EXPECT_EQ(r.cs.rx_seq, 0xFFFFFFFEu);
  r.Send(CommandMode::kNormalized, {0.5, 0, 0, 0});
  r.Send(CommandMode::kNormalized, {0.5, 0, 0, 0});  // wraps: 0 is newer than 0xFFFFFFFF
  EXPECT_EQ(r.cs.rx_seq, 0u);
  EXPECT_EQ(r.cs.valve[0], 0.5);
  Command c{CommandMode::kNormalized, {0.5, 0, 0, 0}, r.seq};  // repeated seq
  EXPECT_EQ(ControllerStep(r.cp, &r.cs, &c, kZero, kDt), kZero);
  EXPECT_EQ(r.cs.last_result, CommandResult::kRejectedSeq);
  EXPECT_EQ(r.cs.mode, ControlMode::kSafeZero);
  c.seq = r.seq - 5;  // older
  c.value = kZero;
  ControllerStep(r.cp, &r.cs, &c, kZero, kDt);
  EXPECT_EQ(r.cs.last_result, CommandResult::kRejectedSeq);
  // The check can be switched off (e.g. replaying a schedule without sequence numbers).
  r.cp.reject_stale_seq = false;
  Command same{CommandMode::kNormalized, kZero, 0};
  ControllerStep(r.cp, &r.cs, &same, kZero, kDt);
  same.value = {0.6, 0, 0, 0};
  EXPECT_EQ(ControllerStep(r.cp, &r.cs, &same, kZero, kDt)[0], 0.6);
}

TEST(ControllerTest, VelocityModeDeadZoneIsWhereTheValveOpensAtRest) {
  const ControllerParams cp;
  const HydraulicParams hp;
  for (bool positive : {true, false}) {
    const core::AxisArray dz = VelocityModeDeadZone(cp, hp, positive);
    for (std::size_t i = 0; i < core::kNumAxes; ++i) {
      const double sign = positive ? 1.0 : -1.0;
      const double vmax = hp.axis[i].dir(positive).speed_limit;
      EXPECT_GT(dz[i], 0.05);
      EXPECT_LT(dz[i], 0.5);
      for (double scale : {0.98, 1.02}) {
        Rig r;
        r.Send(CommandMode::kVelocity, kZero);
        core::AxisArray ref{0, 0, 0, 0};
        ref[i] = sign * scale * dz[i] * vmax;
        r.Send(CommandMode::kVelocity, ref);  // at rest: the first output decides
        const double opening = std::abs(r.cs.valve[i]);
        const double edge = hp.axis[i].dir(positive).dead_zone;
        if (scale < 1)
          EXPECT_LT(opening, edge) << core::kAxisNames[i];
        else
          EXPECT_GT(opening, edge) << core::kAxisNames[i];
      }
    }
  }
  // Boom +: 0.16 / ((1/30 + 0.003) * 18.5) = 0.2378.
  EXPECT_NEAR(VelocityModeDeadZone(cp, hp, true)[0], 0.16 / ((1.0 / 30 + 0.003) * 18.5), 1e-12);
}

TEST(ControllerTest, StepDoesNotAllocate) {
  Rig r;
  r.Send(CommandMode::kVelocity, kZero);
  Command c{CommandMode::kVelocity, {0.01, -0.01, 0.01, 0.1}, r.seq};
  testing::AllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    c.seq = ++r.seq;
    ControllerStep(r.cp, &r.cs, k % 5 == 0 ? &c : nullptr, r.as.velocity, kDt);
  }
  EXPECT_EQ(scope.count(), 0u);
}

}  // namespace
}  // namespace autodig::hydraulics
