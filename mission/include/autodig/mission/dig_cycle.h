// One scoop on any core::Machine: dig (Fixed Dig or the scripted reference dig) from the
// current pose, loaded carry to the truck, Fixed Dump. The caller puts the machine at the
// pre-dig pose first (PlanPreDigPose) and weighs the truck afterwards.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "autodig/hydraulics/machine_params.h"
#include "autodig/mission/fixed_dig.h"
#include "autodig/mission/motion_interface.h"
#include "autodig/mission/reference_dig.h"

namespace autodig::mission {

enum class DigMethod { kFixedDig, kReferenceDig };
const char* DigMethodName(DigMethod m);

struct DigCycleConfig {
  FixedDigConfig fixed_dig;
  ReferenceDigConfig reference_dig;
  FollowerConfig follower;
  CarryConfig carry;
  FixedDumpConfig fixed_dump;
  MotionInterfaceConfig motion;

  template <class A>
  void Serialize(A* a) {
    a->Visit("fixed_dig", &fixed_dig);
    a->Visit("reference_dig", &reference_dig);
    a->Visit("follower", &follower);
    a->Visit("carry", &carry);
    a->Visit("fixed_dump", &fixed_dump);
    a->Visit("motion", &motion);
  }
};

struct DigCycleResult {
  bool ok = false;
  std::string error;                          // first phase that failed and why
  double dig_s = 0, carry_s = 0, dump_s = 0;  // machine-clock durations [s]
  std::vector<StageReport> dig_stages;        // Fixed Dig only
  int follower_timeouts = 0;                  // reference dig + carry waypoints given up
  // Every transfer of command authority, in order: to the dig owner ("fixed_dig" or
  // "reference_dig"), dig -> "carry", carry -> "fixed_dump", and the dump's release (`to`
  // empty). The first has no terminal zero when the machine was not active before.
  std::vector<HandoffReport> handoffs;
};

// One phase of the cycle through the interface (each begins with a handoff to its owner).
struct PhaseRun {
  bool ok = false;
  std::string error;
  double duration_s = 0;            // machine clock, from the claim's acknowledgment [s]
  std::vector<StageReport> stages;  // Fixed Dig / Fixed Dump stages
  int follower_timeouts = 0;
};
// Dig: Fixed Dig (owner "fixed_dig", normalized) or the reference dig planned at target_xy /
// surface_z from the current joints (owner "reference_dig", velocity).
PhaseRun RunDigPhase(MotionInterface* motion, DigMethod method, const DigCycleConfig& config,
                     const hydraulics::MachineParams& machine_params, const planning::IkSolver& ik,
                     const Eigen::Vector2d& target_xy, double surface_z);
// The scripted loaded carry to config.carry's dump pose (owner "carry", velocity).
PhaseRun RunCarryPhase(MotionInterface* motion, const DigCycleConfig& config,
                       const hydraulics::MachineParams& machine_params,
                       const planning::IkSolver& ik);
// Fixed Dump (owner "fixed_dump", normalized), then authority released with a confirmed zero.
PhaseRun RunDumpPhase(MotionInterface* motion, const DigCycleConfig& config,
                      const hydraulics::MachineParams& machine_params);

// Phases are "dig", "carry", "dump"; `on_phase(name, begin)` is called before (begin = true)
// and after each (e.g. to record the bucket fill).
using PhaseCallback = std::function<void(const std::string& phase, bool begin)>;

// `target_xy` and `surface_z` place the reference dig (Fixed Dig ignores them: its set-points
// are absolute). Every phase runs through one MotionInterface (config.motion, the steady clock),
// so every phase change is a handoff; a failed one ends the cycle with the machine in safe zero.
DigCycleResult RunDigCycle(core::Machine* machine, DigMethod method, const DigCycleConfig& config,
                           const hydraulics::MachineParams& machine_params,
                           const planning::IkSolver& ik, const Eigen::Vector2d& target_xy,
                           double surface_z, const PhaseCallback& on_phase = {});
// The same through the caller's interface (its machine, clock and config; authority carried
// over from earlier stages is handed off like any other). config.motion is not used.
DigCycleResult RunDigCycle(MotionInterface* motion, DigMethod method, const DigCycleConfig& config,
                           const hydraulics::MachineParams& machine_params,
                           const planning::IkSolver& ik, const Eigen::Vector2d& target_xy,
                           double surface_z, const PhaseCallback& on_phase = {});

}  // namespace autodig::mission
