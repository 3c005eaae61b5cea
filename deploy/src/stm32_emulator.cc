#include "autodig/deploy/stm32_emulator.h"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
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
  if (!(c.encoder_resolution_m > 0.0 && c.encoder_resolution_m < 1e-2))
    bad("encoder_resolution_m", "a resolution in (0, 0.01) m");
  for (double x : c.initial_cyl_m)
    if (!std::isfinite(x)) bad("initial_cyl_m", "finite positions");
  if (!std::isfinite(c.initial_yaw_rad)) bad("initial_yaw_rad", "a finite yaw");
}

double SteadyNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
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
      fw_(FirmwareParamsFrom(params_)) {
  CheckConfig(config_);
  if (!link_.valid()) throw std::invalid_argument("emulator: the link fd is not open");
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    const auto& ax = params_.hydraulics.axis[a];
    position_[a] = std::clamp(config_.initial_cyl_m[a], ax.end_stop_min, ax.end_stop_max);
  }
  const auto& sw = params_.hydraulics.axis[kSwing];
  position_[kSwing] = std::clamp(config_.initial_yaw_rad, sw.end_stop_min, sw.end_stop_max);
  fw_status_ = fw_.status(0);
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
  if (pressed) fw_.ForceSafeZero();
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
  s.firmware = fw_status_;
  s.control_seq = fw_status_.control_seq;
  s.commands_received = commands_received_;
  s.malformed_lines = malformed_;
  s.rows_dropped = rows_dropped_;
  s.fault_s = fault_s_;
  s.neutral_since_s = neutral_since_s_;
  s.last_accepted_s = last_accepted_s_;
  s.linked = link_.valid() && !disconnect_pending_;
  s.boots = boots_;
  return s;
}

std::uint32_t Stm32Emulator::NowMs() const {
  return static_cast<std::uint32_t>(std::chrono::duration_cast<std::chrono::milliseconds>(
                                        std::chrono::steady_clock::now() - boot_)
                                        .count());
}

void Stm32Emulator::Run() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(config_.control_period_s));
  {
    std::lock_guard<std::mutex> lock(mu_);
    boot_ = clock::now();
  }
  auto next = clock::now();
  while (!stop_) {
    // Until the next control period: take command bytes as they arrive (the firmware's main
    // loop applies each frame on arrival, between control steps).
    for (;;) {
      const auto left = next - clock::now();
      if (left <= clock::duration::zero()) break;
      pollfd pfd{link_.get(), POLLIN, 0};  // fd -1 after Disconnect(): poll only waits
      const int ms = int(std::chrono::ceil<std::chrono::milliseconds>(left).count());
      const int n = ::poll(&pfd, 1, std::max(1, ms));
      if (stop_) return;
      if (n > 0 && (pfd.revents & POLLIN)) ReadCommands();
      if (n > 0 && !(pfd.revents & POLLIN)) std::this_thread::sleep_until(next);  // hang-up
    }
    Period();
    next += period;
    if (clock::now() > next + period) next = clock::now();  // fell behind: do not burst
  }
}

void Stm32Emulator::ReadCommands() {
  char buf[4096];
  std::string bytes;
  for (;;) {
    const ssize_t n = ::read(link_.get(), buf, sizeof buf);
    if (n > 0) {
      bytes.append(buf, std::size_t(n));
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    break;  // EAGAIN (nothing more), EOF or an error: what was read is handled
  }
  if (bytes.empty()) return;
  std::lock_guard<std::mutex> lock(mu_);
  if (drop_commands_) return;                 // lost on the wire
  if (SteadyNow() < silent_until_s_) return;  // booting: the UART is not read yet
  const std::uint32_t now_ms = NowMs();
  const std::vector<FirmwareCommand> parsed = fw_.Receive(bytes, now_ms);
  commands_received_ += std::uint32_t(parsed.size());
  const Stm32Firmware::Status st = fw_.status(now_ms);
  malformed_ = st.parse_failures;
  for (const FirmwareCommand& c : parsed)
    if (st.command_valid && c.seq == st.rx_seq) last_accepted_s_ = SteadyNow();
  if (record_)
    for (const FirmwareCommand& c : parsed) recorded_.push_back(c.ToWire());
}

void Stm32Emulator::Disconnect() {
  std::lock_guard<std::mutex> lock(mu_);
  disconnect_pending_ = true;
}
void Stm32Emulator::StallTelemetry(bool stalled) {
  std::lock_guard<std::mutex> lock(mu_);
  stall_ = stalled;
  if (stalled) fault_s_ = NAN;  // set at the first row withheld
}
void Stm32Emulator::InjectBytes(std::string bytes) {
  std::lock_guard<std::mutex> lock(mu_);
  inject_bytes_ += bytes;
}
void Stm32Emulator::DelayNextRow(int rows) {
  std::lock_guard<std::mutex> lock(mu_);
  delay_next_ = std::max(1, rows);
}
void Stm32Emulator::Reboot(double silent_s) {
  std::lock_guard<std::mutex> lock(mu_);
  reboot_pending_ = true;
  reboot_silent_s_ = std::max(0.0, silent_s);
}
void Stm32Emulator::DropCommands(bool dropped) {
  std::lock_guard<std::mutex> lock(mu_);
  drop_commands_ = dropped;
  if (dropped) fault_s_ = SteadyNow();
}
void Stm32Emulator::DropToSafeZero() {
  std::lock_guard<std::mutex> lock(mu_);
  fw_.ForceSafeZero();
  fault_s_ = SteadyNow();
}

// At the start of a control period, with mu_ held.
void Stm32Emulator::ApplyPendingFaults(double now_s) {
  if (disconnect_pending_) {
    disconnect_pending_ = false;
    link_.Reset();  // the client's end hangs up
    fault_s_ = now_s;
  }
  if (reboot_pending_) {
    reboot_pending_ = false;
    fw_ = Stm32Firmware(FirmwareParamsFrom(params_));  // boots in safe zero, outputs neutral
    fw_status_ = fw_.status(0);
    boot_ = std::chrono::steady_clock::now();
    sensors_ = FirmwareSensors{};
    last_pulses_ = {0, 0, 0};
    have_sample_ = false;
    next_sensor_ms_ = 0;
    header_sent_ = false;
    held_rows_.clear();
    delay_next_ = 0;
    yaw_offset_rad_ = position_[kSwing];  // the IMU integrates from boot
    silent_until_s_ = now_s + reboot_silent_s_;
    fault_s_ = now_s;
    ++boots_;
  }
}

void Stm32Emulator::SampleEncoders(std::uint32_t now_ms) {
  const double res = config_.encoder_resolution_m;
  // Pulses of `res`, reported in 0.01 mm (rounded to nearest), rates from successive polls.
  const double cmm_per_pulse = std::round(res * 1e5 * 1e6) / 1e6;
  const std::uint32_t dt_ms = std::max<std::uint32_t>(1, now_ms - sensors_.sensor_stamp_ms);
  for (std::size_t a = 0; a < kNumCylinders; ++a) {
    const long long pulses = std::llround(position_[a] / res);
    sensors_.length_cmm[a] = std::int32_t(std::llround(double(pulses) * cmm_per_pulse));
    sensors_.speed_cmmps[a] =
        have_sample_ ? std::int32_t(std::llround(double(pulses - last_pulses_[a]) * cmm_per_pulse *
                                                 1000.0 / double(dt_ms)))
                     : 0;
    last_pulses_[a] = pulses;
  }
  have_sample_ = true;
  ++sensors_.sensor_seq;
  sensors_.sensor_stamp_ms = now_ms;
}

void Stm32Emulator::SampleImuAndPots() {
  // The IMU reports the URDF swing joint's angle (-yaw), wrapped into [0, 360).
  sensors_.yaw_deg = WrapYaw360(ReportedSwingDegFromYaw(position_[kSwing] - yaw_offset_rad_));
  sensors_.yaw_rate_degps = float(ReportedSwingDegFromYaw(act_.velocity[kSwing]));
  const double enc[3] = {sensors_.length_cmm[0] * 1e-5, sensors_.length_cmm[1] * 1e-5,
                         sensors_.length_cmm[2] * 1e-5};
  sensors_.boom_angle_deg = core::RadToDeg(linkage_.JointFromCylinder(core::kBoom, enc[0]));
  sensors_.bucket_angle_deg = core::RadToDeg(linkage_.JointFromCylinder(core::kBucket, enc[2]));
  sensors_.arm_angle_deg = core::RadToDeg(linkage_.StickReportedAngle(enc[1]));
}

void Stm32Emulator::Period() {
  std::lock_guard<std::mutex> lock(mu_);
  const double now_s = SteadyNow();
  ApplyPendingFaults(now_s);
  const std::uint32_t now_ms = NowMs();
  const double period = config_.control_period_s;

  if (now_s >= silent_until_s_) {  // not booting
    // Sensors: encoders at the sensor period, the IMU every period.
    if (!freeze_ && (!have_sample_ || static_cast<std::int32_t>(now_ms - next_sensor_ms_) >= 0)) {
      SampleEncoders(now_ms);
      next_sensor_ms_ = now_ms + Round32(config_.sensor_period_s * 1e3);
    }
    if (!freeze_) SampleImuAndPots();

    // Control step, then this step's telemetry.
    if (estop_) fw_.ForceSafeZero();
    fw_.Control(now_ms, sensors_);
    TelemetryRow r = fw_.Telemetry(now_ms, sensors_);
    fw_status_ = fw_.status(now_ms);
    if (estop_) {
      r.estop = 1;
      r.control_enabled = 0;
    }
    r.fault_flags |= fault_flags_;
    if (!header_sent_) {
      WriteLine(TelemetryHeader());
      header_sent_ = true;
    }
    std::string row = EncodeTelemetry(r);
    if (garbage_next_) {
      row.resize(row.size() / 2);
      garbage_next_ = false;
    }
    if (!inject_bytes_.empty()) {
      std::string error;
      if (link_.valid()) WriteAll(link_.get(), inject_bytes_, 0.005, &error);
      inject_bytes_.clear();
      fault_s_ = now_s;
    }
    if (stall_) {
      if (std::isnan(fault_s_)) fault_s_ = now_s;  // the first row withheld
    } else if (delay_next_ > 0) {
      held_rows_.emplace_back(delay_next_, row);  // sent after delay_next_ newer rows
      delay_next_ = 0;
    } else {
      WriteLine(row);
      for (auto& h : held_rows_)
        if (--h.first == 0) {
          WriteLine(h.second);  // late: an old control_seq after newer ones
          fault_s_ = SteadyNow();
        }
      held_rows_.erase(std::remove_if(held_rows_.begin(), held_rows_.end(),
                                      [](const auto& h) { return h.first <= 0; }),
                       held_rows_.end());
    }
  }

  // The plant over the coming period, valves held.
  const core::AxisArray valve = FirmwareToInternal(fw_.valve());
  if (std::any_of(valve.begin(), valve.end(), [](double v) { return v != 0.0; }))
    neutral_since_s_ = NAN;
  else if (std::isnan(neutral_since_s_))
    neutral_since_s_ = now_s;
  const double dt = period / config_.substeps;
  const core::AxisArray no_load{0, 0, 0, 0};
  for (int s = 0; s < config_.substeps; ++s) {
    hydraulics::ActuatorStep(params_.hydraulics, &act_, valve, no_load, position_, dt);
    hydraulics::IntegratePosition(params_.hydraulics, act_, &position_, dt);
  }
}

void Stm32Emulator::WriteLine(const std::string& line) {
  if (!link_.valid()) return;  // Disconnect(): nobody on the wire
  std::string error;
  // Never block the control loop: with no reader on the other end the pty fills up and rows
  // are dropped, as a UART with nobody listening would lose them.
  if (!WriteAll(link_.get(), line + "\n", 0.005, &error)) ++rows_dropped_;
}

}  // namespace autodig::deploy
