// A dig skill in joystick semantics (normalized manual-mode actions), stepped once per control
// period: what ACT is to the mission (or any other learned or scripted dig and lift). The
// scheduler runs it through the MotionInterface (owner name(), CommandMode::kNormalized) in
// place of the built-in DigMethod, until done() or max_steps().
#pragma once

#include "autodig/core/state.h"

namespace autodig::mission {

class DigSkill {
 public:
  virtual ~DigSkill() = default;
  virtual const char* name() const = 0;
  // Begins a dig from `state` (the pre-dig pose).
  virtual void Start(const core::MachineState& state) = 0;
  // The normalized command for the coming control period.
  virtual core::Command Step(const core::MachineState& state) = 0;
  // The skill's own stopping rule (e.g. ACT's inactive chunk).
  virtual bool done() const = 0;
  // Cap in control periods (e.g. ACT's 130 steps); reaching it ends the dig normally.
  virtual int max_steps() const = 0;
};

}  // namespace autodig::mission
