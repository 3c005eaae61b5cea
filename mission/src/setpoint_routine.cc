#include "autodig/mission/setpoint_routine.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "autodig/hydraulics/actuator.h"
#include "autodig/mission/control_loop.h"

namespace autodig::mission {
namespace {
// Clock comparisons tolerate the rounding of stamps that are sums of control periods.
constexpr double kClockEps = 1e-9;
}  // namespace

SetpointRoutine::SetpointRoutine(std::vector<SetpointStage> stages,
                                 const hydraulics::Linkage& linkage)
    : stages_(std::move(stages)), linkage_(linkage) {
  for (auto& s : stages_) {
    if (!(s.action > 0.0 && s.action <= 1.0))
      throw std::invalid_argument("mission: stage '" + s.name + "': action must be in (0, 1]");
    if (!(s.tolerance >= 0.0) || !(s.hold_s >= 0.0) || !(s.timeout_s >= 0.0))
      throw std::invalid_argument("mission: stage '" + s.name +
                                  "': tolerance, hold_s and timeout_s must be >= 0");
    for (double& t : s.target)
      if (!std::isnan(t)) t = std::clamp(t, -1.0, 1.0);
  }
  reports_.reserve(stages_.size());
  Start();
}

void SetpointRoutine::Start() {
  stage_ = 0;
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
  core::Command cmd = core::Command::Zero(core::CommandMode::kNormalized);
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
      // A positive action lengthens boom and stick, shortens the bucket (rate sign flipped).
      cmd.value[a] = (e > 0 ? 1.0 : -1.0) * hydraulics::kCommandToRate[a] * st.action;
    }
    const bool timed_out = s.stamp_s - stage_t0_ + kClockEps >= st.timeout_s;
    if (all_complete || timed_out) {
      FinishMotion(s, !all_complete);
      cmd = core::Command::Zero(core::CommandMode::kNormalized);
      continue;  // a zero hold of 0 s moves straight on
    }
    return cmd;
  }
  return cmd;
}

RoutineRun RunRoutine(core::Machine* machine, SetpointRoutine* routine, int max_cycles) {
  const LoopRun r = RunControlLoop(machine, core::CommandMode::kNormalized, routine, max_cycles,
                                   "cycle cap reached before the routine finished");
  return RoutineRun{r.ok, r.error, r.cycles, r.duration_s};
}

}  // namespace autodig::mission
