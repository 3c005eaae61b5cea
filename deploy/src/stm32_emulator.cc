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
  return s;
}

void Stm32Emulator::Run() {
  using clock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<clock::duration>(
      std::chrono::duration<double>(config_.control_period_s));
  const auto t0 = clock::now();
  auto ms_now = [&] {
    return static_cast<std::uint32_t>(
        std::chrono::duration_cast<std::chrono::milliseconds>(clock::now() - t0).count());
  };
  auto next = t0;
  while (!stop_) {
    // Until the next control period: take command bytes as they arrive (the firmware's main
    // loop applies each frame on arrival, between control steps).
    for (;;) {
      const auto left = next - clock::now();
      if (left <= clock::duration::zero()) break;
      pollfd pfd{link_.get(), POLLIN, 0};
      const int ms = int(std::chrono::ceil<std::chrono::milliseconds>(left).count());
      const int n = ::poll(&pfd, 1, std::max(1, ms));
      if (stop_) return;
      if (n > 0 && (pfd.revents & POLLIN)) ReadCommands(ms_now());
      if (n > 0 && !(pfd.revents & POLLIN)) std::this_thread::sleep_until(next);  // hang-up
    }
    Period(ms_now());
    next += period;
    if (clock::now() > next + period) next = clock::now();  // fell behind: do not burst
  }
}

void Stm32Emulator::ReadCommands(std::uint32_t now_ms) {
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
  const std::vector<FirmwareCommand> parsed = fw_.Receive(bytes, now_ms);
  commands_received_ += std::uint32_t(parsed.size());
  malformed_ = fw_.status(now_ms).parse_failures;
  if (record_)
    for (const FirmwareCommand& c : parsed) recorded_.push_back(c.ToWire());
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
  sensors_.yaw_deg = WrapYaw360(ReportedSwingDegFromYaw(position_[kSwing]));
  sensors_.yaw_rate_degps = float(ReportedSwingDegFromYaw(act_.velocity[kSwing]));
  const double enc[3] = {sensors_.length_cmm[0] * 1e-5, sensors_.length_cmm[1] * 1e-5,
                         sensors_.length_cmm[2] * 1e-5};
  sensors_.boom_angle_deg = core::RadToDeg(linkage_.JointFromCylinder(core::kBoom, enc[0]));
  sensors_.bucket_angle_deg = core::RadToDeg(linkage_.JointFromCylinder(core::kBucket, enc[2]));
  sensors_.arm_angle_deg = core::RadToDeg(linkage_.StickReportedAngle(enc[1]));
}

void Stm32Emulator::Period(std::uint32_t now_ms) {
  std::lock_guard<std::mutex> lock(mu_);
  const double period = config_.control_period_s;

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
  WriteLine(row);

  // The plant over the coming period, valves held.
  const double dt = period / config_.substeps;
  const core::AxisArray no_load{0, 0, 0, 0};
  const core::AxisArray valve = FirmwareToInternal(fw_.valve());
  for (int s = 0; s < config_.substeps; ++s) {
    hydraulics::ActuatorStep(params_.hydraulics, &act_, valve, no_load, position_, dt);
    hydraulics::IntegratePosition(params_.hydraulics, act_, &position_, dt);
  }
}

void Stm32Emulator::WriteLine(const std::string& line) {
  std::string error;
  // Never block the control loop: with no reader on the other end the pty fills up and rows
  // are dropped, as a UART with nobody listening would lose them.
  if (!WriteAll(link_.get(), line + "\n", 0.005, &error)) ++rows_dropped_;
}

}  // namespace autodig::deploy
