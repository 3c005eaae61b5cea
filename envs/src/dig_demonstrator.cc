#include "autodig/envs/dig_demonstrator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "autodig/hydraulics/actuator.h"

namespace autodig::envs {

core::AxisArray JoystickForVelocity(const hydraulics::MachineParams& machine,
                                    const core::AxisArray& v, double dead_zone_step,
                                    double min_speed_fraction) {
  core::AxisArray a{0, 0, 0, 0};
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    if (!std::isfinite(v[i]) || v[i] == 0.0) continue;
    const bool pos = v[i] > 0;
    const hydraulics::DirectionParams& d = machine.hydraulics.axis[i].dir(pos);
    const double mag = std::min(std::abs(v[i]) / d.valve_speed(), 1.0);
    if (mag < min_speed_fraction) continue;
    double u = d.dead_zone + mag * (1.0 - d.dead_zone);
    u = std::max(u, machine.controller.manual_dead_zone[i] + dead_zone_step);
    a[i] = std::copysign(std::min(u, 1.0), v[i]);
  }
  return a;
}

DigDemonstrator::DigDemonstrator(const hydraulics::MachineParams& machine,
                                 DigDemonstratorConfig config)
    : machine_(machine),
      linkage_(machine.linkage),
      config_(std::move(config)),
      limits_(planning::AxisLimitsFromParams(machine)) {
  if (config_.use_speed_limits)
    for (std::size_t a = 0; a < core::kNumAxes; ++a)
      config_.follower.max_speed[a] = std::max(limits_.speed_pos[a], limits_.speed_neg[a]);
}

bool DigDemonstrator::Start(const DigTask& task, const core::MachineState& state,
                            const planning::IkSolver& ik, std::string* why) {
  const mission::PlannedPath plan = mission::PlanReferenceDig(
      config_.dig, ik, linkage_, task.target_xy, task.surface_z, planning::JointsOf(state));
  follower_.reset();
  v_ref_ = {0, 0, 0, 0};
  tail_left_ = config_.tail_zero_steps;
  if (!plan.ok) {
    if (why) *why = "reference dig plan: " + plan.error;
    return false;
  }
  // No limits given to the follower: its output is the plain rate (the velocity-mode dead-zone
  // compensation belongs to the STM32's velocity loop, not to joystick actions).
  follower_ = std::make_unique<mission::WaypointFollower>(plan.waypoints, config_.follower);
  follower_->Start();
  return true;
}

core::AxisArray DigDemonstrator::Act(const core::MachineState& state) {
  if (!follower_) throw std::logic_error("DigDemonstrator::Act before a successful Start");
  v_ref_ = {0, 0, 0, 0};
  if (follower_->done()) {
    if (tail_left_ > 0) --tail_left_;
    return {0, 0, 0, 0};
  }
  core::AxisArray v = follower_->Step(state).value;
  if (follower_->done()) {  // this period reached the last waypoint: v is zero, a tail step
    if (tail_left_ > 0) --tail_left_;
    return {0, 0, 0, 0};
  }
  if (config_.use_speed_limits) planning::ScaleToLimits(limits_, &v);
  v_ref_ = v;
  core::AxisArray a =
      JoystickForVelocity(machine_, v, config_.dead_zone_step, config_.min_speed_fraction);
  if (config_.feedback_gain > 0) {
    for (std::size_t i = 0; i < core::kNumCylinders; ++i) {
      if (a[i] == 0.0) continue;
      const double measured = state.cyl_vel_mps[i] * hydraulics::kCommandToRate[i];
      const double limit = machine_.hydraulics.axis[i].dir(v[i] > 0).speed_limit;
      const double b = a[i] + config_.feedback_gain * (v[i] - measured) / limit;
      // Feedback may slow an axis down to a stop but never reverses it.
      a[i] = v[i] > 0 ? std::clamp(b, 0.0, 1.0) : std::clamp(b, -1.0, 0.0);
      if (std::abs(a[i]) <= machine_.controller.manual_dead_zone[i]) a[i] = 0.0;
    }
  }
  return a;
}

bool DigDemonstrator::done() const { return follower_ && follower_->done() && tail_left_ == 0; }

int DigDemonstrator::waypoints() const {
  return follower_ ? int(follower_->waypoints().size()) : 0;
}

int DigDemonstrator::waypoint_index() const { return follower_ ? follower_->index() : 0; }

std::string DigDemonstrator::waypoint_label() const {
  if (!follower_ || follower_->done()) return "";
  return follower_->waypoints()[std::size_t(follower_->index())].label;
}

int DigDemonstrator::follower_timeouts() const { return follower_ ? follower_->timeouts() : 0; }

DemoRollout RunDemonstration(
    DigEnv* env, DigDemonstrator* demo, std::uint64_t seed,
    const std::function<void(const DigObservation&, const core::AxisArray&)>& on_step) {
  DemoRollout r;
  env->Reset(seed);
  r.task = env->task();
  if (!demo->Start(env->task(), env->observation().state, env->ik(), &r.error)) {
    r.payload_kg = env->payload_kg();
    return r;
  }
  r.ok = true;
  while (!env->done() && !demo->done()) {
    const DigObservation before = env->observation();  // Step overwrites it
    env->Step(demo->Act(before.state));
    ++r.steps;
    if (on_step) on_step(before, env->last_action());
    if (r.dig_end_step < 0 && demo->dig_done()) r.dig_end_step = r.steps;
  }
  r.finished = demo->done();
  r.payload_kg = env->payload_kg();
  r.follower_timeouts = demo->follower_timeouts();
  return r;
}

}  // namespace autodig::envs
