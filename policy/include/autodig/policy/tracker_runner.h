// The RL Tracker on any core::Machine state stream: waypoint progress, the 38-D observation,
// the MLP and the action filter, stepped once per control period exactly as envs::TrackerEnv
// steps them in training (so a policy sees the same observation on the simulator, the emulator
// and the real machine). Nothing here knows where the state comes from.
#pragma once

#include "autodig/policy/mlp.h"
#include "autodig/policy/tracker.h"

namespace autodig::policy {

struct TrackerRunnerConfig {
  TrackerObsConfig obs;
  ActionFilterConfig filter;
  double episode_time_s = 20.0;  // the training episode length: the progress feature
  // Tracking time limit [s]; 0: episode_time_s. Longer limits (the machine's catalogs allow 60 s)
  // run on with the episode-progress feature held at 1, as the runtime clamps it.
  double timeout_s = 0.0;
  double control_period_s = 0.05;  // 20 Hz
};

class TrackerRunner {
 public:
  // `policy` must have kTrackerObsDim inputs and kTrackerActDim outputs (throws
  // std::invalid_argument otherwise, or for a non-positive period or episode time).
  TrackerRunner(const Mlp& policy, const TrackerRunnerConfig& config);

  // Begins `task` from `state` (the tip at the start is task.points[0]'s real counterpart).
  void Start(const TrackerTask& task, const core::MachineState& state);
  // One control period: updates progress with `state`, then (unless done) builds the
  // observation, runs the policy and returns the filtered velocity command. When done, or when
  // the observation is not finite (observation_refused()), returns an all-zero velocity command.
  // Does not allocate.
  core::Command Step(const core::MachineState& state);

  bool done() const { return done_; }
  bool success() const { return progress_.done(); }
  bool timed_out() const { return done_ && !progress_.done() && !refused_; }
  bool observation_refused() const { return refused_; }
  int steps() const { return steps_; }
  // Steps of the training episode (the progress feature's horizon) and of the time limit.
  int max_steps() const { return max_steps_; }
  int timeout_steps() const { return timeout_steps_; }
  const TrackerTask& task() const { return task_; }
  const TrackerProgress& progress() const { return progress_; }
  // Distance from the tip to the final waypoint at the last Step [m].
  double final_distance() const { return final_distance_; }
  const float* last_observation() const { return obs_; }

 private:
  const Mlp& policy_;
  TrackerRunnerConfig cfg_;
  ActionFilter filter_;
  TrackerTask task_;
  TrackerProgress progress_;
  core::AxisArray prev_action_{0, 0, 0, 0};
  float obs_[kTrackerObsDim] = {};
  float action_[kTrackerActDim] = {};
  int steps_ = 0, max_steps_ = 1, timeout_steps_ = 1;
  bool started_ = false, first_ = true, done_ = false, refused_ = false;
  double final_distance_ = 0;
};

}  // namespace autodig::policy
