#include "autodig/policy/tracker_runner.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace autodig::policy {

TrackerRunner::TrackerRunner(const Mlp& policy, const TrackerRunnerConfig& config)
    : policy_(policy), cfg_(config), filter_(config.filter) {
  if (policy.obs_dim() != kTrackerObsDim || policy.act_dim() != kTrackerActDim)
    throw std::invalid_argument(
        "tracker runner: the policy has " + std::to_string(policy.obs_dim()) + " inputs and " +
        std::to_string(policy.act_dim()) + " outputs, expected " + std::to_string(kTrackerObsDim) +
        " and " + std::to_string(kTrackerActDim));
  if (!(cfg_.control_period_s > 0) || !(cfg_.episode_time_s > 0))
    throw std::invalid_argument("tracker runner: control_period_s and episode_time_s must be > 0");
  if (!(cfg_.timeout_s >= 0))
    throw std::invalid_argument("tracker runner: timeout_s must be >= 0 (0: episode_time_s)");
  const TrackerSteps steps =
      TrackerStepsFor(cfg_.episode_time_s, cfg_.timeout_s, cfg_.control_period_s);
  max_steps_ = steps.episode;
  timeout_steps_ = steps.timeout;
}

void TrackerRunner::Start(const TrackerTask& task, const core::MachineState& state) {
  if (task.points.size() < 2)
    throw std::invalid_argument("tracker runner: a task needs a start and at least one waypoint");
  task_ = task;
  progress_.Reset(task_, state.tip_pos_m);
  filter_.Reset();
  prev_action_ = {0, 0, 0, 0};
  steps_ = 0;
  started_ = true;
  first_ = true;
  done_ = refused_ = false;
  final_distance_ = (task_.points.back() - state.tip_pos_m).norm();
}

core::Command TrackerRunner::Step(const core::MachineState& state) {
  const core::Command zero = core::Command::Zero(core::CommandMode::kVelocity);
  if (!started_ || done_) return zero;
  // The environment updates progress after each period's cycle; the first Step sees the state
  // Start() already used.
  if (!first_) progress_.Update(task_, state.tip_pos_m);
  first_ = false;
  final_distance_ = (task_.points.back() - state.tip_pos_m).norm();
  if (progress_.done() || steps_ >= timeout_steps_) {
    done_ = true;
    return zero;
  }
  if (!BuildTrackerObservation(cfg_.obs, state, task_, progress_, double(steps_) / max_steps_,
                               prev_action_, obs_)) {
    refused_ = done_ = true;
    return zero;
  }
  policy_.Forward(obs_, action_);
  for (int i = 0; i < kTrackerActDim; ++i)
    prev_action_[i] = std::isfinite(action_[i]) ? std::clamp(double(action_[i]), -1.0, 1.0) : 0.0;
  ++steps_;
  return filter_.Apply(action_);
}

}  // namespace autodig::policy
