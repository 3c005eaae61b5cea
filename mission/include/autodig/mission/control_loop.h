// The one loop every mission controller runs on a core::Machine: claim the mode, then
// Read -> Step -> Write -> Cycle until the controller is done or a cycle cap is reached.
#pragma once

#include <string>

#include "autodig/core/machine.h"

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

}  // namespace autodig::mission
