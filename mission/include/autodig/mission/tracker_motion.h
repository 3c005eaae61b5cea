// The RL Tracker as a mission stage: its runtime configuration from a machine's parameters
// (the same normalization and limits envs::TrackerEnv trains with) and one approach or
// transport run through the shared MotionInterface (owner "rl_tracker", velocity mode).
// Used by the simulated mission and by the deployment binary alike.
#pragma once

#include "autodig/hydraulics/machine_params.h"
#include "autodig/mission/motion_interface.h"
#include "autodig/planning/waypoints.h"
#include "autodig/policy/tracker_runner.h"

namespace autodig::mission {

inline constexpr const char* kTrackerOwner = "rl_tracker";

// Observation normalization of a machine: its strokes and its speed limits in the rate frame.
policy::TrackerObsConfig TrackerObsConfigFor(const hydraulics::MachineParams& params);
// Action filter of a machine: its command-direction speed limits and the smoothing weight.
policy::ActionFilterConfig TrackerFilterConfigFor(const hydraulics::MachineParams& params,
                                                  double smoothing);
// Both, plus the episode length and control period the policy was trained with, and the
// tracking time limit (0: the episode length).
policy::TrackerRunnerConfig TrackerRunnerConfigFor(const hydraulics::MachineParams& params,
                                                   double smoothing = 0.6,
                                                   double episode_time_s = 20.0,
                                                   double control_period_s = 0.05,
                                                   double timeout_s = 0.0);

// A planned three-point reference as the tracker's task.
policy::TrackerTask TrackerTaskFrom(const planning::WaypointSet& waypoints);

struct TrackerMotionResult {
  bool ok = false;         // reached the final waypoint within its tolerance
  std::string error;       // why not (time limit, refused observation, motion fault, handoff)
  bool timed_out = false;  // stopped by the episode time limit only (no fault, no refusal)
  double duration_s = 0;   // machine clock, from the claim's acknowledgment [s]
  int steps = 0;
  double final_distance_m = 0;  // tip to the final waypoint at the end [m]
  double final_pitch_rad = 0;
};

// Hands authority to the tracker (velocity mode), runs `runner` on `task` until it is done
// (arrival, the episode time limit, or a refused observation), and leaves authority with the
// tracker (the next stage's handoff sends and confirms the terminal zero).
TrackerMotionResult RunTracker(MotionInterface* motion, policy::TrackerRunner* runner,
                               const policy::TrackerTask& task);

}  // namespace autodig::mission
