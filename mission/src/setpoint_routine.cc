#include "autodig/mission/setpoint_routine.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "autodig/hydraulics/actuator.h"
#include "autodig/mission/control_loop.h"

namespace autodig::mission {
namespace {
// Clock comparisons tolerate the rounding of stamps that are sums of control periods.
constexpr double kClockEps = 1e-9;
}  // namespace

SetpointRoutine::SetpointRoutine(std::vector<SetpointStage> stages,
                                 const hydraulics::Linkage& linkage,
                                 const planning::AxisLimits& limits)
    : stages_(std::move(stages)), linkage_(linkage), limits_(limits) {
  for (auto& s : stages_) {
    if (!(s.min_speed > 0.0 && s.max_speed <= 1.0 && s.min_speed <= s.max_speed))
      throw std::invalid_argument("mission: stage '" + s.name +
                                  "': speeds must satisfy 0 < min_speed <= max_speed <= 1");
    if (!(s.gain >= 0.0) || !(s.tolerance >= 0.0) || !(s.hold_s >= 0.0) || !(s.timeout_s >= 0.0))
      throw std::invalid_argument("mission: stage '" + s.name +
                                  "': gain, tolerance, hold_s and timeout_s must be >= 0");
    for (double& t : s.target)
      if (!std::isnan(t)) t = std::clamp(t, -1.0, 1.0);
  }
  reports_.reserve(stages_.size());
  Start();
}

void SetpointRoutine::Start() {
  stage_ = 0;
  failed_ = false;
  started_ = false;
  holding_ = false;
  complete_.fill(false);
  reports_.clear();
}

bool SetpointRoutine::any_timed_out() const {
  for (const auto& r : reports_)
    if (r.timed_out) return true;
  return false;
}

core::AxisArray SetpointRoutine::Normalized(const core::MachineState& s) const {
  core::AxisArray n;
  for (std::size_t a = 0; a < core::kNumCylinders; ++a)
    n[a] = linkage_.Normalize(core::Axis(a), s.cyl_pos_m[a]);
  n[core::kSwing] = linkage_.Normalize(core::kSwing, s.swing_rad);
  return n;
}

void SetpointRoutine::FinishMotion(const core::MachineState& s, bool timed_out) {
  const SetpointStage& st = stages_[stage_];
  StageReport r;
  r.name = st.name;
  r.timed_out = timed_out;
  r.duration_s = s.stamp_s - stage_t0_;
  const core::AxisArray n = Normalized(s);
  for (std::size_t a = 0; a < core::kNumAxes; ++a)
    r.final_error[a] = std::isnan(st.target[a]) ? 0.0 : st.target[a] - n[a];
  reports_.push_back(r);
  holding_ = true;
  hold_t0_ = s.stamp_s;
}

core::Command SetpointRoutine::Step(const core::MachineState& s) {
  core::Command cmd = core::Command::Zero(core::CommandMode::kVelocity);
  while (!done()) {
    const SetpointStage& st = stages_[stage_];
    if (!started_) {
      started_ = true;
      holding_ = false;
      stage_t0_ = s.stamp_s;
      complete_.fill(false);
    }
    if (holding_) {
      if (s.stamp_s - hold_t0_ + kClockEps < st.hold_s) return cmd;  // zero hold
      if (reports_.back().timed_out) {
        failed_ = true;  // terminal: stop at this stage after its zero hold
        return cmd;
      }
      ++stage_;
      started_ = false;
      continue;  // the next stage commands in this same period
    }
    const core::AxisArray n = Normalized(s);
    bool all_complete = true;
    for (std::size_t a = 0; a < core::kNumAxes; ++a) {
      if (std::isnan(st.target[a])) continue;
      const double e = st.target[a] - n[a];
      if (!complete_[a] && std::abs(e) <= st.tolerance) complete_[a] = true;
      if (complete_[a]) continue;
      all_complete = false;
      // Raising n shortens a cylinder (NormalizedPerMetre < 0; swing: raises the yaw); the
      // command's sign follows from the rate sign of its axis (positive bucket shortens).
      const double rate_sign =
          (e > 0 ? 1.0 : -1.0) * (linkage_.NormalizedPerMetre(core::Axis(a)) > 0 ? 1.0 : -1.0);
      const double dir = rate_sign * hydraulics::kCommandToRate[a];
      const double fraction = std::clamp(st.gain * std::abs(e), st.min_speed, st.max_speed);
      cmd.value[a] = dir * fraction * (dir > 0 ? limits_.speed_pos[a] : limits_.speed_neg[a]);
    }
    const bool timed_out = !all_complete && s.stamp_s - stage_t0_ + kClockEps >= st.timeout_s;
    if (timed_out) {
      // Terminal: zero, the stage's zero hold, then the routine stops here (failed()).
      FinishMotion(s, true);
      return core::Command::Zero(core::CommandMode::kVelocity);
    }
    if (all_complete) {
      FinishMotion(s, false);
      cmd = core::Command::Zero(core::CommandMode::kVelocity);
      continue;  // a zero hold of 0 s moves straight on
    }
    return cmd;
  }
  return cmd;
}

std::string TimeoutError(const SetpointRoutine& routine) {
  const StageReport& r = routine.reports().back();
  char buf[160];
  std::snprintf(buf, sizeof buf, "stage '%s' not complete after %.1f s (terminal)", r.name.c_str(),
                r.duration_s);
  return buf;
}

RoutineRun RunRoutine(core::Machine* machine, SetpointRoutine* routine, int max_cycles) {
  const LoopRun r = RunControlLoop(machine, core::CommandMode::kVelocity, routine, max_cycles,
                                   "cycle cap reached before the routine finished");
  RoutineRun out{r.ok, r.error, r.cycles, r.duration_s};
  if (out.ok && routine->failed()) {
    out.ok = false;
    out.error = TimeoutError(*routine);
  }
  return out;
}

}  // namespace autodig::mission
