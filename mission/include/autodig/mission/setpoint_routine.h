// Staged position-feedback routines in manual (normalized) command mode: the engine behind the
// paper's Fixed Dig and behind Fixed Dump. Each stage names normalized cylinder targets for its
// active axes; an active axis receives a signed constant action until it is within the
// tolerance, then zero for the rest of the stage (completion latches); inactive axes receive
// zero. A stage ends when every active axis is complete or at its timeout, followed by a zero
// hold. Timing uses the machine's clock (MachineState::stamp_s), so the routine behaves the same
// on the simulator and on the STM32 link.
#pragma once

#include <limits>
#include <string>
#include <vector>

#include "autodig/core/machine.h"
#include "autodig/hydraulics/linkage.h"

namespace autodig::mission {

// Target value of an axis that a stage does not move.
inline constexpr double kInactiveAxis = std::numeric_limits<double>::quiet_NaN();

struct SetpointStage {
  std::string name;
  // Target per axis [boom, stick, bucket, swing] in normalized positions
  // (hydraulics::Linkage::Normalize: stroke minimum -1, maximum +1; swing: yaw over its range);
  // NaN marks an inactive axis.
  core::AxisArray target{kInactiveAxis, kInactiveAxis, kInactiveAxis, kInactiveAxis};
  // Magnitude of the normalized manual action on active axes, (0, 1].
  double action = 0.5;
  // An axis is complete once |target - position| <= tolerance (normalized units).
  double tolerance = 0.07;
  // All-zero hold after the stage [s] (also after a timeout).
  double hold_s = 0.15;
  // The stage ends after this long even if an axis is incomplete [s].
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
  // Stage targets are clamped to [-1, 1]. Throws std::invalid_argument for an action outside
  // (0, 1], a negative tolerance, hold or timeout.
  SetpointRoutine(std::vector<SetpointStage> stages, const hydraulics::Linkage& linkage);

  // Restarts at the first stage (the next Step() starts its clock).
  void Start();
  // One control period: the latest state in, the normalized command for the next period out
  // (mode kNormalized). All zero once done(). Allocates only when a stage report is appended.
  core::Command Step(const core::MachineState& state);

  bool done() const { return stage_ >= int(stages_.size()); }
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
  int stage_ = 0;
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

// Claims manual mode, then Read -> Step -> Write -> Cycle until the routine is done, at most
// `max_cycles` control periods.
RoutineRun RunRoutine(core::Machine* machine, SetpointRoutine* routine, int max_cycles = 20000);

}  // namespace autodig::mission
