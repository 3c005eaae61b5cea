// The telemetry CSV row (STM32 -> Jetson), both directions: deploy::ParseTelemetry (every row
// Stm32Machine receives), deploy::CheckTelemetryHeader, deploy::EncodeTelemetry (the emulator).
//
// Invariants: a row that parses encodes into a row that parses to the same integers, and the
// encoding is then stable; a row made from raw bytes (any finite values) encodes into a row that
// parses to its integers and to its floats rounded to the printed decimals.
#include <cmath>
#include <cstring>

#include "autodig/deploy/link_protocol.h"
#include "fuzz_util.h"

namespace {

using autodig::deploy::EncodeTelemetry;
using autodig::deploy::ParseTelemetry;
using autodig::deploy::TelemetryRow;

// The row's numbers in column order (both kinds), for comparisons.
struct Fields {
  std::vector<std::uint32_t> u;
  std::vector<double> f;
};
Fields Of(const TelemetryRow& r) {
  Fields x;
  x.u = {r.control_seq,
         r.control_stamp_ms,
         r.sensor_seq,
         r.sensor_stamp_ms,
         r.sensor_is_new,
         r.command_rx_seq,
         r.command_source_stamp_ms,
         r.command_received_stamp_ms,
         r.command_age_ms};
  for (auto v : r.pwm) x.u.push_back(v);
  for (auto v : {r.control_mode, r.homing_complete, r.command_valid, r.command_timed_out,
                 r.control_enabled, r.estop, r.limit_mask, r.rs485_ok, r.dwj_ok, r.imu_ok,
                 r.fault_flags, r.dropped_command_frames})
    x.u.push_back(v);
  for (double v : r.command_action) x.f.push_back(v);
  for (double v : r.pos_mm) x.f.push_back(v);
  for (double v : r.vel_mmps) x.f.push_back(v);
  for (double v : {r.boom_angle_deg, r.arm_angle_deg, r.bucket_angle_deg, r.swing_angle_deg,
                   r.swing_vel_degps})
    x.f.push_back(v);
  for (double v : r.v_ref) x.f.push_back(v);
  for (double v : r.pid_out) x.f.push_back(v);
  for (double v : r.valve_deg) x.f.push_back(v);
  x.f.push_back(r.swing_percent);
  x.f.push_back(r.pump_percent);
  return x;
}

// Encodes `row`, parses it back; the integers must survive exactly, the floats to within the
// printed 3 decimals (relative rounding for values beyond double's decimal precision).
void CheckRoundTrip(const TelemetryRow& row) {
  const std::string line = EncodeTelemetry(row);
  std::string error;
  const auto back = ParseTelemetry(line, &error);
  FUZZ_CHECK(back.has_value(), "encoded row does not parse: " + error + "\n  " + line);
  const Fields a = Of(row), b = Of(*back);
  FUZZ_CHECK(a.u == b.u, "integers differ after a round trip: " + line);
  for (std::size_t i = 0; i < a.f.size(); ++i)
    FUZZ_CHECK(std::fabs(a.f[i] - b.f[i]) <= 5e-4 * (1 + 1e-9) + 1e-15 * std::fabs(a.f[i]),
               "float " + std::to_string(i) + " differs after a round trip: " + line);
  FUZZ_CHECK(EncodeTelemetry(*back) == line, "encoding is not stable: " + line);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text = autodig::fuzz::AsText(data, size);
  (void)autodig::deploy::CheckTelemetryHeader(text);
  std::string error;
  if (const auto row = ParseTelemetry(text, &error)) {
    const std::string line = EncodeTelemetry(*row);
    const auto back = ParseTelemetry(line, &error);
    FUZZ_CHECK(back.has_value(), "re-encoded row does not parse: " + error + "\n  " + line);
    FUZZ_CHECK(Of(*row).u == Of(*back).u, "integers differ after a round trip: " + line);
    FUZZ_CHECK(EncodeTelemetry(*back) == line, "encoding is not stable: " + line);
  }

  // The bytes as a row: 21 integers then 26 doubles (non-finite ones print as 0, documented).
  TelemetryRow r;
  Fields proto = Of(r);
  const std::size_t need = proto.u.size() * 4 + proto.f.size() * 8;
  if (size >= need) {
    std::uint32_t* u[] = {&r.control_seq,
                          &r.control_stamp_ms,
                          &r.sensor_seq,
                          &r.sensor_stamp_ms,
                          &r.sensor_is_new,
                          &r.command_rx_seq,
                          &r.command_source_stamp_ms,
                          &r.command_received_stamp_ms,
                          &r.command_age_ms,
                          &r.pwm[0],
                          &r.pwm[1],
                          &r.pwm[2],
                          &r.pwm[3],
                          &r.pwm[4],
                          &r.control_mode,
                          &r.homing_complete,
                          &r.command_valid,
                          &r.command_timed_out,
                          &r.control_enabled,
                          &r.estop,
                          &r.limit_mask,
                          &r.rs485_ok,
                          &r.dwj_ok,
                          &r.imu_ok,
                          &r.fault_flags,
                          &r.dropped_command_frames};
    double* f[] = {
        &r.command_action[0], &r.command_action[1], &r.command_action[2], &r.command_action[3],
        &r.pos_mm[0],         &r.pos_mm[1],         &r.pos_mm[2],         &r.vel_mmps[0],
        &r.vel_mmps[1],       &r.vel_mmps[2],       &r.boom_angle_deg,    &r.arm_angle_deg,
        &r.bucket_angle_deg,  &r.swing_angle_deg,   &r.swing_vel_degps,   &r.v_ref[0],
        &r.v_ref[1],          &r.v_ref[2],          &r.v_ref[3],          &r.pid_out[0],
        &r.pid_out[1],        &r.pid_out[2],        &r.pid_out[3],        &r.valve_deg[0],
        &r.valve_deg[1],      &r.valve_deg[2],      &r.swing_percent,     &r.pump_percent};
    static_assert(sizeof u / sizeof u[0] == 26 && sizeof f / sizeof f[0] == 28);
    const std::uint8_t* p = data;
    for (auto* x : u) {
      std::memcpy(x, p, 4);
      p += 4;
    }
    for (auto* x : f) {
      if (p + 8 > data + size) break;
      std::memcpy(x, p, 8);
      if (!std::isfinite(*x)) *x = 0.0;
      p += 8;
    }
    CheckRoundTrip(r);
  }
  return 0;
}
