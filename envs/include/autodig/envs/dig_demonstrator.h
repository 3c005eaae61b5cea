// The scripted expert of the ACT demonstrations, in joystick semantics: the reference dig
// (mission::PlanReferenceDig: penetrate, drag while curling, curl, lift) followed by a
// mission::WaypointFollower, whose velocity references are turned into the normalized
// manual-mode actions that give the same motion on this machine:
//   1. the follower runs at full speed: its caps are the larger direction's speed limit per axis,
//      and each velocity reference is scaled as a whole (ScaleToLimits) so that every axis stays
//      within its own direction's limit (the follower's own per-axis cap is the slower
//      direction's, which would make the boom-down motions half as fast as the valve allows);
//   2. JoystickForVelocity inverts the valve-to-speed curve (hydraulics::ValveToSpeed: dead zone,
//      then linear to the speed limit) and steps over the STM32's manual dead zone;
//   3. an optional proportional term on the measured cylinder rate (feedback_gain) makes up for
//      the load slowdown in the soil.
// The follower closes the position loop every period, so what the actions do not achieve
// (lag, load) is corrected toward the next waypoint. After the last waypoint the demonstrator
// sends tail_zero_steps all-zero actions (ACT stops on an inactive chunk) and is done.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>

#include "autodig/envs/dig_env.h"
#include "autodig/mission/reference_dig.h"
#include "autodig/mission/waypoint_follower.h"
#include "autodig/planning/dls.h"

namespace autodig::envs {

struct DigDemonstratorConfig {
  // The reference dig, shortened to fit dig and lift into the 130-period cap. On the real
  // machine's maps the bucket turns ~1.0 deg per mm of cylinder (and the descent from the
  // pre-dig pose alone takes 24-35 periods), so with the mission's defaults no episode ends
  // within the cap: full-speed penetration, a 0.25-m drag curling to 130 deg, a curl to 160 deg
  // and a 0.15-m lift (measured with `autodig record demos --trace`, seeds 1-6: 107-122 steps,
  // 5.2-6.7 kg).
  mission::ReferenceDigConfig dig = [] {
    mission::ReferenceDigConfig c;
    c.penetrate_speed_scale = 1.0;
    c.lift_m = 0.15;
    c.drag_m = 0.25;
    c.drag_end_pitch_deg = 130;
    c.carry_pitch_deg = 160;
    return c;
  }();
  // Follower settings; max_speed is replaced by the machine's speed limits (full speed) unless
  // use_speed_limits is off. The lift's end needs no precision stop (the transport takes over
  // from wherever it is): shorter braking and 4-mm / 0.02-rad final tolerances (3 periods).
  mission::FollowerConfig follower = [] {
    mission::FollowerConfig c;
    c.braking_time_s = 0.15;
    c.final_tolerance_m = 0.004;
    c.final_tolerance_rad = 0.02;
    return c;
  }();
  bool use_speed_limits = true;
  // Extra action per unit of rate error, normalized by the direction's speed limit: a +=
  // gain * (v_ref - v_measured) / speed_limit, cylinders only (0: pure inversion).
  double feedback_gain = 0.5;
  // All-zero actions after the last waypoint (the episode's inactive end).
  int tail_zero_steps = 5;
  // Smallest |action| sent for a nonzero reference: just beyond the STM32's manual dead zone
  // (which is wider than some valve dead zones) by this much.
  double dead_zone_step = 0.005;
  // References below this fraction of the direction's speed limit give a zero action (an
  // operator does not creep a lever; without it the follower's small swing corrections chatter
  // between +-0.155).
  double min_speed_fraction = 0.03;

  template <class A>
  void Serialize(A* a) {
    a->Visit("dig", &dig);
    a->Visit("follower", &follower);
    a->Visit("use_speed_limits", &use_speed_limits);
    a->Visit("feedback_gain", &feedback_gain, 0.0, 10.0);
    a->Visit("tail_zero_steps", &tail_zero_steps, 0, 1000);
    a->Visit("dead_zone_step", &dead_zone_step, 0.0, 0.5);
    a->Visit("min_speed_fraction", &min_speed_fraction, 0.0, 1.0);
  }
};

// Normalized manual-mode action whose steady unloaded response is the velocity `v` (command
// direction: cylinder m/s with the bucket positive when curling, swing rad/s): zero for zero,
// otherwise sign(v) * (d + min(|v| / limit, 1) * (1 - d)) with the direction's valve dead zone
// d and speed limit, raised to just beyond the manual dead zone where it would fall inside it;
// zero below min_speed_fraction of the speed limit.
core::AxisArray JoystickForVelocity(const hydraulics::MachineParams& machine,
                                    const core::AxisArray& v, double dead_zone_step = 0.005,
                                    double min_speed_fraction = 0.0);

class DigDemonstrator {
 public:
  explicit DigDemonstrator(const hydraulics::MachineParams& machine,
                           DigDemonstratorConfig config = {});

  // Plans the reference dig of `task` from the joints the machine reports now (the pre-dig
  // pose). Returns false with the planner's reason when the dig cannot be planned.
  bool Start(const DigTask& task, const core::MachineState& state, const planning::IkSolver& ik,
             std::string* why = nullptr);
  // One control period: the joystick action for the state the machine reports. All zero once
  // the follower is done. Does not allocate.
  core::AxisArray Act(const core::MachineState& state);
  // The last waypoint is reached (or given up) and the zero tail is sent (the period that
  // reaches the last waypoint sends zero and counts as the tail's first step).
  bool done() const;
  // The last waypoint is reached (or given up): dig and lift are over.
  bool dig_done() const { return follower_ && follower_->done(); }
  // The follower's velocity reference of the last Act (after the full-speed scaling).
  const core::AxisArray& velocity_reference() const { return v_ref_; }
  int waypoints() const;
  // The waypoint being approached (waypoints() once dig_done()) and its label ("above",
  // "penetrate", "drag", "curl", "lift"; empty when done).
  int waypoint_index() const;
  std::string waypoint_label() const;
  int follower_timeouts() const;
  const DigDemonstratorConfig& config() const { return config_; }

 private:
  hydraulics::MachineParams machine_;
  hydraulics::Linkage linkage_;
  DigDemonstratorConfig config_;
  planning::AxisLimits limits_;
  std::unique_ptr<mission::WaypointFollower> follower_;
  core::AxisArray v_ref_{0, 0, 0, 0};
  int tail_left_ = 0;
};

// One demonstration: Reset(seed), then the demonstrator's actions until it is done or the
// episode cap is reached. `on_step(obs, action)` sees each observation with the action sent
// after it (the recorder's row); the final observation (after the last action) is not passed.
struct DemoRollout {
  bool ok = false;  // the dig was planned (false: see error)
  std::string error;
  int steps = 0;          // actions sent
  bool finished = false;  // the demonstrator finished within the cap
  double payload_kg = 0;  // soil in the bucket at the end
  int dig_end_step = -1;  // actions sent when the last waypoint was reached (-1: never)
  int follower_timeouts = 0;
  DigTask task;
};
DemoRollout RunDemonstration(
    DigEnv* env, DigDemonstrator* demonstrator, std::uint64_t seed,
    const std::function<void(const DigObservation&, const core::AxisArray&)>& on_step = {});

}  // namespace autodig::envs
