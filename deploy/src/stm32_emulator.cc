#include "autodig/deploy/stm32_emulator.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace autodig::deploy {
namespace {

using core::kNumCylinders;
using core::kSwing;

void CheckConfig(const EmulatorConfig& c) {
  auto bad = [](const std::string& field, const std::string& expected) {
    throw std::invalid_argument("emulator config: " + field + ": expected " + expected);
  };
  if (!(c.control_period_s >= 0.001 && c.control_period_s <= 1.0))
    bad("control_period_s", "a period in [0.001, 1] s");
  if (!(c.sensor_period_s >= c.control_period_s && c.sensor_period_s <= 10.0))
    bad("sensor_period_s", "a period in [control_period_s, 10] s");
  if (c.substeps < 1 || c.substeps > 1000) bad("substeps", "an integer in [1, 1000]");
  if (!(c.encoder_resolution_m >= 0.0 && c.encoder_resolution_m < 1e-2))
    bad("encoder_resolution_m", "a resolution in [0, 0.01) m");
  if (!(c.pump_percent >= 0.0 && c.pump_percent <= 100.0)) bad("pump_percent", "[0, 100] %");
  if (!(c.servo_throw_deg > 0.0 && c.servo_throw_deg <= 90.0))
    bad("servo_throw_deg", "a throw in (0, 90] deg");
  for (double x : c.initial_cyl_m)
    if (!std::isfinite(x)) bad("initial_cyl_m", "finite positions");
  if (!std::isfinite(c.initial_yaw_rad)) bad("initial_yaw_rad", "a finite yaw");
}

std::uint32_t Round32(double x) {
  return x <= 0 ? 0u : static_cast<std::uint32_t>(std::min(std::lround(x), 4294967295L));
}

}  // namespace

Stm32Emulator::Stm32Emulator(hydraulics::MachineParams params, Fd link, EmulatorConfig config)
    : params_(std::move(params)),
      linkage_(params_.linkage),
      config_(config),
      link_(std::move(link)),
      reader_(link_.get()) {
  CheckConfig(config_);
  if (!link_.valid()) throw std::invalid_argument("emulator: the link fd is not open");
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    const auto& ax = params_.hydraulics.axis[a];
    position_[a] = std::clamp(config_.initial_cyl_m[a], ax.end_stop_min, ax.end_stop_max);
  }
  const auto& sw = params_.hydraulics.axis[kSwing];
  position_[kSwing] = std::clamp(config_.initial_yaw_rad, sw.end_stop_min, sw.end_stop_max);
}

Stm32Emulator::~Stm32Emulator() { Stop(); }

void Stm32Emulator::Start() {
  if (thread_.joinable()) return;
  stop_ = false;
  thread_ = std::thread([this] { Run(); });
}

void Stm32Emulator::Stop() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

void Stm32Emulator::SetEstop(bool pressed) {
  std::lock_guard<std::mutex> lock(mu_);
  estop_ = pressed;
}
void Stm32Emulator::FreezeSensors(bool frozen) {
  std::lock_guard<std::mutex> lock(mu_);
  freeze_ = frozen;
}
void Stm32Emulator::EmitGarbageRow() {
  std::lock_guard<std::mutex> lock(mu_);
  garbage_next_ = true;
}
void Stm32Emulator::SetFaultFlags(std::uint32_t flags) {
  std::lock_guard<std::mutex> lock(mu_);
  fault_flags_ = flags;
}

void Stm32Emulator::RecordCommands(bool on) {
  std::lock_guard<std::mutex> lock(mu_);
  record_ = on;
  if (on) recorded_.clear();
}
std::vector<WireCommand> Stm32Emulator::recorded_commands() const {
  std::lock_guard<std::mutex> lock(mu_);
  return recorded_;
}

Stm32Emulator::Snapshot Stm32Emulator::snapshot() const {
  std::lock_guard<std::mutex> lock(mu_);
  Snapshot s;
  s.position = position_;
  s.velocity = act_.velocity;
  s.controller = ctrl_;
  s.control_seq = control_seq_;
  s.commands_received = commands_received_;
  s.malformed_lines = malformed_;
  s.rows_dropped = rows_dropped_;
  return s;
}

void Stm32Emulator::Run() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(config_.control_period_s));
  const auto t0 = clock::now();
  auto next = t0;
  while (!stop_) {
    const auto now = clock::now();
    const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(now - t0).count();
    Period(static_cast<std::uint32_t>(ms));
    next += period;
    if (clock::now() > next + period) next = clock::now();  // fell behind: do not burst
    std::this_thread::sleep_until(next);
  }
}

void Stm32Emulator::SampleSensors(std::uint32_t now_ms) {
  const double res = config_.encoder_resolution_m;
  const double dt = (now_ms - sensor_stamp_ms_) * 1e-3;
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    const double x = position_[a];
    const double enc = res > 0 ? std::round(x / res) * res : x;
    enc_vel_mps_[a] = have_sample_ && dt > 0 ? (enc - enc_m_[a]) / dt : 0.0;
    enc_m_[a] = enc;
    pot_rad_[a] = linkage_.JointFromCylinder(core::Axis(a), x);
  }
  yaw_rad_ = position_[kSwing];
  yaw_rate_radps_ = act_.velocity[kSwing];  // the IMU's gyro
  have_sample_ = true;
  ++sensor_seq_;
  sensor_stamp_ms_ = now_ms;
}

void Stm32Emulator::Period(std::uint32_t now_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  const double period = config_.control_period_s;

  // Sensors (10 Hz).
  sensor_is_new_ = false;
  if (!freeze_ && (!have_sample_ || static_cast<std::int32_t>(now_ms - next_sensor_ms_) >= 0)) {
    SampleSensors(now_ms);
    sensor_is_new_ = true;
    next_sensor_ms_ = now_ms + Round32(config_.sensor_period_s * 1e3);
  }
  const core::AxisArray measured{enc_vel_mps_[0], enc_vel_mps_[1], enc_vel_mps_[2],
                                 yaw_rate_radps_};

  // Commands that arrived during the last period, in order.
  bool any = false;
  std::string line, error;
  for (;;) {
    const LineReader::Result r = reader_.ReadLine(&line, 0.0);
    if (r == LineReader::Result::kOverflow) {
      hydraulics::ControllerRejectMalformed(&ctrl_);
      ++malformed_;
      any = true;
      continue;
    }
    if (r != LineReader::Result::kLine) break;
    if (line.empty()) continue;
    any = true;
    std::optional<WireCommand> wc = ParseCommand(line, &error);
    if (wc && record_) recorded_.push_back(*wc);
    if (!wc || wc->aux[0] != 0.0 || wc->aux[1] != 0.0) {
      hydraulics::ControllerRejectMalformed(&ctrl_);
      ++malformed_;
      continue;
    }
    ++commands_received_;
    const core::Command cmd{wc->mode, wc->value, wc->seq};
    hydraulics::ControllerStep(params_.controller, &ctrl_, &cmd, measured, 0.0);
    if (ctrl_.last_result == hydraulics::CommandResult::kAccepted ||
        ctrl_.last_result == hydraulics::CommandResult::kClaimed) {
      cmd_source_stamp_ms_ = wc->source_stamp_ms;
      cmd_received_ms_ = now_ms;
    }
  }
  if (!any) hydraulics::ControllerStep(params_.controller, &ctrl_, nullptr, measured, period);
  if (estop_) hydraulics::ControllerSafeZero(&ctrl_);

  // Telemetry of this control step.
  ++control_seq_;
  if (!header_sent_) {
    WriteLine(TelemetryHeader());
    header_sent_ = true;
  }
  std::string row = EncodeTelemetry(MakeRow(now_ms));
  if (garbage_next_) {
    row.resize(row.size() / 2);
    garbage_next_ = false;
  }
  WriteLine(row);

  // The plant over the coming period, valves held.
  const double dt = period / config_.substeps;
  const core::AxisArray no_load{0, 0, 0, 0};
  for (int s = 0; s < config_.substeps; ++s) {
    hydraulics::ActuatorStep(params_.hydraulics, &act_, ctrl_.valve, no_load, position_, dt);
    hydraulics::IntegratePosition(params_.hydraulics, act_, &position_, dt);
  }
}

TelemetryRow Stm32Emulator::MakeRow(std::uint32_t now_ms) const {
  TelemetryRow r;
  r.control_seq = control_seq_;
  r.control_stamp_ms = now_ms;
  r.sensor_seq = sensor_seq_;
  r.sensor_stamp_ms = sensor_stamp_ms_;
  r.sensor_is_new = sensor_is_new_ ? 1 : 0;
  r.command_rx_seq = ctrl_.rx_seq;
  r.command_source_stamp_ms = cmd_source_stamp_ms_;
  r.command_received_stamp_ms = cmd_received_ms_;
  r.command_age_ms = Round32(ctrl_.command_age_s * 1e3);
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    r.command_action[a] = ctrl_.command[a];
    r.v_ref[a] = ctrl_.v_ref_loop[a];
    r.pid_out[a] = ctrl_.pid_out[a];
  }
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    r.pos_mm[a] = core::MToMm(enc_m_[a]);
    r.vel_mmps[a] = core::MToMm(enc_vel_mps_[a]);
    r.valve_deg[a] = 90.0 + ctrl_.valve[a] * config_.servo_throw_deg;
    r.pwm[a] = Round32(1000.0 + r.valve_deg[a] / 180.0 * 1000.0);
  }
  r.boom_angle_deg = core::RadToDeg(pot_rad_[0]);
  r.arm_angle_deg = core::RadToDeg(linkage_.StickReportedAngle(enc_m_[1]));
  r.bucket_angle_deg = core::RadToDeg(pot_rad_[2]);
  r.swing_angle_deg = core::RadToDeg(yaw_rad_);
  r.swing_vel_degps = core::RadToDeg(yaw_rate_radps_);
  r.swing_percent = ctrl_.valve[kSwing] * params_.controller.swing_max_percent;
  r.pump_percent = estop_ ? 0.0 : config_.pump_percent;
  r.pwm[3] = Round32(1500.0 + 500.0 * ctrl_.valve[kSwing]);
  r.pwm[4] = Round32(1000.0 + 10.0 * r.pump_percent);
  r.control_mode = static_cast<std::uint32_t>(ctrl_.mode);
  r.homing_complete = 1;
  const bool valid_result = ctrl_.last_result == hydraulics::CommandResult::kAccepted ||
                            ctrl_.last_result == hydraulics::CommandResult::kClaimed;
  r.command_valid =
      valid_result && !ctrl_.timed_out && ctrl_.mode != hydraulics::ControlMode::kSafeZero ? 1 : 0;
  r.command_timed_out = ctrl_.timed_out ? 1 : 0;
  r.control_enabled = estop_ ? 0 : 1;
  r.estop = estop_ ? 1 : 0;
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    const auto& ax = params_.hydraulics.axis[a];
    if (position_[a] <= ax.end_stop_min) r.limit_mask |= 1u << a;
    if (position_[a] >= ax.end_stop_max) r.limit_mask |= 1u << (a + 4);
  }
  r.rs485_ok = 1;
  r.dwj_ok = 1;
  r.imu_ok = 1;
  r.fault_flags = fault_flags_;
  r.dropped_command_frames = malformed_;
  return r;
}

void Stm32Emulator::WriteLine(const std::string& line) {
  std::string error;
  // Never block the control loop: with no reader on the other end the pty fills up and rows
  // are dropped, as a UART with nobody listening would lose them.
  if (!WriteAll(link_.get(), line + "\n", 0.005, &error)) ++rows_dropped_;
}

}  // namespace autodig::deploy
