// The STM32 low-level controller as code, shared by the simulator and the hardware emulator:
// the mode state machine of STM32-LINK.md ("Modes and transitions"), the manual valve mapping,
// the velocity loop (direction-specific static feedforward + proportional feedback), the final
// actuator limits and the command watchdog.
//
// Modes: 1 manual/ACT normalized action, 2 RL velocity reference, 3 safe zero.
//  - Boot (ControllerState{}) is safe zero.
//  - A mode is claimed by an all-zero command of that mode's schema (from any mode).
//  - A command of the active mode is accepted; an all-zero one commands zero motion.
//  - A nonzero command of another mode (or any nonzero command in safe zero) is rejected and
//    drops the controller to safe zero; leaving safe zero again takes a zero claim.
//  - A non-finite value (a malformed line on the wire), a stale or repeated sequence number, or
//    no valid command for command_timeout_s -> safe zero.
//  - PID state is reset on every mode change.
// Velocity-loop units are the STM32's: mm/s for cylinders, deg/s for swing. Everything passed in
// and out is SI (see core::Command for the sign of each axis).
//
// With MACHINE-FACTS' gains and the paper's speed limits the loop does not track exactly: there
// is no integral term, kp is small, and 1/ff differs from the valve curve (e.g. bucket +: full
// valve gives 34.2 mm/s but the feedforward asks for u = v/61). Steady-state v/v_ref at
// v_ref = 0.5 / 1.0 of the limit: boom + 1.01/1.00, boom - 0.45/0.59, stick + 0.60/0.74,
// stick - 0.63/0.83, bucket + 0.38/0.54, bucket - 1.03/1.00, swing +- ~0.32/0.44. This is the
// plant the RL Tracker is trained on; ControllerParams::ki (0 by default) closes the gap.
#pragma once

#include <cstdint>

#include "autodig/core/axes.h"
#include "autodig/core/state.h"
#include "autodig/hydraulics/actuator.h"

namespace autodig::hydraulics {

// MACHINE-FACTS "Actuators and the controller".
struct ControllerParams {
  // Manual mode: |action| at or below this gives a closed valve (software dead zone).
  core::AxisArray manual_dead_zone{0.15, 0.15, 0.15, 0.15};
  // Static feedforward: u = v_ref / ff_full_scale, per direction of v_ref (command direction),
  // in mm/s (swing deg/s) per full valve; the command direction is the sign of the firmware's
  // loop target (boom/stick: the negated wire reference, positive lengthening; bucket: positive
  // shortening): stick 1/60 lengthening, 1/42.5 shortening; bucket 1/61 shortening, 1/36.5
  // lengthening; boom 1/30, swing 1/50 both ways (the firmware's own loop test).
  core::AxisArray ff_full_scale_pos{30.0, 60.0, 61.0, 50.0};
  core::AxisArray ff_full_scale_neg{30.0, 42.5, 36.5, 50.0};
  // Proportional gain on (v_ref - v_meas) [1/(mm/s)], swing [1/(deg/s)].
  core::AxisArray kp{0.003, 0.003, 0.003, 0.01};
  // Integral gain [1/mm], swing [1/deg]. The real STM32 has none (0); kept for experiments.
  core::AxisArray ki{0.0, 0.0, 0.0, 0.0};
  // No valid command for this long -> safe zero [s].
  double command_timeout_s = 0.3;
  // Reject a command whose command_seq is not newer than the last accepted one (uint32
  // serial-number arithmetic, so the counter may wrap).
  bool reject_stale_seq = true;
  // The electric swing is driven at most at this share of its range [%]: u = +-1 maps to it
  // (and gives the swing's rate limit). Used for telemetry (swing_percent).
  double swing_max_percent = 20.0;
  // The firmware clamps the swing's velocity reference to this magnitude before its loop
  // (SWING_REFERENCE_MAX_RAD_S) [rad/s].
  double swing_reference_max_radps = 0.34;

  template <class A>
  void Serialize(A* a) {
    a->Visit("manual_dead_zone", &manual_dead_zone, 0.0, 0.9);
    a->Visit("ff_full_scale_pos", &ff_full_scale_pos, 1e-3, 1e4);
    a->Visit("ff_full_scale_neg", &ff_full_scale_neg, 1e-3, 1e4);
    a->Visit("kp", &kp, 0.0, 10.0);
    a->Visit("ki", &ki, 0.0, 10.0);
    a->Visit("command_timeout_s", &command_timeout_s, 0.01, 10.0);
    a->Visit("reject_stale_seq", &reject_stale_seq);
    a->Visit("swing_max_percent", &swing_max_percent, 0.0, 100.0);
    a->Visit("swing_reference_max_radps", &swing_reference_max_radps, 0.0, 10.0);
  }
};

// STM32 control_mode values.
enum class ControlMode : std::uint8_t { kManual = 1, kVelocity = 2, kSafeZero = 3 };

// What happened to the last command handed to ControllerStep.
enum class CommandResult : std::uint8_t {
  kNone = 0,          // no command yet
  kAccepted = 1,      // command of the active mode
  kClaimed = 2,       // all-zero command claimed its mode
  kRejectedMode = 3,  // nonzero command of another mode / in safe zero -> safe zero
  kRejectedSeq = 4,   // stale or repeated command_seq -> safe zero
  kMalformed = 5,     // non-finite value or a line that did not parse -> safe zero
};

struct ControllerState {
  ControlMode mode = ControlMode::kSafeZero;
  // The held command of the active mode, SI, command direction: normalized actions (manual) or
  // velocity references in m/s and rad/s (velocity). Zero in safe zero.
  core::AxisArray command{0, 0, 0, 0};
  // Velocity reference in loop units (mm/s, deg/s) (telemetry *_v_ref_*); zero in manual.
  core::AxisArray v_ref_loop{0, 0, 0, 0};
  // Controller output before the final limits (telemetry pid_out_*).
  core::AxisArray pid_out{0, 0, 0, 0};
  // Final valve openings in [-1, 1], command direction.
  core::AxisArray valve{0, 0, 0, 0};
  // Integral of the velocity error [mm, deg] (only with ki > 0).
  core::AxisArray integral{0, 0, 0, 0};
  // Time since the last valid (accepted or claiming) command [s].
  double command_age_s = 0.0;
  // True from a watchdog timeout until the next valid command.
  bool timed_out = false;
  // Sequence number of the last valid command (telemetry command_rx_seq).
  std::uint32_t rx_seq = 0;
  bool have_seq = false;
  CommandResult last_result = CommandResult::kNone;
  // Commands rejected or malformed since boot.
  std::uint32_t rejected_count = 0;
};

// One controller step of dt [s] (call it every physics step or every control period).
//   cmd:               the command that arrived since the last call, nullptr if none (the held
//                      command keeps being applied until the watchdog fires);
//   measured_velocity: axis velocities in the RATE frame (encoder m/s, yaw rad/s), as the
//                      encoders/IMU report them; the loop converts to the command direction.
// Returns the valve openings (also in state->valve). Does not allocate.
core::AxisArray ControllerStep(const ControllerParams& p, ControllerState* state,
                               const core::Command* cmd, const core::AxisArray& measured_velocity,
                               double dt);

// A line that did not parse or had an unknown schema: counts as malformed -> safe zero.
void ControllerRejectMalformed(ControllerState* state);

// Safe zero on request (estop, deployment fault): valves closed until a zero claim.
void ControllerSafeZero(ControllerState* state);

// STM32-side units: SI velocity -> loop units (mm/s; swing deg/s), and back.
double ToLoopUnits(core::Axis axis, double si);
double FromLoopUnits(core::Axis axis, double loop);

// Derived velocity-mode dead zone in normalized action units, per axis, for one command
// direction: the smallest |v_ref| / speed_limit whose valve output at rest, (1/ff + kp) v_ref,
// clears both the servo map's dead zone (0.15, which the firmware applies to the loop output
// too) and the valve's (capped at 1). The RL reward's d_dz.
core::AxisArray VelocityModeDeadZone(const ControllerParams& c, const HydraulicParams& h,
                                     bool positive_direction);

}  // namespace autodig::hydraulics
