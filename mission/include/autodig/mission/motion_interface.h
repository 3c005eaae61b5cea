// The shared motion interface (paper, "Integrated operation and handoffs"): the one place where
// mission stages command a core::Machine. One owner holds command authority at a time; RL Tracker
// style owners send velocity references (CommandMode::kVelocity), ACT / Fixed Dig / Fixed Dump
// send normalized joystick actions (CommandMode::kNormalized). Both paths share the actuator
// limits, the command watchdog and the fault handling here; the direction mapping is the
// machine's own (both modes are in command direction, core/state.h, and the STM32 maps them).
//
// Handoff (STM32-LINK.md, "Modes and transitions"): authority is revoked from the outgoing owner,
// its terminal zero is written and the machine cycled until command_rx_seq reaches that zero's
// seq, then the incoming mode is claimed (core::Machine::Activate, an all-zero command) and the
// claim's acknowledgment awaited. Only then may the new owner Send; nothing nonzero is written
// before the claim is acknowledged. Every wait is bounded; a failed handoff leaves the machine in
// safe zero with a reason. Handoff time runs from the terminal-zero acknowledgment to the
// acknowledgment of the new owner's first nonzero command, on the machine clock
// (MachineState::stamp_s) and on an injectable monotonic clock (read when each state is read).
//
// A control loop is: Read(&state), policy, Send(owner, command), Cycle().
//
// Lifecycle of the authority: none (no owner yet, or released) -> owned (after a successful
// Handoff) -> revoked (a fault: non-finite command, watchdog, machine fault, refused command,
// acknowledgments that stopped) -> owned again only through Handoff.
//
// Send() and Cycle() do not allocate unless they record a fault (a test holds them to that);
// Handoff() and Release() allocate (their reports).
#pragma once

#include <cstdint>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/core/machine.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::mission {

struct MotionInterfaceConfig {
  // Command watchdog: the owner sent nothing for this long (machine clock) -> zeros and revoke
  // [s] (the STM32's 300 ms command timeout).
  double watchdog_s = 0.3;
  // Bounded waits of a handoff [s], counted in control periods (ceil(timeout / period)): the
  // outgoing terminal zero's acknowledgment, then the mode claim's.
  double zero_ack_timeout_s = 1.0;
  double claim_ack_timeout_s = 1.0;
  // While commands are outstanding, command_rx_seq must advance at least this often (machine
  // clock) [s], or the link is treated as failed (dropped acknowledgments).
  double ack_timeout_s = 0.5;

  template <class A>
  void Serialize(A* a) {
    a->Visit("watchdog_s", &watchdog_s, 0.01, 10.0);
    a->Visit("zero_ack_timeout_s", &zero_ack_timeout_s, 0.01, 30.0);
    a->Visit("claim_ack_timeout_s", &claim_ack_timeout_s, 0.01, 30.0);
    a->Visit("ack_timeout_s", &ack_timeout_s, 0.01, 30.0);
  }
};

// Shared actuator limits, in command direction: normalized actions are clamped to [-1, 1];
// velocity references per axis to [-speed_neg, speed_pos] (cylinder m/s, swing rad/s).
struct MotionLimits {
  core::AxisArray speed_pos{};
  core::AxisArray speed_neg{};
  // The machine's unloaded speed limits (hydraulics::DirectionParams::speed_limit).
  static MotionLimits FromParams(const hydraulics::MachineParams& params);
};

// Seconds on a monotonic clock (the Jetson's steady clock by default).
using MonotonicClock = std::function<double()>;
MonotonicClock SteadyClock();

// When an acknowledgment was first seen: the state's machine stamp and the monotonic clock when
// that state was read. NaN until seen.
struct AckTime {
  double machine_s = std::numeric_limits<double>::quiet_NaN();
  double monotonic_s = std::numeric_limits<double>::quiet_NaN();
  bool seen() const { return machine_s == machine_s; }
};

// One transfer of authority. `to` empty: a Release (terminal zero only).
struct HandoffReport {
  std::string from, to;  // owner names; "" = none
  core::CommandMode from_mode = core::CommandMode::kVelocity;
  core::CommandMode to_mode = core::CommandMode::kVelocity;
  bool ok = false;
  std::string error;  // why not ok
  // A terminal zero was written (the machine was active when the handoff began).
  bool terminal_zero = false;
  std::uint32_t zero_seq = 0, claim_seq = 0, first_nonzero_seq = 0;  // 0: none
  AckTime zero_ack, claim_ack, first_nonzero_ack;
  int zero_wait_periods = 0, claim_wait_periods = 0;  // control periods each wait took

  // Terminal-zero ack -> first-nonzero ack [s]; NaN until both are seen.
  double handoff_s() const { return first_nonzero_ack.machine_s - zero_ack.machine_s; }
  double handoff_monotonic_s() const {
    return first_nonzero_ack.monotonic_s - zero_ack.monotonic_s;
  }
  bool complete() const { return zero_ack.seen() && first_nonzero_ack.seen(); }
};

enum class FaultKind : std::uint8_t {
  kNone = 0,
  kNonFinite,      // the owner sent a NaN or an infinity
  kWatchdog,       // the owner sent nothing for watchdog_s
  kMachineFault,   // MachineState::fault_flags nonzero
  kLifecycle,      // the machine left kActive (or reported another mode) while owned
  kRefused,        // the machine refused a command or a mode claim
  kNoState,        // Read() failed
  kAckTimeout,     // command_rx_seq stopped advancing (dropped acknowledgments)
  kHandoffFailed,  // a bounded handoff wait ran out
};
const char* FaultKindName(FaultKind k);

struct Fault {
  FaultKind kind = FaultKind::kNone;
  std::string owner;   // who held authority ("" = none)
  std::string reason;  // what happened, with the field and the expectation
  double stamp_s = 0;  // machine clock [s]
};

enum class SendResult : std::uint8_t {
  kSent = 0,
  kNoAuthority,     // nobody owns the machine (not claimed yet, released or revoked)
  kWrongOwner,      // another owner holds authority; nothing written
  kWrongMode,       // the command is not of the owner's mode; nothing written
  kNonFinite,       // a zero was sent instead and authority revoked
  kMachineRefused,  // core::Machine::Write returned false; authority revoked
};
const char* SendResultName(SendResult r);

class MotionInterface {
 public:
  // Keeps `machine` (must outlive the interface). Throws std::invalid_argument naming the field
  // for a config value that is not finite and positive or a speed limit that is not positive.
  MotionInterface(core::Machine* machine, const hydraulics::MachineParams& params,
                  MotionInterfaceConfig config = {}, MonotonicClock clock = SteadyClock());

  // Transfers authority to `owner` in `mode` (see the file comment). Returns false with the
  // reason (also in the report and fault()) when a wait ran out, the machine refused or
  // reported a fault; the machine is then in safe zero and nobody owns it.
  bool Handoff(std::string_view owner, core::CommandMode mode, std::string* why = nullptr);
  // The owner gives authority up: its terminal zero is written and acknowledged (bounded as a
  // handoff's); the machine stays in its mode at zero. Returns false (and safe zero) on failure;
  // false without any effect if `owner` does not hold authority.
  bool Release(std::string_view owner, std::string* why = nullptr);

  // The command for the coming control period, by the current owner and of its mode. Values are
  // clamped to the shared limits (clamped_count() counts commands that were). A non-finite value:
  // a zero command is written instead, authority revoked to safe zero, the fault recorded.
  SendResult Send(std::string_view owner, const core::Command& command);

  // Ends the control period (core::Machine::Cycle), reads the state and checks it: machine fault
  // flags, a lifecycle or mode that left the owner's, stalled acknowledgments and the watchdog
  // each revoke authority (zero, then safe zero) and record a fault. Records the first-nonzero
  // acknowledgment of the latest handoff. Returns false if a fault was recorded in this call.
  bool Cycle();

  // Latest state (the one the last Cycle/Handoff read; read from the machine if none yet).
  bool Read(core::MachineState* state);

  // Revokes authority now: a zero of the owner's mode is written, the machine put into safe zero,
  // the fault recorded as `kind` with `reason`.
  void Revoke(FaultKind kind, const std::string& reason);

  bool owned() const { return owned_; }
  const std::string& owner() const { return owner_; }
  core::CommandMode mode() const { return mode_; }
  // Last fault (kind kNone if none yet); faults are not cleared by a later Handoff.
  const Fault& fault() const { return fault_; }
  int fault_count() const { return fault_count_; }
  int clamped_count() const { return clamped_count_; }
  const std::vector<HandoffReport>& handoffs() const { return handoffs_; }
  const MotionLimits& limits() const { return limits_; }
  const MotionInterfaceConfig& config() const { return cfg_; }
  core::Machine* machine() const { return machine_; }

 private:
  bool Refresh();  // machine->Read into state_, stamps the monotonic clock
  bool Acked(std::uint32_t seq) const;
  int WaitPeriods(double timeout_s) const;
  // Writes zeros of `mode` and cycles until `seq` is acknowledged or `periods` pass.
  bool AwaitAck(std::uint32_t seq, core::CommandMode mode, int periods, const char* what,
                AckTime* ack, int* waited, std::string* why);
  bool FailHandoff(HandoffReport* r, const std::string& why, std::string* out);
  void NoteWrite();

  core::Machine* machine_;
  MotionInterfaceConfig cfg_;
  MotionLimits limits_;
  MonotonicClock clock_;

  bool owned_ = false;
  std::string owner_;
  core::CommandMode mode_ = core::CommandMode::kVelocity;

  core::MachineState state_;
  bool have_state_ = false;
  double state_monotonic_s_ = 0;

  double last_send_stamp_ = 0;  // machine clock of the owner's last Send
  // Outstanding commands: the last written seq, and since when no acknowledgment progress.
  std::uint32_t last_written_seq_ = 0;
  bool outstanding_ = false;
  std::uint32_t progress_rx_seq_ = 0;
  double progress_stamp_ = 0;

  // The latest successful handoff awaits its owner's first nonzero acknowledgment.
  bool awaiting_first_nonzero_ = false;

  Fault fault_;
  int fault_count_ = 0;
  int clamped_count_ = 0;
  std::vector<HandoffReport> handoffs_;
};

}  // namespace autodig::mission
