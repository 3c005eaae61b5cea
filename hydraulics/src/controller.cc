#include "autodig/hydraulics/controller.h"

#include <algorithm>
#include <cmath>

namespace autodig::hydraulics {
namespace {

// Numerical slack for the watchdog so that 30 steps of 0.01 s count as 0.3 s.
constexpr double kTimeEps = 1e-9;

ControlMode ModeOf(core::CommandMode m) {
  return m == core::CommandMode::kNormalized ? ControlMode::kManual : ControlMode::kVelocity;
}

void EnterMode(ControllerState* s, ControlMode mode) {
  s->mode = mode;
  s->command = {0, 0, 0, 0};
  s->integral = {0, 0, 0, 0};
}

void Reject(ControllerState* s, CommandResult why) {
  EnterMode(s, ControlMode::kSafeZero);
  s->last_result = why;
  ++s->rejected_count;
}

bool AllFinite(const core::AxisArray& v) {
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

void HandleCommand(const ControllerParams& p, ControllerState* s, const core::Command& cmd) {
  if (!AllFinite(cmd.value)) return Reject(s, CommandResult::kMalformed);
  if (p.reject_stale_seq && s->have_seq && static_cast<std::int32_t>(cmd.seq - s->rx_seq) <= 0)
    return Reject(s, CommandResult::kRejectedSeq);
  const ControlMode mode = ModeOf(cmd.mode);
  if (mode == s->mode) {
    s->command = cmd.value;
    s->last_result = CommandResult::kAccepted;
  } else if (cmd.IsZero()) {
    EnterMode(s, mode);
    s->last_result = CommandResult::kClaimed;
  } else {
    return Reject(s, CommandResult::kRejectedMode);
  }
  s->rx_seq = cmd.seq;
  s->have_seq = true;
  s->command_age_s = 0.0;
  s->timed_out = false;
}

}  // namespace

double ToLoopUnits(core::Axis axis, double si) {
  return axis == core::kSwing ? core::RadToDeg(si) : core::MToMm(si);
}
double FromLoopUnits(core::Axis axis, double loop) {
  return axis == core::kSwing ? core::DegToRad(loop) : core::MmToM(loop);
}

core::AxisArray ControllerStep(const ControllerParams& p, ControllerState* s,
                               const core::Command* cmd, const core::AxisArray& measured_velocity,
                               double dt) {
  if (cmd != nullptr) {
    HandleCommand(p, s, *cmd);
  } else {
    s->command_age_s += dt;
  }
  if (s->mode != ControlMode::kSafeZero && s->command_age_s + kTimeEps >= p.command_timeout_s) {
    EnterMode(s, ControlMode::kSafeZero);
    s->timed_out = true;
  }

  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const auto axis = static_cast<core::Axis>(i);
    double u = 0.0;
    s->v_ref_loop[i] = 0.0;
    if (s->mode == ControlMode::kManual) {
      const double a = s->command[i];
      u = std::abs(a) <= p.manual_dead_zone[i] ? 0.0 : a;
    } else if (s->mode == ControlMode::kVelocity) {
      double ref = s->command[i];
      if (axis == core::kSwing)
        ref = std::clamp(ref, -p.swing_reference_max_radps, p.swing_reference_max_radps);
      const double r = ToLoopUnits(axis, ref);
      const double vm = std::isfinite(measured_velocity[i])
                            ? ToLoopUnits(axis, measured_velocity[i] * kCommandToRate[i])
                            : r;  // no measurement: feedforward only
      const double ff =
          r > 0.0 ? r / p.ff_full_scale_pos[i] : (r < 0.0 ? r / p.ff_full_scale_neg[i] : 0.0);
      const double err = r - vm;
      if (p.ki[i] > 0.0) s->integral[i] += err * dt;
      // As the firmware: a zero target gives exactly zero output (no braking term), and the
      // servo map's dead zone applies to the loop output too (|u| <= 0.15 leaves the valve shut).
      u = r == 0.0 ? 0.0 : ff + p.kp[i] * err + p.ki[i] * s->integral[i];
      if (std::abs(u) <= p.manual_dead_zone[i]) u = 0.0;
      s->v_ref_loop[i] = r;
    }
    s->pid_out[i] = u;
    // Final actuator limits, common to both modes.
    s->valve[i] = std::isfinite(u) ? std::clamp(u, -1.0, 1.0) : 0.0;
  }
  return s->valve;
}

void ControllerRejectMalformed(ControllerState* s) { Reject(s, CommandResult::kMalformed); }

void ControllerSafeZero(ControllerState* s) {
  EnterMode(s, ControlMode::kSafeZero);
  s->valve = {0, 0, 0, 0};
  s->pid_out = {0, 0, 0, 0};
}

core::AxisArray VelocityModeDeadZone(const ControllerParams& c, const HydraulicParams& h,
                                     bool positive) {
  core::AxisArray out{};
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const auto axis = static_cast<core::Axis>(i);
    const DirectionParams& d = h.axis[i].dir(positive);
    const double ff = positive ? c.ff_full_scale_pos[i] : c.ff_full_scale_neg[i];
    const double gain = 1.0 / ff + c.kp[i];  // valve per loop unit of v_ref at rest
    const double vmax = ToLoopUnits(axis, d.speed_limit);
    // The output must clear both the firmware's servo dead zone and the valve's.
    out[i] = std::min(1.0, std::max(d.dead_zone, c.manual_dead_zone[i]) / (gain * vmax));
  }
  return out;
}

}  // namespace autodig::hydraulics
