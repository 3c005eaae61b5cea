#include "autodig/deploy/stm32_firmware.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>

namespace autodig::deploy {
namespace {

using core::CommandMode;

constexpr float kVelocityZero = 1e-6f;
constexpr float kNeutralDeg = 90.0f;
constexpr float kSwingMaxPercent = 20.0f;
constexpr float kPumpPercent = -30.0f;  // the pump's fixed setting while a valve is open
constexpr float kMToMm = 1000.0f;
constexpr float kRadToDeg = 57.2957795f;
// Servo bands [deg]: positive min, max; negative min, max (boom, stick, bucket).
constexpr float kBand[3][4] = {
    {110.0f, 115.0f, 73.0f, 78.0f},  // boom (big arm)
    {105.0f, 110.0f, 69.0f, 75.0f},  // stick (small arm)
    {105.0f, 110.0f, 71.0f, 76.0f},  // bucket
};

bool IsBlank(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

// Position just after `"key"` + blanks + ':' + blanks, or npos. The first occurrence counts.
std::size_t ValueStart(const std::string& f, const char* quoted_key) {
  std::size_t i = f.find(quoted_key);
  if (i == std::string::npos) return i;
  i += std::strlen(quoted_key);
  while (i < f.size() && IsBlank(f[i])) ++i;
  if (i >= f.size() || f[i] != ':') return std::string::npos;
  ++i;
  while (i < f.size() && IsBlank(f[i])) ++i;
  return i;
}

bool Terminated(const char* end) {
  while (IsBlank(*end)) ++end;
  return *end == ',' || *end == '}';
}

bool ReadFloat(const std::string& f, const char* key, float* out) {
  const std::size_t i = ValueStart(f, key);
  if (i == std::string::npos) return false;
  const char* start = f.c_str() + i;
  char* end = nullptr;
  errno = 0;
  const float v = std::strtof(start, &end);
  if (end == start || errno == ERANGE || !std::isfinite(v) || !Terminated(end)) return false;
  *out = v;
  return true;
}

bool ReadU32(const std::string& f, const char* key, std::uint32_t* out) {
  const std::size_t i = ValueStart(f, key);
  if (i == std::string::npos || f[i] == '-') return false;
  const char* start = f.c_str() + i;
  char* end = nullptr;
  errno = 0;
  const unsigned long long v = std::strtoull(start, &end, 10);
  if (end == start || errno == ERANGE || v > 0xffffffffull || !Terminated(end)) return false;
  *out = static_cast<std::uint32_t>(v);
  return true;
}

bool SchemaIs(const std::string& f, std::string_view expected) {
  const std::size_t i = ValueStart(f, "\"schema_version\"");
  if (i == std::string::npos || i >= f.size() || f[i] != '"') return false;
  const std::size_t close = f.find('"', i + 1);
  if (close == std::string::npos) return false;
  return std::string_view(f).substr(i + 1, close - i - 1) == expected;
}

float ClampAxis(float v, float dead_zone) {
  v = std::fmin(1.0f, std::fmax(-1.0f, v));
  return std::fabs(v) <= dead_zone ? 0.0f : v;
}

float ValveAngle(float a, const float band[4], float dead_zone) {
  if (a > 0.0f) return band[0] + (a - dead_zone) / (1.0f - dead_zone) * (band[1] - band[0]);
  if (a < 0.0f) return band[3] - (-a - dead_zone) / (1.0f - dead_zone) * (band[3] - band[2]);
  return kNeutralDeg;
}

std::uint32_t PulseUsToCount(std::uint32_t pulse_us) {
  // 26.54 MHz oscillator, 4096 counts at 50 Hz: prescale round(26.54e6 / 204800) - 1 = 129.
  constexpr std::uint64_t kOsc = 26540000, kDen = 1000000ull * 130;
  const std::uint64_t c = (std::uint64_t(pulse_us) * kOsc + kDen / 2) / kDen;
  return static_cast<std::uint32_t>(c >= 4096 ? 4095 : c);
}

}  // namespace

WireCommand FirmwareCommand::ToWire() const {
  WireCommand w;
  w.mode = mode;
  for (std::size_t a = 0; a < 4; ++a) w.value[a] = axis[a];
  w.aux = {aux[0], aux[1]};
  w.seq = seq;
  w.source_stamp_ms = source_stamp_ms;
  return w;
}

std::optional<FirmwareCommand> ParseCommandLikeFirmware(std::string_view frame_in) {
  // The firmware works on a NUL-terminated frame: an embedded NUL ends it.
  const std::string f(frame_in.substr(0, frame_in.find('\0')));
  FirmwareCommand c;
  if (SchemaIs(f, kManualSchema)) {
    c.mode = CommandMode::kNormalized;
    float x1, y1, z1, x2, y2, z2;
    if (!ReadFloat(f, "\"X1\"", &x1) || !ReadFloat(f, "\"Y1\"", &y1) ||
        !ReadFloat(f, "\"Z1\"", &z1) || !ReadFloat(f, "\"X2\"", &x2) ||
        !ReadFloat(f, "\"Y2\"", &y2) || !ReadFloat(f, "\"Z2\"", &z2))
      return std::nullopt;
    c.axis = {y2, y1, x2, x1};
    c.aux = {z1, z2};
  } else if (SchemaIs(f, kVelocitySchema)) {
    c.mode = CommandMode::kVelocity;
    if (!ReadFloat(f, "\"boom_mps\"", &c.axis[0]) || !ReadFloat(f, "\"stick_mps\"", &c.axis[1]) ||
        !ReadFloat(f, "\"bucket_mps\"", &c.axis[2]) || !ReadFloat(f, "\"swing_radps\"", &c.axis[3]))
      return std::nullopt;
  } else {
    return std::nullopt;
  }
  if (!ReadU32(f, "\"command_seq\"", &c.seq) ||
      !ReadU32(f, "\"command_source_stamp_ms\"", &c.source_stamp_ms))
    return std::nullopt;
  return c;
}

bool FirmwareIsZero(const FirmwareCommand& c) {
  const float tol = c.mode == CommandMode::kNormalized ? 0.15f : kVelocityZero;
  for (float v : c.axis)
    if (!(std::fabs(v) <= tol)) return false;
  if (c.mode == CommandMode::kNormalized)
    for (float v : c.aux)
      if (!(std::fabs(v) <= tol)) return false;
  return true;
}

FirmwareParams FirmwareParamsFrom(const hydraulics::MachineParams& m) {
  FirmwareParams p;
  const auto& c = m.controller;
  p.dead_zone = float(c.manual_dead_zone[core::kBoom]);
  p.command_timeout_ms = static_cast<std::uint32_t>(std::lround(c.command_timeout_s * 1e3));
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    p.ff_pos[a] = float(1.0 / c.ff_full_scale_pos[a]);
    p.ff_neg[a] = float(1.0 / c.ff_full_scale_neg[a]);
    p.kp[a] = float(c.kp[a]);
  }
  for (std::size_t a = 0; a < core::kNumCylinders; ++a) {
    p.stroke_min_cmm[a] = std::int32_t(std::lround(m.hydraulics.axis[a].end_stop_min * 1e5));
    p.stroke_max_cmm[a] = std::int32_t(std::lround(m.hydraulics.axis[a].end_stop_max * 1e5));
  }
  p.swing_limit_deg = float(core::RadToDeg(m.hydraulics.axis[core::kSwing].end_stop_max));
  return p;
}

float WrapYaw360(double yaw_deg) {
  float y = float(std::fmod(yaw_deg, 360.0));
  while (y >= 360.0f) y -= 360.0f;
  while (y < 0.0f) y += 360.0f;
  return y;
}

std::uint32_t ServoAngleToCount(float angle_deg) {
  const float a = std::fmin(180.0f, std::fmax(0.0f, angle_deg));
  const float us = 500.0f + 2000.0f * a / 180.0f;
  return PulseUsToCount(static_cast<std::uint32_t>(us + 0.5f));
}

std::uint32_t EscPercentToCount(float percent) {
  const float p = std::fmin(100.0f, std::fmax(-100.0f, percent));
  const float us = 1500.0f + 1000.0f * p / 100.0f;
  return PulseUsToCount(static_cast<std::uint32_t>(us + 0.5f));
}

Stm32Firmware::Stm32Firmware(FirmwareParams p) : p_(p) { SetNeutral(); }

std::vector<FirmwareCommand> Stm32Firmware::Receive(std::string_view bytes, std::uint32_t now_ms) {
  std::vector<FirmwareCommand> parsed;
  std::vector<std::string> frames;
  for (char b : bytes) {
    if (b == '\r') continue;
    if (b == '\n') {
      if (dropping_) {
        dropping_ = false;
      } else if (!current_.empty()) {
        if (frames.size() >= kFirmwareFrameSlots)
          ++dropped_frames_;
        else
          frames.push_back(current_);
      }
      current_.clear();
      continue;
    }
    if (dropping_) continue;
    if (current_.size() >= kFirmwareMaxFrame) {
      dropping_ = true;
      current_.clear();
      ++dropped_frames_;
      continue;
    }
    current_ += b;
    // The main loop drains the queue far faster than 460800 baud fills it: only a burst of more
    // than kFirmwareFrameSlots frames in one call can overflow it.
  }
  for (const std::string& f : frames) Apply(f, now_ms, &parsed);
  return parsed;
}

void Stm32Firmware::Apply(const std::string& frame, std::uint32_t now_ms,
                          std::vector<FirmwareCommand>* out) {
  const std::optional<FirmwareCommand> c = ParseCommandLikeFirmware(frame);
  if (!c) {
    ++invalid_frames_;
    ++parse_failures_;
    EnterSafeZero();
    return;
  }
  out->push_back(*c);
  if (received_ && !(static_cast<std::int32_t>(c->seq - rx_seq_) > 0)) {
    ++invalid_frames_;
    EnterSafeZero();
    return;
  }
  const std::uint32_t cmd_mode = c->mode == CommandMode::kNormalized ? 1 : 2;
  const bool zero = FirmwareIsZero(*c);
  bool changed = false;
  if (cmd_mode != mode_) {
    if (!zero) {  // a nonzero command of another mode (or in safe zero): rejected
      mode_ = 0;
      ++invalid_frames_;
      EnterSafeZero();
      return;
    }
    mode_ = cmd_mode;  // an all-zero command claims its mode
    changed = true;
  }
  if (changed) {  // PID state reset (stateless loop) and the loop's outputs cleared
    target_ = valve_action_ = {0, 0, 0, 0};
    limit_mask_ = 0;
  }
  latest_ = *c;
  rx_seq_ = c->seq;
  source_stamp_ms_ = c->source_stamp_ms;
  received_ms_ = now_ms;
  last_valid_ms_ = now_ms;
  received_ = true;
  active_ = true;
}

void Stm32Firmware::EnterSafeZero() {
  mode_ = 0;
  target_ = valve_action_ = {0, 0, 0, 0};
  limit_mask_ = 0;
  feedback_ready_ = false;
  active_ = false;
  failsafe_ = false;  // the next control step writes neutral outputs
}

void Stm32Firmware::ForceSafeZero() { EnterSafeZero(); }

bool Stm32Firmware::CommandValid(std::uint32_t now_ms) const {
  return active_ && !(now_ms - last_valid_ms_ > p_.command_timeout_ms);
}

void Stm32Firmware::SetNeutral() {
  valve_deg_ = {kNeutralDeg, kNeutralDeg, kNeutralDeg};
  swing_percent_ = 0;
  pump_percent_ = 0;
  for (std::size_t i = 0; i < 3; ++i) pwm_[i] = ServoAngleToCount(kNeutralDeg);
  pwm_[3] = EscPercentToCount(0);
  pwm_[4] = EscPercentToCount(0);
  valve_ = {0, 0, 0, 0};
}

void Stm32Firmware::ServoMap(const std::array<float, 4>& in) {
  std::array<float, 4> a;
  for (std::size_t i = 0; i < 4; ++i) a[i] = ClampAxis(in[i], p_.dead_zone);
  for (std::size_t i = 0; i < 3; ++i) {
    valve_deg_[i] = ValveAngle(a[i], kBand[i], p_.dead_zone);
    pwm_[i] = ServoAngleToCount(valve_deg_[i]);
  }
  swing_percent_ = a[3] * kSwingMaxPercent;
  pump_percent_ = (a[0] != 0.0f || a[1] != 0.0f || a[2] != 0.0f) ? kPumpPercent : 0.0f;
  pwm_[3] = EscPercentToCount(swing_percent_);
  pwm_[4] = EscPercentToCount(pump_percent_);
  for (std::size_t i = 0; i < 4; ++i) valve_[i] = a[i];
}

std::array<float, 4> Stm32Firmware::Limit(std::array<float, 4> v, const FirmwareSensors& s) const {
  // Firmware frame: positive boom/stick lengthen, positive bucket shortens, positive swing
  // increases the reported swing angle; so the "lengthening" command is v, v, -v.
  const float lengthening[3] = {v[0], v[1], -v[2]};
  for (std::size_t a = 0; a < 3; ++a) {
    if (s.length_cmm[a] >= p_.stroke_max_cmm[a] && lengthening[a] > 0.0f) v[a] = 0.0f;
    if (s.length_cmm[a] <= p_.stroke_min_cmm[a] && lengthening[a] < 0.0f) v[a] = 0.0f;
  }
  float yaw = s.yaw_deg;
  while (yaw > 180.0f) yaw -= 360.0f;
  while (yaw < -180.0f) yaw += 360.0f;
  if (yaw >= p_.swing_limit_deg && v[3] > 0.0f) v[3] = 0.0f;
  if (yaw <= -p_.swing_limit_deg && v[3] < 0.0f) v[3] = 0.0f;
  return v;
}

void Stm32Firmware::Control(std::uint32_t now_ms, const FirmwareSensors& s) {
  last_control_ms_ = now_ms;
  ++control_seq_;
  const bool valid = CommandValid(now_ms);
  feedback_ready_ = false;
  if (valid && mode_ == 1) {
    ServoMap(latest_.axis);  // tracks (Z1, Z2) are not modelled
    failsafe_ = false;
  } else if (valid && mode_ == 2 && s.encoder_ok && s.imu_ok) {
    // Targets in the firmware frame [mm/s; deg/s] (link_protocol's sign tables).
    const core::AxisArray ref_fw = WireToFirmware(
        CommandMode::kVelocity,
        {latest_.axis[0], latest_.axis[1], latest_.axis[2],
         std::fmin(p_.swing_ref_max_radps, std::fmax(-p_.swing_ref_max_radps, latest_.axis[3]))});
    std::array<float, 4> req;
    for (std::size_t a = 0; a < 3; ++a) req[a] = float(ref_fw[a]) * kMToMm;
    req[3] = float(ref_fw[3]) * kRadToDeg;
    const std::array<float, 4> tgt = Limit(req, s);
    // Measured speeds in the firmware frame: the encoders' (positive lengthening) for boom and
    // stick, the bucket's negated, the gyro for swing.
    const float meas[4] = {s.speed_cmmps[0] / 100.0f, s.speed_cmmps[1] / 100.0f,
                           -s.speed_cmmps[2] / 100.0f, s.yaw_rate_degps};
    std::array<float, 4> out;
    for (std::size_t a = 0; a < 4; ++a) {
      if (tgt[a] == 0.0f) {
        out[a] = 0.0f;  // no braking: a zero target is a zero output
        continue;
      }
      const float ff = tgt[a] > 0.0f ? p_.ff_pos[a] : p_.ff_neg[a];
      out[a] = std::fmin(1.0f, std::fmax(-1.0f, tgt[a] * ff + p_.kp[a] * (tgt[a] - meas[a])));
    }
    const std::array<float, 4> lim = Limit(out, s);
    limit_mask_ = 0;
    for (std::size_t a = 0; a < 4; ++a)
      if (req[a] != tgt[a] || out[a] != lim[a]) limit_mask_ |= 1u << a;
    target_ = tgt;
    valve_action_ = lim;
    ServoMap(lim);
    feedback_ready_ = true;
    failsafe_ = false;
  } else if (!failsafe_) {
    if (!valid) mode_ = 0;
    target_ = valve_action_ = {0, 0, 0, 0};
    limit_mask_ = 0;
    SetNeutral();
    failsafe_ = true;
  }
}

TelemetryRow Stm32Firmware::Telemetry(std::uint32_t now_ms, const FirmwareSensors& s) {
  const bool valid = CommandValid(now_ms);
  const bool timed_out = received_ && !valid;
  TelemetryRow r;
  r.control_seq = control_seq_;
  r.control_stamp_ms = last_control_ms_;
  r.sensor_seq = s.sensor_seq;
  r.sensor_stamp_ms = s.sensor_stamp_ms;
  r.sensor_is_new = s.sensor_seq != last_sent_sensor_seq_ ? 1 : 0;
  last_sent_sensor_seq_ = s.sensor_seq;
  r.command_rx_seq = rx_seq_;
  r.command_source_stamp_ms = source_stamp_ms_;
  r.command_received_stamp_ms = received_ms_;
  r.command_age_ms = received_ ? now_ms - received_ms_ : 0;
  if (valid && mode_ == 1)
    for (std::size_t a = 0; a < 4; ++a)
      r.command_action[a] = ClampAxis(latest_.axis[a], p_.dead_zone);
  for (std::size_t a = 0; a < 3; ++a) {
    r.pos_mm[a] = float(s.length_cmm[a]) / 100.0f;
    r.vel_mmps[a] = float(s.speed_cmmps[a]) / 100.0f;
  }
  r.boom_angle_deg = s.boom_angle_deg;
  r.arm_angle_deg = s.arm_angle_deg;
  r.bucket_angle_deg = s.bucket_angle_deg;
  r.swing_angle_deg = s.yaw_deg;
  r.swing_vel_degps = s.yaw_rate_degps;
  if (valid && mode_ == 2) {
    const core::AxisArray v_ref =
        FirmwareToWire(CommandMode::kVelocity, {target_[0], target_[1], target_[2], target_[3]});
    for (std::size_t a = 0; a < 4; ++a) {
      r.v_ref[a] = float(v_ref[a]);
      r.pid_out[a] = valve_action_[a];
    }
  }
  for (std::size_t a = 0; a < 3; ++a) r.valve_deg[a] = valve_deg_[a];
  r.swing_percent = swing_percent_;
  r.pump_percent = pump_percent_;
  r.pwm = pwm_;
  r.control_mode = valid && mode_ == 1 ? 1 : valid && mode_ == 2 ? 2 : 3;
  r.homing_complete = 1;
  r.command_valid = valid ? 1 : 0;
  r.command_timed_out = timed_out ? 1 : 0;
  r.control_enabled = valid && (mode_ == 1 || (mode_ == 2 && feedback_ready_)) ? 1 : 0;
  r.estop = 0;  // the firmware has no estop input
  r.limit_mask = mode_ == 2 ? limit_mask_ : 0;
  r.rs485_ok = s.encoder_ok ? 1 : 0;
  r.dwj_ok = 1;
  r.imu_ok = s.imu_ok ? 1 : 0;
  r.fault_flags =
      (s.encoder_ok ? 0u : 0x1u) | (s.imu_ok ? 0u : 0x4u) | (timed_out ? kFaultCommandTimeout : 0u);
  r.dropped_command_frames = dropped_frames_ + invalid_frames_;
  return r;
}

Stm32Firmware::Status Stm32Firmware::status(std::uint32_t now_ms) const {
  Status st;
  st.command_valid = CommandValid(now_ms);
  st.timed_out = received_ && !st.command_valid;
  st.supervisor_mode = mode_;
  st.control_mode = st.command_valid && mode_ == 1 ? 1 : st.command_valid && mode_ == 2 ? 2 : 3;
  st.command = latest_;
  st.rx_seq = rx_seq_;
  st.control_seq = control_seq_;
  st.invalid_frames = invalid_frames_;
  st.parse_failures = parse_failures_;
  st.dropped_frames = dropped_frames_;
  st.valve = valve_;
  for (std::size_t a = 0; a < 4; ++a) st.target[a] = target_[a];
  st.limit_mask = limit_mask_;
  return st;
}

}  // namespace autodig::deploy
