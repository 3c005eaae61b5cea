// The one plant interface. The simulator (sim::SimMachine), the STM32 serial link
// (deploy::Stm32Machine) and test doubles implement it; schedulers, policies and planners see
// only this.
#pragma once

#include <cstdint>
#include <string>

#include "autodig/core/state.h"

namespace autodig::core {

class Machine {
 public:
  virtual ~Machine() = default;

  // Lifecycle transitions (see Lifecycle for what each state allows). Activate() claims the
  // given command mode with an all-zero command and returns false with a reason on failure.
  virtual bool Activate(CommandMode mode, std::string* why = nullptr) = 0;
  virtual void Deactivate() = 0;
  // Holds every axis at zero motion until the next Activate().
  virtual void SafeZero() = 0;

  // Latest state (does not block). Returns false if no valid state is available.
  virtual bool Read(MachineState* state) = 0;
  // Command for the coming control period. The implementation numbers commands itself (the
  // link layer's command_seq); the caller's `seq` is ignored. Returns false (and drops to safe
  // zero, as the STM32 does) if the command is of another mode than the active one and nonzero, or
  // not finite.
  virtual bool Write(const Command& command) = 0;
  // Ends the current control period: the simulator advances its physics by one period; the
  // STM32 link waits for the next telemetry row.
  virtual void Cycle() = 0;

  // Control period [s] (0.05 s at 20 Hz on the real machine).
  virtual double control_period_s() const = 0;

  // The command_seq this implementation gave the last command it sent (a mode claim
  // included); 0 before the first. A command is acknowledged once MachineState::command_rx_seq
  // reaches it (handoff timing and zero confirmation, STM32-LINK.md).
  virtual std::uint32_t last_command_seq() const = 0;
};

}  // namespace autodig::core
