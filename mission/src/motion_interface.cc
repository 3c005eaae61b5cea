#include "autodig/mission/motion_interface.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace autodig::mission {
namespace {
// Clock comparisons tolerate the rounding of stamps that are sums of control periods.
constexpr double kClockEps = 1e-9;

const char* ModeName(core::CommandMode m) {
  return m == core::CommandMode::kNormalized ? "normalized" : "velocity";
}
const char* LifecycleName(core::Lifecycle l) {
  switch (l) {
    case core::Lifecycle::kInactive:
      return "inactive";
    case core::Lifecycle::kActive:
      return "active";
    case core::Lifecycle::kSafeZero:
      return "safe_zero";
  }
  return "unknown";
}
std::string Hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", v);
  return b;
}
std::string Seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f s", s);
  return b;
}
void CheckPositive(const char* field, double v) {
  if (!(std::isfinite(v) && v > 0.0))
    throw std::invalid_argument(std::string("mission: motion interface ") + field +
                                " must be finite and > 0, got " + std::to_string(v));
}
}  // namespace

MotionLimits MotionLimits::FromParams(const hydraulics::MachineParams& params) {
  MotionLimits l;
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    l.speed_pos[a] = params.hydraulics.axis[a].positive.speed_limit;
    l.speed_neg[a] = params.hydraulics.axis[a].negative.speed_limit;
  }
  return l;
}

MonotonicClock SteadyClock() {
  return [] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch())
        .count();
  };
}

const char* FaultKindName(FaultKind k) {
  switch (k) {
    case FaultKind::kNone:
      return "none";
    case FaultKind::kNonFinite:
      return "non_finite";
    case FaultKind::kWatchdog:
      return "watchdog";
    case FaultKind::kMachineFault:
      return "machine_fault";
    case FaultKind::kLifecycle:
      return "lifecycle";
    case FaultKind::kRefused:
      return "refused";
    case FaultKind::kNoState:
      return "no_state";
    case FaultKind::kAckTimeout:
      return "ack_timeout";
    case FaultKind::kHandoffFailed:
      return "handoff_failed";
  }
  return "unknown";
}

const char* SendResultName(SendResult r) {
  switch (r) {
    case SendResult::kSent:
      return "sent";
    case SendResult::kNoAuthority:
      return "no_authority";
    case SendResult::kWrongOwner:
      return "wrong_owner";
    case SendResult::kWrongMode:
      return "wrong_mode";
    case SendResult::kNonFinite:
      return "non_finite";
    case SendResult::kMachineRefused:
      return "machine_refused";
  }
  return "unknown";
}

MotionInterface::MotionInterface(core::Machine* machine, const hydraulics::MachineParams& params,
                                 MotionInterfaceConfig config, MonotonicClock clock)
    : machine_(machine),
      cfg_(config),
      limits_(MotionLimits::FromParams(params)),
      clock_(std::move(clock)) {
  if (machine_ == nullptr) throw std::invalid_argument("mission: motion interface needs a machine");
  if (!clock_) throw std::invalid_argument("mission: motion interface needs a monotonic clock");
  CheckPositive("watchdog_s", cfg_.watchdog_s);
  CheckPositive("zero_ack_timeout_s", cfg_.zero_ack_timeout_s);
  CheckPositive("claim_ack_timeout_s", cfg_.claim_ack_timeout_s);
  CheckPositive("ack_timeout_s", cfg_.ack_timeout_s);
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    const std::string axis(core::kAxisNames[a]);
    CheckPositive(("speed limit (positive) of " + axis).c_str(), limits_.speed_pos[a]);
    CheckPositive(("speed limit (negative) of " + axis).c_str(), limits_.speed_neg[a]);
  }
  CheckPositive("control period of the machine", machine_->control_period_s());
  handoffs_.reserve(16);
}

bool MotionInterface::Refresh() {
  if (!machine_->Read(&state_)) {
    have_state_ = false;
    return false;
  }
  have_state_ = true;
  state_monotonic_s_ = clock_();
  // Acknowledgment progress of outstanding commands.
  if (outstanding_) {
    if (Acked(last_written_seq_)) {
      outstanding_ = false;
    } else if (state_.command_rx_seq != progress_rx_seq_) {
      progress_rx_seq_ = state_.command_rx_seq;
      progress_stamp_ = state_.stamp_s;
    }
  }
  return true;
}

bool MotionInterface::Read(core::MachineState* state) {
  if (!have_state_ && !Refresh()) return false;
  *state = state_;
  return true;
}

bool MotionInterface::Acked(std::uint32_t seq) const {
  // Wrap-safe: the controller's seq has reached (or passed) `seq`.
  return have_state_ && static_cast<std::int32_t>(state_.command_rx_seq - seq) >= 0;
}

int MotionInterface::WaitPeriods(double timeout_s) const {
  return std::max(1, int(std::ceil(timeout_s / machine_->control_period_s() - kClockEps)));
}

void MotionInterface::NoteWrite() {
  last_written_seq_ = machine_->last_command_seq();
  if (!outstanding_) {
    outstanding_ = true;
    progress_rx_seq_ = have_state_ ? state_.command_rx_seq : 0;
    progress_stamp_ = have_state_ ? state_.stamp_s : 0.0;
  }
}

bool MotionInterface::AwaitAck(std::uint32_t seq, core::CommandMode mode, int periods,
                               const char* what, AckTime* ack, int* waited, std::string* why) {
  for (int k = 1; k <= periods; ++k) {
    machine_->Cycle();
    *waited = k;
    if (!Refresh()) {
      *why = std::string("no machine state while awaiting the ") + what + " acknowledgment";
      return false;
    }
    if (state_.fault_flags != 0) {
      *why = "the machine reports fault_flags " + Hex(state_.fault_flags) + " while awaiting the " +
             what + " acknowledgment";
      return false;
    }
    if (Acked(seq)) {
      ack->machine_s = state_.stamp_s;
      ack->monotonic_s = state_monotonic_s_;
      return true;
    }
    // Zeros keep the machine's own command timeout fed while the acknowledgment travels.
    if (k < periods) {
      if (!machine_->Write(core::Command::Zero(mode))) {
        *why = std::string("the machine refused a ") + ModeName(mode) +
               " zero while awaiting the " + what + " acknowledgment (lifecycle " +
               LifecycleName(state_.lifecycle) + ")";
        return false;
      }
      NoteWrite();
    }
  }
  *why = std::string(what) + " (command_seq " + std::to_string(seq) + ") not acknowledged within " +
         std::to_string(periods) + " control periods (" +
         Seconds(periods * machine_->control_period_s()) + "); command_rx_seq is " +
         std::to_string(state_.command_rx_seq);
  return false;
}

bool MotionInterface::FailHandoff(HandoffReport* r, const std::string& why, std::string* out) {
  r->ok = false;
  r->error = why;
  const std::string reason =
      (r->to.empty() ? "release by '" + r->from + "': " : "handoff to '" + r->to + "': ") + why;
  handoffs_.push_back(*r);
  Revoke(FaultKind::kHandoffFailed, reason);
  if (out) *out = reason;
  return false;
}

bool MotionInterface::Handoff(std::string_view owner, core::CommandMode mode, std::string* why) {
  if (owner.empty()) throw std::invalid_argument("mission: Handoff owner name must not be empty");
  HandoffReport r;
  r.from = owned_ ? owner_ : std::string();
  r.from_mode = owned_ ? mode_ : state_.mode;
  r.to = std::string(owner);
  r.to_mode = mode;
  const bool was_owned = owned_;
  // Authority is revoked from the outgoing owner first: its Sends are refused from here on.
  owned_ = false;
  awaiting_first_nonzero_ = false;
  if (!Refresh()) return FailHandoff(&r, "no machine state", why);
  if (state_.fault_flags != 0)
    return FailHandoff(&r, "the machine reports fault_flags " + Hex(state_.fault_flags), why);
  std::string w;
  if (state_.lifecycle == core::Lifecycle::kActive) {
    const core::CommandMode zero_mode = was_owned ? mode_ : state_.mode;
    r.from_mode = zero_mode;
    if (!machine_->Write(core::Command::Zero(zero_mode)))
      return FailHandoff(&r, "the machine refused the terminal zero", why);
    r.terminal_zero = true;
    r.zero_seq = machine_->last_command_seq();
    NoteWrite();
    if (!AwaitAck(r.zero_seq, zero_mode, WaitPeriods(cfg_.zero_ack_timeout_s), "terminal zero",
                  &r.zero_ack, &r.zero_wait_periods, &w))
      return FailHandoff(&r, w, why);
  }
  if (!machine_->Activate(mode, &w))
    return FailHandoff(&r, std::string(ModeName(mode)) + " mode claim refused: " + w, why);
  r.claim_seq = machine_->last_command_seq();
  NoteWrite();
  if (!AwaitAck(r.claim_seq, mode, WaitPeriods(cfg_.claim_ack_timeout_s), "mode claim",
                &r.claim_ack, &r.claim_wait_periods, &w))
    return FailHandoff(&r, w, why);
  if (state_.lifecycle != core::Lifecycle::kActive || state_.mode != mode)
    return FailHandoff(&r,
                       std::string("mode claim acknowledged but the machine reports lifecycle ") +
                           LifecycleName(state_.lifecycle) + ", mode " + ModeName(state_.mode) +
                           " (expected active, " + ModeName(mode) + ")",
                       why);
  owner_ = r.to;
  mode_ = mode;
  owned_ = true;
  last_send_stamp_ = state_.stamp_s;
  awaiting_first_nonzero_ = true;
  r.ok = true;
  handoffs_.push_back(std::move(r));
  return true;
}

bool MotionInterface::Release(std::string_view owner, std::string* why) {
  if (!owned_ || owner != owner_) {
    if (why)
      *why = "release by '" + std::string(owner) + "': " +
             (owned_ ? "authority is held by '" + owner_ + "'"
                     : std::string("nobody holds authority"));
    return false;
  }
  HandoffReport r;
  r.from = owner_;
  r.from_mode = mode_;
  r.to_mode = mode_;
  owned_ = false;
  awaiting_first_nonzero_ = false;
  if (!Refresh()) return FailHandoff(&r, "no machine state", why);
  if (state_.fault_flags != 0)
    return FailHandoff(&r, "the machine reports fault_flags " + Hex(state_.fault_flags), why);
  if (state_.lifecycle == core::Lifecycle::kActive) {
    if (!machine_->Write(core::Command::Zero(mode_)))
      return FailHandoff(&r, "the machine refused the terminal zero", why);
    r.terminal_zero = true;
    r.zero_seq = machine_->last_command_seq();
    NoteWrite();
    std::string w;
    if (!AwaitAck(r.zero_seq, mode_, WaitPeriods(cfg_.zero_ack_timeout_s), "terminal zero",
                  &r.zero_ack, &r.zero_wait_periods, &w))
      return FailHandoff(&r, w, why);
  }
  r.ok = true;
  handoffs_.push_back(std::move(r));
  return true;
}

SendResult MotionInterface::Send(std::string_view owner, const core::Command& command) {
  if (!owned_) return SendResult::kNoAuthority;
  if (owner != owner_) return SendResult::kWrongOwner;
  if (command.mode != mode_) return SendResult::kWrongMode;
  core::Command c = command;
  c.seq = 0;  // the machine numbers commands
  bool clamped = false;
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    double& v = c.value[a];
    if (!std::isfinite(v)) {
      Revoke(FaultKind::kNonFinite, "'" + owner_ + "' sent " + std::to_string(v) + " on " +
                                        std::string(core::kAxisNames[a]) +
                                        ", expected a finite value; a zero was sent instead");
      return SendResult::kNonFinite;
    }
    const double lo = mode_ == core::CommandMode::kNormalized ? -1.0 : -limits_.speed_neg[a];
    const double hi = mode_ == core::CommandMode::kNormalized ? 1.0 : limits_.speed_pos[a];
    if (v < lo || v > hi) {
      v = std::clamp(v, lo, hi);
      clamped = true;
    }
  }
  if (clamped) ++clamped_count_;
  if (!machine_->Write(c)) {
    Revoke(FaultKind::kRefused, "the machine refused a " + std::string(ModeName(mode_)) +
                                    " command of '" + owner_ + "' (lifecycle left active)");
    return SendResult::kMachineRefused;
  }
  NoteWrite();
  last_send_stamp_ = state_.stamp_s;
  if (awaiting_first_nonzero_ && !c.IsZero() && handoffs_.back().first_nonzero_seq == 0)
    handoffs_.back().first_nonzero_seq = machine_->last_command_seq();
  return SendResult::kSent;
}

bool MotionInterface::Cycle() {
  machine_->Cycle();
  if (!Refresh()) {
    Revoke(FaultKind::kNoState, "no machine state after the control period");
    return false;
  }
  if (awaiting_first_nonzero_) {
    HandoffReport& r = handoffs_.back();
    if (r.first_nonzero_seq != 0 && Acked(r.first_nonzero_seq)) {
      r.first_nonzero_ack.machine_s = state_.stamp_s;
      r.first_nonzero_ack.monotonic_s = state_monotonic_s_;
      awaiting_first_nonzero_ = false;
    }
  }
  if (!owned_) return true;
  if (state_.fault_flags != 0) {
    Revoke(FaultKind::kMachineFault,
           "the machine reports fault_flags " + Hex(state_.fault_flags) + " (expected 0)");
    return false;
  }
  if (state_.stamp_s - last_send_stamp_ + kClockEps >= cfg_.watchdog_s) {
    Revoke(FaultKind::kWatchdog, "'" + owner_ + "' sent no command for " +
                                     Seconds(state_.stamp_s - last_send_stamp_) + " (watchdog_s " +
                                     Seconds(cfg_.watchdog_s) + ")");
    return false;
  }
  if (state_.lifecycle != core::Lifecycle::kActive || state_.mode != mode_) {
    Revoke(FaultKind::kLifecycle,
           std::string("the machine reports lifecycle ") + LifecycleName(state_.lifecycle) +
               ", mode " + ModeName(state_.mode) + (state_.command_timed_out ? ", timed out" : "") +
               " (expected active, " + ModeName(mode_) + ")");
    return false;
  }
  if (outstanding_ && state_.stamp_s - progress_stamp_ + kClockEps >= cfg_.ack_timeout_s) {
    Revoke(FaultKind::kAckTimeout, "command_rx_seq stuck at " +
                                       std::to_string(state_.command_rx_seq) + " for " +
                                       Seconds(state_.stamp_s - progress_stamp_) +
                                       " with command_seq " + std::to_string(last_written_seq_) +
                                       " sent (ack_timeout_s " + Seconds(cfg_.ack_timeout_s) + ")");
    return false;
  }
  return true;
}

void MotionInterface::Revoke(FaultKind kind, const std::string& reason) {
  fault_.kind = kind;
  fault_.owner = owned_ ? owner_ : std::string();
  fault_.reason = reason;
  fault_.stamp_s = have_state_ ? state_.stamp_s : 0.0;
  ++fault_count_;
  // Zero first (what the wire sees), then hold every axis at zero on the machine.
  const core::CommandMode zero_mode = owned_ ? mode_ : state_.mode;
  if (have_state_ && state_.lifecycle == core::Lifecycle::kActive)
    machine_->Write(core::Command::Zero(zero_mode));
  machine_->SafeZero();
  owned_ = false;
  awaiting_first_nonzero_ = false;
  outstanding_ = false;
}

}  // namespace autodig::mission
