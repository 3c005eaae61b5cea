// Staged position-feedback routines as the machine's runtime runs Fixed Dig and Fixed Dump
// (MACHINE-FACTS, "The runtime's normalized cylinder units"): each stage names targets for its
// active axes in the runtime's normalized units (hydraulics::Linkage::Normalize, +1 at the short
// end); per active axis e = target - n, zero while |e| <= tolerance (completion latches),
// otherwise a velocity command of fraction clamp(gain |e|, min, max) of that direction's speed
// limit, in the direction that moves n toward the target; inactive axes receive zero. A stage
// ends when every active axis is complete, followed by a zero hold. A stage that is not
// complete within its timeout is a terminal failure: after its zero hold the routine stops
// there and does not advance. Timing uses the machine's clock (MachineState::stamp_s), so the
// routine behaves the same on the simulator and on the STM32 link.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "autodig/core/machine.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/planning/dls.h"

namespace autodig::mission {

// Target value of an axis that a stage does not move.
inline constexpr double kInactiveAxis = std::numeric_limits<double>::quiet_NaN();

struct SetpointStage {
  std::string name;
  // Target per axis [boom, stick, bucket, swing] in the runtime's normalized units
  // (hydraulics::Linkage::Normalize: +1 at the short end; swing: yaw over its limit); NaN marks
  // an inactive axis.
  core::AxisArray target{kInactiveAxis, kInactiveAxis, kInactiveAxis, kInactiveAxis};
  // Commanded fraction of the direction's speed limit: clamp(gain |e|, min_speed, max_speed),
  // within (0, 1]. The runtime's: clamp(1.5 |e|, 0.5, 0.5) = 0.5.
  double gain = 1.5;
  double min_speed = 0.5;
  double max_speed = 0.5;
  // An axis is complete once |target - position| <= tolerance (normalized units).
  double tolerance = 0.07;
  // All-zero hold after the stage [s] (also after a timeout).
  double hold_s = 0.15;
  // A stage still incomplete after this long fails the routine [s].
  double timeout_s = 10.0;
};

// What happened in one stage.
struct StageReport {
  std::string name;
  bool timed_out = false;
  double duration_s = 0;  // from the stage's first command to the end of its motion [s]
  core::AxisArray final_error{0, 0, 0, 0};  // target - position at the end (0 if inactive)
};

class SetpointRoutine {
 public:
  // Stage targets are clamped to [-1, 1]. `limits` gives the speed limit of each command
  // direction (planning::AxisLimitsFromParams). Throws std::invalid_argument for speeds outside
  // (0, 1] or min above max, a negative gain, tolerance, hold or timeout.
  SetpointRoutine(std::vector<SetpointStage> stages, const hydraulics::Linkage& linkage,
                  const planning::AxisLimits& limits);

  // Restarts at the first stage (the next Step() starts its clock).
  void Start();
  // One control period: the latest state in, the velocity command for the next period out
  // (mode kVelocity, core::Command's signs). All zero once done(). Allocates only when a stage
  // report is appended.
  core::Command Step(const core::MachineState& state);

  // Finished: every stage completed, or one timed out (failed()).
  bool done() const { return failed_ || stage_ >= int(stages_.size()); }
  // A stage timed out; the routine stopped at it (reports().back() is that stage).
  bool failed() const { return failed_; }
  int stage_index() const { return stage_; }
  bool holding() const { return holding_; }
  const std::vector<SetpointStage>& stages() const { return stages_; }
  const std::vector<StageReport>& reports() const { return reports_; }
  bool any_timed_out() const;
  // Normalized positions of a state, axis order [boom, stick, bucket, swing].
  core::AxisArray Normalized(const core::MachineState& state) const;

 private:
  void FinishMotion(const core::MachineState& state, bool timed_out);

  std::vector<SetpointStage> stages_;
  hydraulics::Linkage linkage_;
  planning::AxisLimits limits_;
  int stage_ = 0;
  bool failed_ = false;
  bool started_ = false;  // the current stage's clock is running
  bool holding_ = false;
  double stage_t0_ = 0, hold_t0_ = 0;
  std::array<bool, core::kNumAxes> complete_{};
  std::vector<StageReport> reports_;
};

// Result of driving a routine on a machine.
struct RoutineRun {
  bool ok = false;
  std::string error;  // why not ok (activation refused, no state, cycle cap reached)
  int cycles = 0;
  double duration_s = 0;  // machine clock [s]
};

// Claims velocity mode, then Read -> Step -> Write -> Cycle until the routine is done, at most
// `max_cycles` control periods; not ok if a stage timed out (the error names it).
RoutineRun RunRoutine(core::Machine* machine, SetpointRoutine* routine, int max_cycles = 20000);

// "stage '<name>' not complete after <t> s (terminal)" for a failed() routine.
std::string TimeoutError(const SetpointRoutine& routine);

}  // namespace autodig::mission
