// deploy::Stm32Machine: core::Machine over the STM32 serial link (STM32-LINK.md).
//
// Lifecycle (core::Lifecycle):
//  - kInactive until a mode claim is acknowledged: state is readable, every nonzero command is
//    refused (never sent).
//  - kActive after Activate(mode): the all-zero claim was acknowledged by a row with that
//    control_mode and command_rx_seq >= the claim's seq. Write() sends commands of that mode.
//  - kSafeZero after SafeZero(), a refused or non-finite command, a latched fault, or when the
//    controller reports mode 3 (its watchdog, a rejection): Write() is refused until the next
//    Activate(). Going to safe zero sends one all-zero command of the active mode (zero motion
//    at once) and then nothing, so that the STM32's 300-ms watchdog drops it to mode 3 -- unless
//    the controller is known to be in safe zero already (the latest row says control_mode 3, or
//    it rebooted): it rejects anything nonzero there, and a zero would be a new claim.
//
// Faults (latched until ClearFault(); reported by fault()): a row that does not parse (after
// the first valid one), a telemetry header that differs, a telemetry header after rows (the
// controller rebooted: its sequence numbers restart from zero and its swing angle from 0), a
// row whose control_seq is not newer than the last one (a late, repeated or out-of-order row:
// it is not taken into the state), a stale sensor_seq, estop, a fault
// bit other than kFaultCommandTimeout in fault_flags, an unexpected control_mode (one other than
// 3 and the claimed mode once a claim was sent), no telemetry for row_timeout_s, or a link
// error. A fault stops commanding motion (zero of the active mode, then silence) and refuses
// Activate() until cleared. fault_flags 0x10 with command_timed_out = 1 is the controller's
// idle state after a watchdog timeout or a rejected command: no fault, and not passed on in
// MachineState::fault_flags (MachineState::command_timed_out says it).
//
// The controller's own safe zero (control_mode 3 while this side is active: its 300-ms command
// timeout or a rejected command) is not a fault: the lifecycle goes to kSafeZero and
// stop_reason() says why; Write() then refuses until the next Activate(). Write() first takes
// in the rows already waiting (so that one reporting safe zero is seen before anything is
// sent), and refuses a nonzero command (sending a zero and going to safe zero) when this side
// sent nothing for the controller's command timeout (MachineParams::controller): the
// controller has dropped, or is about to drop, to safe zero and must be claimed again.
//
// Signs: Write() takes the project's convention (core::Command) and sends the wire's
// (InternalToWire); the state is in the project's convention too. The swing angle is unwrapped
// from the telemetry's [0, 360) into a continuous signed angle (UnwrapSwingDeg).
//
// Timing: every row is stamped on arrival with one monotonic clock (seconds of
// std::chrono::steady_clock); AckTime(seq) is when a row first carried command_rx_seq >= seq.
// Single-threaded: call from one thread. Read() does not block (it takes in whatever rows have
// arrived); Cycle() and Activate() block for at most their timeouts.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>

#include "autodig/core/kinematics.h"
#include "autodig/core/machine.h"
#include "autodig/deploy/link_protocol.h"
#include "autodig/deploy/serial_port.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::deploy {

struct Stm32MachineConfig {
  // STM32 control period [s].
  double control_period_s = 0.05;
  // Cycle() waits this long for the next row before it latches a fault [s].
  double row_timeout_s = 0.25;
  // Activate() waits this long for the claim's acknowledgment [s].
  double claim_timeout_s = 0.5;
  // A sensor_seq that has not advanced for this long (STM32 clock) is stale [s] (refresh 0.1).
  double max_sensor_age_s = 0.25;
  // Writes that cannot complete within this are a link fault [s].
  double write_timeout_s = 0.05;
};

// MachineState::fault_flags bit set while a deployment-side fault is latched (fault() says why);
// the STM32's own flags occupy the low bits.
inline constexpr std::uint32_t kDeployFaultFlag = 1u << 31;

class Stm32Machine : public core::Machine {
 public:
  // `link`: the Jetson end, already configured (OpenSerial). `params`: the machine's linkage
  // (encoder -> joints) and its actuator limits (Write() clamps to them).
  Stm32Machine(Fd link, hydraulics::MachineParams params, Stm32MachineConfig config = {},
               const core::Kinematics& kinematics = core::Kinematics::Default());

  bool Activate(core::CommandMode mode, std::string* why = nullptr) override;
  void Deactivate() override;
  void SafeZero() override;
  bool Read(core::MachineState* state) override;
  bool Write(const core::Command& command) override;
  void Cycle() override;
  double control_period_s() const override { return config_.control_period_s; }
  std::uint32_t last_command_seq() const override { return seq_; }

  // Waits up to timeout_s for the next row (false on timeout; no fault latched). For tools
  // that watch the link before claiming (autodig-deploy check).
  bool WaitRow(double timeout_s);

  // Latched fault, empty if none.
  const std::string& fault() const { return fault_; }
  bool faulted() const { return !fault_.empty(); }
  // Clears a latched fault (the operator's decision); the next Activate() may then claim.
  void ClearFault() {
    fault_.clear();
    state_.fault_flags &= ~kDeployFaultFlag;
  }
  // Why the last Write() returned false (empty after a successful one).
  const std::string& write_error() const { return write_error_; }
  // Why the lifecycle left kActive since the last successful Activate() (the first cause: a
  // fault, the controller's own safe zero, a refused command, SafeZero() or Deactivate()); empty
  // while active or before the first claim.
  const std::string& stop_reason() const { return stop_reason_; }
  // Rows dropped because their control_seq was not newer than the last one's.
  std::uint64_t old_rows() const { return old_rows_; }

  // Monotonic clock of the row stamps [s].
  static double Now();
  // When the command `seq` was sent / first acknowledged, on Now()'s clock.
  std::optional<double> SentTime(std::uint32_t seq) const;
  std::optional<double> AckTime(std::uint32_t seq) const;

  // The latest row that parsed and when it arrived; rows received so far; lines that did not
  // parse (those before the first valid row, e.g. a line cut by opening the port mid-stream,
  // are counted but not faults).
  const std::optional<TelemetryRow>& last_row() const { return last_row_; }
  double last_row_time_s() const { return last_row_time_s_; }
  std::uint64_t rows_received() const { return rows_; }
  std::uint64_t bad_lines() const { return bad_lines_; }
  core::Lifecycle lifecycle() const { return lifecycle_; }

  const hydraulics::Linkage& linkage() const { return linkage_; }

 private:
  struct Sent {
    std::uint32_t seq;
    double sent_s;
    std::optional<double> ack_s;
  };
  // Takes in every complete line waiting (up to timeout_s for the first); true if a row came.
  bool Pump(double timeout_s);
  void HandleLine(const std::string& line, double now_s);
  void HandleRow(const TelemetryRow& row, double now_s);
  void UpdateState(const TelemetryRow& row);
  void Fault(const std::string& why);
  void Stopped(const std::string& why);
  // Forgets the controller's sequence numbers and sensor history (after a reboot).
  void ResetStreamTracking();
  bool Send(core::CommandMode mode, const core::AxisArray& value, std::string* error);
  void StopMotion();

  Fd link_;
  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  Stm32MachineConfig config_;
  const core::Kinematics& kin_;
  LineReader reader_;

  core::Lifecycle lifecycle_ = core::Lifecycle::kInactive;
  core::CommandMode mode_ = core::CommandMode::kVelocity;  // claimed (or being claimed)
  bool claim_sent_ = false;
  std::optional<core::CommandMode> claiming_from_;  // the old mode while a claim is in flight
  std::uint32_t seq_ = 0;
  std::deque<Sent> sent_;

  std::optional<TelemetryRow> last_row_;
  double last_row_time_s_ = 0.0;
  std::uint64_t rows_ = 0, bad_lines_ = 0, old_rows_ = 0;
  std::optional<std::uint32_t> control_seq_;  // of the last row taken in
  std::uint32_t control_stamp_ms_ = 0;
  double last_send_s_ = 0;       // when the last command went out (Now())
  bool write_took_row_ = false;  // Write() took in a row since the last Cycle()
  // The controller is in safe zero (the latest row's control_mode 3, or it rebooted).
  bool controller_safe_ = false;
  // Stale-sensor tracking: the STM32 stamp at which sensor_seq last changed.
  std::uint32_t sensor_seq_ = 0;
  std::uint32_t sensor_changed_ms_ = 0;
  bool have_sensor_ = false;
  // The unwrapped swing angle of the last row [deg].
  std::optional<double> swing_deg_;

  core::MachineState state_;
  bool state_valid_ = false;
  // Previous sensor sample's tip and pitch, for the finite differences.
  Eigen::Vector3d prev_tip_ = Eigen::Vector3d::Zero();
  double prev_pitch_ = 0.0;
  std::uint32_t prev_sample_ms_ = 0;
  bool have_prev_sample_ = false;

  std::string fault_;
  std::string write_error_;
  std::string stop_reason_;
};

}  // namespace autodig::deploy
