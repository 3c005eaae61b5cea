#include "autodig/deploy/stm32_machine.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

namespace autodig::deploy {
namespace {

using core::kNumAxes;
using core::kNumCylinders;

bool SeqReached(std::uint32_t rx, std::uint32_t seq) {
  return static_cast<std::int32_t>(rx - seq) >= 0;
}

const char* ModeName(core::CommandMode m) {
  return m == core::CommandMode::kNormalized ? "manual" : "velocity";
}

std::uint32_t WireMode(core::CommandMode m) { return m == core::CommandMode::kNormalized ? 1 : 2; }

std::string Hex(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%x", v);
  return b;
}

constexpr std::size_t kMaxSentKept = 4096;

}  // namespace

double Stm32Machine::Now() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

Stm32Machine::Stm32Machine(Fd link, hydraulics::MachineParams params, Stm32MachineConfig config,
                           const core::Kinematics& kinematics)
    : link_(std::move(link)),
      params_(std::move(params)),
      linkage_(params_.linkage),
      config_(config),
      kin_(kinematics),
      reader_(link_.get()) {
  if (!link_.valid()) throw std::invalid_argument("Stm32Machine: the link fd is not open");
  auto positive = [](double v, const char* field) {
    if (!(v > 0.0 && v <= 10.0))
      throw std::invalid_argument(std::string("Stm32Machine config: ") + field +
                                  ": expected a time in (0, 10] s");
  };
  positive(config_.control_period_s, "control_period_s");
  positive(config_.row_timeout_s, "row_timeout_s");
  positive(config_.claim_timeout_s, "claim_timeout_s");
  positive(config_.max_sensor_age_s, "max_sensor_age_s");
  positive(config_.write_timeout_s, "write_timeout_s");
}

std::optional<double> Stm32Machine::SentTime(std::uint32_t seq) const {
  for (const Sent& s : sent_)
    if (s.seq == seq) return s.sent_s;
  return std::nullopt;
}

std::optional<double> Stm32Machine::AckTime(std::uint32_t seq) const {
  for (const Sent& s : sent_)
    if (s.seq == seq) return s.ack_s;
  return std::nullopt;
}

void Stm32Machine::Stopped(const std::string& why) {
  if (lifecycle_ == core::Lifecycle::kActive && stop_reason_.empty()) stop_reason_ = why;
}

void Stm32Machine::Fault(const std::string& why) {
  if (!fault_.empty()) return;  // the first cause is the one reported
  fault_ = why;
  Stopped("fault: " + why);
  StopMotion();
  lifecycle_ = core::Lifecycle::kSafeZero;
  state_.lifecycle = lifecycle_;
  state_.fault_flags |= kDeployFaultFlag;
}

void Stm32Machine::StopMotion() {
  if (lifecycle_ != core::Lifecycle::kActive) return;
  lifecycle_ = core::Lifecycle::kSafeZero;  // before sending: no recursion through Fault
  // Already in safe zero (the latest row says so, or it rebooted): it rejects anything nonzero,
  // and a zero would be a new claim.
  if (controller_safe_) return;
  std::string error;
  if (!Send(mode_, {0, 0, 0, 0}, &error)) Fault("link: cannot send the stopping zero: " + error);
}

// `value` in the project's signs; the wire's are applied here, at the link.
bool Stm32Machine::Send(core::CommandMode mode, const core::AxisArray& value, std::string* error) {
  WireCommand wc;
  wc.mode = mode;
  wc.value = InternalToWire(mode, value);
  wc.seq = ++seq_;
  const double now = Now();
  wc.source_stamp_ms =
      static_cast<std::uint32_t>(static_cast<std::uint64_t>(std::llround(now * 1e3)) & 0xffffffffu);
  const std::string line = EncodeCommand(wc) + "\n";
  sent_.push_back(Sent{wc.seq, now, std::nullopt});
  last_send_s_ = now;
  if (sent_.size() > kMaxSentKept) sent_.pop_front();
  return WriteAll(link_.get(), line, config_.write_timeout_s, error);
}

bool Stm32Machine::Pump(double timeout_s) {
  const double deadline = Now() + std::max(0.0, timeout_s);
  const std::uint64_t rows_before = rows_;
  std::string line;
  for (;;) {
    const double left = rows_ > rows_before ? 0.0 : std::max(0.0, deadline - Now());
    const LineReader::Result r = reader_.ReadLine(&line, left);
    const double now = Now();
    switch (r) {
      case LineReader::Result::kLine:
        HandleLine(line, now);
        continue;
      case LineReader::Result::kOverflow:
        ++bad_lines_;
        if (rows_ > 0) Fault("telemetry: a line longer than 4096 bytes (link corrupt?)");
        continue;
      case LineReader::Result::kTimeout:
        break;
      case LineReader::Result::kClosed:
        Fault("link: the serial port closed (hang-up)");
        break;
      case LineReader::Result::kError:
        Fault("link: " + reader_.error());
        break;
    }
    return rows_ > rows_before;
  }
}

void Stm32Machine::HandleLine(const std::string& line, double now_s) {
  if (line.empty()) return;
  if (line.rfind("schema_version", 0) == 0) {
    if (std::string why = CheckTelemetryHeader(line); !why.empty()) {
      Fault(why);
    } else if (rows_ > 0) {
      // The firmware sends its header once, at boot.
      controller_safe_ = true;  // it boots in safe zero: no stopping zero (it would claim)
      Fault("the controller rebooted: its telemetry header came again after " +
            std::to_string(rows_) +
            " rows (its sequence numbers restart from zero, its swing angle from 0 where the "
            "machine stands; it boots in safe zero)");
      ResetStreamTracking();
    }
    return;
  }
  std::string error;
  std::optional<TelemetryRow> row = ParseTelemetry(line, &error);
  if (!row) {
    ++bad_lines_;
    // Before the first valid row a bad line is the tail of one cut by opening the port.
    if (rows_ > 0) Fault("telemetry row did not parse: " + error);
    return;
  }
  HandleRow(*row, now_s);
}

void Stm32Machine::ResetStreamTracking() {
  control_seq_.reset();
  have_sensor_ = false;
  have_prev_sample_ = false;
  swing_deg_.reset();
}

void Stm32Machine::HandleRow(const TelemetryRow& row, double now_s) {
  // The controller numbers its rows: one that is not newer than the last arrived late (behind
  // newer ones), twice, or out of order, and describes the past: not taken in. A sequence that
  // restarts near zero with the controller's clock is a reboot whose header was lost.
  if (control_seq_ && static_cast<std::int32_t>(row.control_seq - *control_seq_) <= 0) {
    // (Far back on both counts: a late row is a few periods old, a reboot restarts at zero.)
    const bool restarted = 2 * std::uint64_t(row.control_seq) < *control_seq_ &&
                           2 * std::uint64_t(row.control_stamp_ms) < control_stamp_ms_;
    if (restarted) {
      controller_safe_ = true;  // it boots in safe zero: no stopping zero (it would claim)
      Fault("the controller rebooted: control_seq restarted at " + std::to_string(row.control_seq) +
            " (control_stamp_ms " + std::to_string(row.control_stamp_ms) + ") after " +
            std::to_string(*control_seq_) +
            " (its swing angle restarts from 0 where the machine stands; it boots in safe zero)");
      ResetStreamTracking();
    } else {
      ++old_rows_;
      Fault("telemetry: a late or out-of-order row: control_seq " +
            std::to_string(row.control_seq) + " (control_stamp_ms " +
            std::to_string(row.control_stamp_ms) + ") after " + std::to_string(*control_seq_) +
            " (" + std::to_string(control_stamp_ms_) + " ms); not taken in");
      return;
    }
  }
  control_seq_ = row.control_seq;
  control_stamp_ms_ = row.control_stamp_ms;
  controller_safe_ = row.control_mode == 3;
  if (rows_ == 0 && seq_ == 0) {
    // Continue numbering above what the controller last accepted (a previous session's), or
    // its stale-sequence check would reject every command of this session.
    seq_ = row.command_rx_seq;
  }
  ++rows_;
  last_row_ = row;
  last_row_time_s_ = now_s;
  for (Sent& s : sent_)
    if (!s.ack_s && SeqReached(row.command_rx_seq, s.seq)) s.ack_s = now_s;

  // Sensor freshness on the STM32's own clock.
  if (!have_sensor_ || row.sensor_seq != sensor_seq_) {
    if (have_sensor_ && static_cast<std::int32_t>(row.sensor_seq - sensor_seq_) < 0)
      Fault("telemetry: sensor_seq went backwards (" + std::to_string(sensor_seq_) + " -> " +
            std::to_string(row.sensor_seq) + ")");
    sensor_seq_ = row.sensor_seq;
    sensor_changed_ms_ = row.control_stamp_ms;
    have_sensor_ = true;
  } else if ((row.control_stamp_ms - sensor_changed_ms_) * 1e-3 > config_.max_sensor_age_s) {
    Fault("stale sensors: sensor_seq " + std::to_string(row.sensor_seq) + " unchanged for " +
          std::to_string(row.control_stamp_ms - sensor_changed_ms_) + " ms (limit " +
          std::to_string(std::lround(config_.max_sensor_age_s * 1e3)) + " ms)");
  }
  if (row.estop) Fault("estop is pressed (estop=1)");
  // Bit 0x10 (with command_timed_out) is the idle state after a timeout or rejection.
  if (row.fault_flags & ~kFaultCommandTimeout)
    Fault("the controller reports fault_flags " + Hex(row.fault_flags));
  if (row.control_mode < 1 || row.control_mode > 3) {
    Fault("telemetry: control_mode " + std::to_string(row.control_mode) + " is not 1, 2 or 3");
  } else if (claim_sent_ && row.control_mode != 3 && row.control_mode != WireMode(mode_) &&
             !(claiming_from_ && row.control_mode == WireMode(*claiming_from_))) {
    Fault("unexpected control_mode " + std::to_string(row.control_mode) + " (this side claimed " +
          ModeName(mode_) + " mode " + std::to_string(WireMode(mode_)) + ")");
  }
  // The controller left the claimed mode (watchdog, rejection): hold until the next claim.
  if (lifecycle_ == core::Lifecycle::kActive && row.control_mode == 3) {
    Stopped(std::string("the controller dropped to safe zero on its own (control_mode 3") +
            (row.command_timed_out ? ", command_timed_out 1: its command timeout or a rejected "
                                     "command"
                                   : "") +
            "; command_rx_seq " + std::to_string(row.command_rx_seq) + ", last sent " +
            std::to_string(seq_) + ", dropped_command_frames " +
            std::to_string(row.dropped_command_frames) + ")");
    lifecycle_ = core::Lifecycle::kSafeZero;
  }
  UpdateState(row);
}

void Stm32Machine::UpdateState(const TelemetryRow& row) {
  core::MachineState& s = state_;
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    s.cyl_pos_m[a] = core::MmToM(row.pos_mm[a]);
    s.cyl_vel_mps[a] = core::MmToM(row.vel_mmps[a]);
    s.joint_rad[a] = linkage_.JointFromCylinder(core::Axis(a), s.cyl_pos_m[a]);
  }
  swing_deg_ = UnwrapSwingDeg(row.swing_angle_deg, swing_deg_);
  s.swing_rad = YawFromReportedSwingDeg(*swing_deg_);
  s.swing_rate_radps = YawFromReportedSwingDeg(row.swing_vel_degps);
  const core::FkResult fk = kin_.Fk({s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], s.swing_rad});
  // Sensors refresh at 10 Hz and rows come at 20 Hz: difference successive sensor samples
  // (their STM32 stamps) rather than rows, which would alternate between 0 and twice the rate.
  const bool new_sample = !have_prev_sample_ || row.sensor_stamp_ms != prev_sample_ms_;
  if (new_sample) {
    const double dt = (row.sensor_stamp_ms - prev_sample_ms_) * 1e-3;
    if (have_prev_sample_ && dt > 0) {
      s.tip_vel_mps = (fk.tip - prev_tip_) / dt;
      s.bucket_pitch_rate_radps = core::AngleDiff(fk.pitch, prev_pitch_) / dt;
    } else {
      s.tip_vel_mps.setZero();
      s.bucket_pitch_rate_radps = 0.0;
    }
    prev_tip_ = fk.tip;
    prev_pitch_ = fk.pitch;
    prev_sample_ms_ = row.sensor_stamp_ms;
    have_prev_sample_ = true;
  }
  s.tip_pos_m = fk.tip;
  s.bucket_pitch_rad = fk.pitch;
  s.stamp_s = row.sensor_stamp_ms * 1e-3;
  s.lifecycle = lifecycle_;
  s.mode = row.control_mode == 1   ? core::CommandMode::kNormalized
           : row.control_mode == 2 ? core::CommandMode::kVelocity
                                   : mode_;
  s.command_rx_seq = row.command_rx_seq;
  s.command_timed_out = row.command_timed_out != 0;
  s.fault_flags = (row.fault_flags & ~kFaultCommandTimeout) | (faulted() ? kDeployFaultFlag : 0u);
  state_valid_ = true;
}

bool Stm32Machine::WaitRow(double timeout_s) { return Pump(timeout_s); }

bool Stm32Machine::Read(core::MachineState* state) {
  Pump(0.0);
  if (!state_valid_) return false;
  state_.lifecycle = lifecycle_;
  *state = state_;
  return true;
}

void Stm32Machine::Cycle() {
  if (write_took_row_) {  // the period's row came in during Write()
    write_took_row_ = false;
    Pump(0.0);
    return;
  }
  if (!Pump(config_.row_timeout_s))
    Fault("no telemetry row for " + std::to_string(std::lround(config_.row_timeout_s * 1e3)) +
          " ms");
}

bool Stm32Machine::Activate(core::CommandMode mode, std::string* why) {
  auto refuse = [&](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  Pump(0.0);
  if (faulted()) return refuse("a fault is latched: " + fault_);
  if (!last_row_ && !Pump(config_.claim_timeout_s))
    return refuse("no telemetry from the STM32 within " +
                  std::to_string(std::lround(config_.claim_timeout_s * 1e3)) + " ms");
  if (faulted()) return refuse("a fault is latched: " + fault_);
  claiming_from_ = claim_sent_ ? std::optional<core::CommandMode>(mode_) : std::nullopt;
  mode_ = mode;
  claim_sent_ = true;
  lifecycle_ = core::Lifecycle::kInactive;
  std::string error;
  if (!Send(mode, {0, 0, 0, 0}, &error)) {
    Fault("link: cannot send the mode claim: " + error);
    return refuse(fault_);
  }
  const std::uint32_t seq = seq_;
  const double deadline = Now() + config_.claim_timeout_s;
  for (;;) {
    const double left = deadline - Now();
    Pump(std::max(0.0, left));
    if (faulted())
      return refuse("fault while claiming " + std::string(ModeName(mode)) + " mode: " + fault_);
    if (last_row_ && last_row_->control_mode == WireMode(mode) &&
        SeqReached(last_row_->command_rx_seq, seq)) {
      lifecycle_ = core::Lifecycle::kActive;
      stop_reason_.clear();
      claiming_from_.reset();
      state_.lifecycle = lifecycle_;
      return true;
    }
    if (left <= 0) break;
  }
  claiming_from_.reset();
  return refuse(std::string(ModeName(mode)) + " mode claim (command_seq " + std::to_string(seq) +
                ") not acknowledged within " +
                std::to_string(std::lround(config_.claim_timeout_s * 1e3)) + " ms (last row: " +
                (last_row_ ? "control_mode " + std::to_string(last_row_->control_mode) +
                                 ", command_rx_seq " + std::to_string(last_row_->command_rx_seq)
                           : std::string("none")) +
                ")");
}

void Stm32Machine::Deactivate() {
  Stopped("Deactivate()");
  StopMotion();
  lifecycle_ = core::Lifecycle::kInactive;
  state_.lifecycle = lifecycle_;
}

void Stm32Machine::SafeZero() {
  Stopped("SafeZero()");
  StopMotion();
  lifecycle_ = core::Lifecycle::kSafeZero;
  state_.lifecycle = lifecycle_;
}

bool Stm32Machine::Write(const core::Command& command) {
  write_error_.clear();
  auto refuse = [&](std::string w) {
    write_error_ = std::move(w);
    return false;
  };
  // Rows already waiting first: one may say that the controller left the mode. (Such a row
  // ends the current period: Cycle() does not wait for another.)
  const std::uint64_t rows_before = rows_;
  Pump(0.0);
  if (rows_ > rows_before) write_took_row_ = true;
  if (faulted()) return refuse("a fault is latched: " + fault_);
  for (std::size_t a = 0; a < kNumAxes; ++a)
    if (!std::isfinite(command.value[a])) {
      const bool was_active = lifecycle_ == core::Lifecycle::kActive;
      Stopped(std::string("a non-finite ") + std::string(core::kAxisNames[a]) + " command");
      SafeZero();  // sends zero of the active mode, then silence
      return refuse(std::string("non-finite ") + std::string(core::kAxisNames[a]) +
                    " value: " + (was_active ? "sent zero, safe zero" : "refused"));
    }
  if (lifecycle_ != core::Lifecycle::kActive)
    return refuse(std::string("not active (") +
                  (lifecycle_ == core::Lifecycle::kInactive
                       ? std::string("no acknowledged mode claim")
                       : "safe zero" + (stop_reason_.empty() ? "" : ": " + stop_reason_)) +
                  "): Activate() first");
  // Silence for the controller's command timeout: it has dropped (or drops any moment) to safe
  // zero, where a nonzero command would be rejected. A zero may go (it stops motion either
  // way); motion needs a fresh claim.
  const double silent_s = Now() - last_send_s_;
  if (!command.IsZero() && silent_s >= params_.controller.command_timeout_s) {
    const std::string why =
        "no command sent for " + std::to_string(std::lround(silent_s * 1e3)) +
        " ms (the controller's command timeout is " +
        std::to_string(std::lround(params_.controller.command_timeout_s * 1e3)) +
        " ms): it has dropped to safe zero; claim again";
    Stopped(why);
    SafeZero();
    return refuse(why + "; sent zero, safe zero");
  }
  if (command.mode != mode_) {
    if (command.IsZero())
      return refuse(std::string("a ") + ModeName(command.mode) + " zero while " + ModeName(mode_) +
                    " mode is claimed: change modes with Activate()");
    Stopped(std::string("a nonzero ") + ModeName(command.mode) + " command while " +
            ModeName(mode_) + " mode is claimed");
    SafeZero();
    return refuse(std::string("a nonzero ") + ModeName(command.mode) + " command while " +
                  ModeName(mode_) + " mode is claimed: sent zero, safe zero");
  }
  core::AxisArray v = command.value;
  for (std::size_t a = 0; a < kNumAxes; ++a) {
    if (mode_ == core::CommandMode::kNormalized) {
      v[a] = std::clamp(v[a], -1.0, 1.0);
    } else {
      const auto& ax = params_.hydraulics.axis[a];
      v[a] = std::clamp(v[a], -ax.negative.speed_limit, ax.positive.speed_limit);
    }
    v[a] = WireRound(v[a]);
  }
  std::string error;
  if (!Send(mode_, v, &error)) {
    Fault("link: cannot send a command: " + error);
    return refuse(fault_);
  }
  return true;
}

}  // namespace autodig::deploy
