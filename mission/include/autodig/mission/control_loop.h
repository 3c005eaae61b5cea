// The one loop every mission controller runs on a core::Machine: claim the mode, then
// Read -> Step -> Write -> Cycle until the controller is done or a cycle cap is reached.
// RunOwnedLoop is the same loop through the shared MotionInterface: a handoff to the
// controller's owner name first, then Read -> Step -> Send -> Cycle.
#pragma once

#include <string>
#include <string_view>

#include "autodig/core/machine.h"
#include "autodig/mission/motion_interface.h"

namespace autodig::mission {

struct LoopRun {
  bool ok = false;
  std::string error;  // why not ok (activation refused, no state, refused command, cap)
  int cycles = 0;
  double duration_s = 0;  // machine clock [s]
};

// Controller: `void Start()`, `core::Command Step(const core::MachineState&)`, `bool done()`.
template <class Controller>
LoopRun RunControlLoop(core::Machine* machine, core::CommandMode mode, Controller* controller,
                       int max_cycles, const char* unfinished) {
  LoopRun run;
  std::string why;
  if (!machine->Activate(mode, &why)) {
    run.error = std::string(mode == core::CommandMode::kNormalized ? "manual" : "velocity") +
                " mode refused: " + why;
    return run;
  }
  controller->Start();
  core::MachineState s;
  if (!machine->Read(&s)) {
    run.error = "no machine state";
    return run;
  }
  const double t0 = s.stamp_s;
  for (; run.cycles < max_cycles; ++run.cycles) {
    if (!machine->Read(&s)) {
      run.error = "no machine state";
      return run;
    }
    const core::Command cmd = controller->Step(s);
    if (controller->done()) break;
    if (!machine->Write(cmd)) {
      run.error = "the machine refused a command (lifecycle left active)";
      return run;
    }
    machine->Cycle();
  }
  run.duration_s = s.stamp_s - t0;
  run.ok = controller->done();
  if (!run.ok) run.error = unfinished;
  return run;
}

// Handoff(owner, mode) on `motion` (terminal zero of the outgoing owner acknowledged, mode
// claimed and acknowledged), then the loop. The phase's clock starts at the claim's
// acknowledgment. The owner keeps authority afterwards (the next Handoff or Release takes it).
template <class Controller>
LoopRun RunOwnedLoop(MotionInterface* motion, std::string_view owner, core::CommandMode mode,
                     Controller* controller, int max_cycles, const char* unfinished) {
  LoopRun run;
  std::string why;
  if (!motion->Handoff(owner, mode, &why)) {
    run.error = why;
    return run;
  }
  controller->Start();
  core::MachineState s;
  if (!motion->Read(&s)) {
    run.error = "no machine state";
    return run;
  }
  const double t0 = s.stamp_s;
  for (; run.cycles < max_cycles; ++run.cycles) {
    motion->Read(&s);
    const core::Command cmd = controller->Step(s);
    if (controller->done()) break;
    const SendResult sent = motion->Send(owner, cmd);
    if (sent != SendResult::kSent) {
      run.error = std::string("command not sent (") + SendResultName(sent) + ")";
      if (sent == SendResult::kNonFinite || sent == SendResult::kMachineRefused)
        run.error += ": " + motion->fault().reason;
      run.duration_s = s.stamp_s - t0;
      return run;
    }
    if (!motion->Cycle()) {
      run.error = "motion stopped: " + motion->fault().reason;
      motion->Read(&s);
      run.duration_s = s.stamp_s - t0;
      return run;
    }
  }
  run.duration_s = s.stamp_s - t0;
  run.ok = controller->done();
  if (!run.ok) run.error = unfinished;
  return run;
}

}  // namespace autodig::mission
