// Actuator model: valve opening -> axis velocity, per axis and per direction.
//
// Two sign frames are used, and only these two:
//  - COMMAND direction: the sign of valve openings, manual actions and velocity references
//    (MACHINE-FACTS): positive boom/stick lengthen their cylinders, positive BUCKET SHORTENS the
//    bucket cylinder (curls), positive swing increases yaw. All per-direction parameters
//    (`positive` / `negative`) are indexed by the command direction.
//  - RATE frame: d(position)/dt of what the sensors read: cylinder encoder [m] and swing yaw
//    [rad]. ActuatorState::velocity is in this frame (what the encoder reports).
// rate = kCommandToRate[axis] * command-direction speed; only the bucket flips.
//
// Model (each axis independent): zero inside the valve dead zone, linear from the dead-zone
// edge to the speed limit at |u| = 1, scaled by sqrt(max(0, 1 - f)) for a load fraction f that
// opposes the motion (assisting loads, f < 0, are capped by assist_speedup_max), reached through
// a first-order lag, and stopped at the end stops in the outward direction.
#pragma once

#include <array>

#include "autodig/core/axes.h"

namespace autodig::hydraulics {

// Command direction -> rate frame sign per axis [boom, stick, bucket, swing].
inline constexpr core::AxisArray kCommandToRate = {1.0, 1.0, -1.0, 1.0};

// Direction-specific part of an axis (one command direction).
struct DirectionParams {
  // Valve opening |u| at or below which nothing moves (normalized valve units, [0, 1)).
  double dead_zone = 0.15;
  // The axis' speed limit in this direction [m/s] (swing: [rad/s]), a magnitude: the largest
  // velocity it is commanded at (a normalized command of 1; the tracker's action scale) and,
  // unless full_valve_speed says otherwise, its unloaded speed at |u| = 1.
  double speed_limit = 0.03;
  // First-order time constant of the response [s] (0 = instantaneous).
  double lag_s = 0.1;
  // Load opposing this motion at which the axis stalls: force along the cylinder [N] (swing:
  // torque about the swing axis [N m]). load_fraction = opposing load / stall_load.
  double stall_load = 5000.0;
  // Unloaded speed at |u| = 1 where it differs from speed_limit [m/s] (swing [rad/s]); 0: it is
  // speed_limit. The swing's: the firmware caps its velocity reference (0.34 rad/s) well below
  // what its motor does at full drive, which the loop's feedforward is calibrated to.
  // (Last, so that the aggregate initializers above keep their order.)
  double full_valve_speed = 0.0;
  double valve_speed() const { return full_valve_speed > 0.0 ? full_valve_speed : speed_limit; }

  template <class A>
  void Serialize(A* a) {
    a->Visit("dead_zone", &dead_zone, 0.0, 0.9);
    a->Visit("speed_limit", &speed_limit, 1e-5, 10.0);
    a->Visit("lag_s", &lag_s, 0.0, 5.0);
    a->Visit("stall_load", &stall_load, 1e-3, 1e7);
    a->Visit("full_valve_speed", &full_valve_speed, 0.0, 10.0);
  }
};

struct AxisHydraulicParams {
  DirectionParams positive;
  DirectionParams negative;
  // The controller's stroke limits in the rate frame [m encoder] (swing: yaw [rad]): at or
  // beyond one, no drive outward (the valve target is zeroed; the firmware's limiter).
  double end_stop_min = 0.0;
  double end_stop_max = 1.0;
  // How far the cylinder can physically coast past a stroke limit before the rigid mechanical
  // stop [m] (swing [rad]): the valve's lag carries it a little beyond the limit. The real
  // sweeps reach 8 (boom), 14 (stick) and 10 mm (bucket) past today's firmware limits.
  double overtravel = 0.0;
  // Cap on the load speed-up factor for assisting loads (1 = the valve meters the flow, so a
  // helping load cannot exceed the unloaded speed).
  double assist_speedup_max = 1.0;

  const DirectionParams& dir(bool positive_command) const {
    return positive_command ? positive : negative;
  }
  template <class A>
  void Serialize(A* a) {
    a->Visit("positive", &positive);
    a->Visit("negative", &negative);
    a->Visit("end_stop_min", &end_stop_min, -10.0, 10.0);
    a->Visit("end_stop_max", &end_stop_max, -10.0, 10.0);
    a->Visit("overtravel", &overtravel, 0.0, 0.05);
    a->Visit("assist_speedup_max", &assist_speedup_max, 1.0, 3.0);
  }
};

// Defaults = assets/machines/training.yaml: the paper's speed limits (35.1/18.5, 44.4/35.7,
// 34.2/41.9 mm/s, sign unstated) with the larger one on the shortening direction of each
// cylinder, as the real sweeps and the firmware's feedforward show (see training.yaml): in the
// command direction boom +18.5/-35.1, stick +35.7/-44.4, bucket +41.9/-34.2 (bucket +
// shortens); MACHINE-FACTS strokes; dead zones, lags and stall loads are this machine model's
// design values.
struct HydraulicParams {
  std::array<AxisHydraulicParams, core::kNumAxes> axis = {
      AxisHydraulicParams{
          {0.16, 0.0185, 0.10, 9000.0}, {0.13, 0.0351, 0.12, 6500.0}, 0.080, 0.190, 0.008, 1.0},
      AxisHydraulicParams{
          {0.14, 0.0357, 0.08, 6000.0}, {0.18, 0.0444, 0.09, 4400.0}, 0.060, 0.220, 0.014, 1.0},
      AxisHydraulicParams{
          {0.15, 0.0419, 0.07, 3000.0}, {0.12, 0.0342, 0.06, 4000.0}, 0.060, 0.160, 0.010, 1.0},
      AxisHydraulicParams{{0.12, 0.34, 0.25, 60.0, 0.873},
                          {0.14, 0.34, 0.25, 60.0, 0.873},
                          -core::DegToRad(110.0),
                          core::DegToRad(110.0),
                          0.0,
                          1.0},
  };

  const AxisHydraulicParams& operator[](core::Axis a) const { return axis[a]; }
  AxisHydraulicParams& operator[](core::Axis a) { return axis[a]; }

  template <class A>
  void Serialize(A* a) {
    a->Visit("boom", &axis[core::kBoom]);
    a->Visit("stick", &axis[core::kStick]);
    a->Visit("bucket", &axis[core::kBucket]);
    a->Visit("swing", &axis[core::kSwing]);
  }
};

// What changes every step. Plain data; one per simulated machine.
struct ActuatorState {
  // Actual axis velocities in the RATE frame: encoder [m/s], swing yaw [rad/s].
  core::AxisArray velocity{0, 0, 0, 0};
  // The velocity the lag is converging to (after dead zone, load and end stops), rate frame.
  core::AxisArray target{0, 0, 0, 0};
};

// Unloaded steady-state speed in the COMMAND direction for valve opening u (signed; zero inside
// the dead zone, non-finite u -> 0). Does not allocate.
double ValveToSpeed(const AxisHydraulicParams& p, double u);

// Load fraction for ActuatorStep: the part of `external_load` that opposes the motion the valve
// asks for, over that direction's stall load. external_load: force the environment exerts along
// the cylinder [N], positive pushing toward LENGTHENING (swing: torque [N m] toward increasing
// yaw). 0 for a closed valve. Does not allocate.
double LoadFraction(const HydraulicParams& p, core::Axis axis, double valve, double external_load);

// Advances the actuators by dt [s].
//   valve:         openings in [-1, 1], command direction (ControllerStep's output);
//   load_fraction: per axis, load opposing the commanded motion / stall load (LoadFraction);
//   position:      current positions in the rate frame (encoder [m], yaw [rad]) for the stops.
// Does not allocate; non-finite inputs are treated as zero.
void ActuatorStep(const HydraulicParams& p, ActuatorState* state, const core::AxisArray& valve,
                  const core::AxisArray& load_fraction, const core::AxisArray& position, double dt);

// Integrates positions with the state's velocities over dt and clamps them to the end stops
// (for kinematic use: identification logs, tests, a MuJoCo-free plant). Does not allocate.
void IntegratePosition(const HydraulicParams& p, const ActuatorState& state,
                       core::AxisArray* position, double dt);

}  // namespace autodig::hydraulics
