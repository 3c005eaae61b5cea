// The Jetson <-> STM32 wire contract (/work/shared/STM32-LINK.md) as code: the two command
// schemas (JSON lines, Jetson -> STM32) and the telemetry CSV (STM32 -> Jetson), both ways.
// Byte-compatible with the real controller; the only place where wire units (mm, deg, ms) and
// wire names (X1..Z2) meet the code's axis order and SI units is the telemetry row's users
// (Stm32Machine, the emulator), which convert in one function each.
//
// Lines are passed without their terminating '\n' (a trailing '\r' is the reader's to strip).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "autodig/core/axes.h"
#include "autodig/core/state.h"

namespace autodig::deploy {

inline constexpr std::string_view kManualSchema = "stm32_manual_command.v1";
inline constexpr std::string_view kVelocitySchema = "stm32_velocity_command.v1";
inline constexpr std::string_view kTelemetrySchema = "stm32_control_telemetry.v2";

// One command as it travels on the wire.
struct WireCommand {
  // kNormalized -> manual schema, kVelocity -> velocity schema.
  core::CommandMode mode = core::CommandMode::kVelocity;
  // [boom, stick, bucket, swing]: normalized actions in [-1, 1] (manual; wire Y2, Y1, X2, X1) or
  // m/s, m/s, m/s, rad/s (velocity; boom_mps, stick_mps, bucket_mps, swing_radps).
  core::AxisArray value{0, 0, 0, 0};
  // Manual schema's auxiliary channels Z1, Z2 (tracks); always zero for excavation.
  std::array<double, 2> aux{0, 0};
  std::uint32_t seq = 0;
  // The sender's clock when the command was made [ms] (wraps at 2^32).
  std::uint32_t source_stamp_ms = 0;

  bool IsZero() const;
};

// ---- Signs: the one place where the project's convention meets the wire's ------------------
//
// Inside the project (core::Command, hydraulics::kCommandToRate, MachineState): positive boom /
// stick LENGTHEN their cylinders, positive bucket SHORTENS the bucket cylinder, positive swing
// increases the yaw (turns the arm to the LEFT, +Y; core::Kinematics: the URDF swing joint, axis
// (0, 0, -1), is -yaw). The controller (MACHINE-FACTS, STM32-LINK.md sign table) works in its own
// axis frame ("firmware frame"): the cylinders as inside the project, but its swing angle is the
// URDF swing joint's value, so positive X1 / swing_radps turns the arm to the RIGHT and makes
// the reported swing_angle_deg increase. On the wire the manual schema is the firmware frame;
// the velocity schema's positive boom_mps / stick_mps SHORTEN (the firmware's loop targets are
// -1000 x boom_mps, -1000 x stick_mps, +1000 x bucket_mps, swing_radps in deg/s).
// Stm32Machine and the emulator convert through these functions only; no other code negates an
// axis for the link.

// Per-axis factor wire = factor * internal (= internal * factor back; each is +-1): manual
// {+1, +1, +1, -1}, velocity {-1, -1, +1, -1}.
core::AxisArray WireSigns(core::CommandMode mode);
// Internal command values -> the values sent in `mode`'s schema, and back.
core::AxisArray InternalToWire(core::CommandMode mode, const core::AxisArray& internal);
core::AxisArray WireToInternal(core::CommandMode mode, const core::AxisArray& wire);
// Wire values of `mode` -> the firmware frame (its loop targets and valve outputs), and back.
core::AxisArray WireToFirmware(core::CommandMode mode, const core::AxisArray& wire);
core::AxisArray FirmwareToWire(core::CommandMode mode, const core::AxisArray& firmware);
// Firmware frame (valve outputs, pid_out_*) -> internal: the swing is mirrored.
core::AxisArray FirmwareToInternal(const core::AxisArray& firmware);
// The controller's swing angle (unwrapped, [deg], the URDF joint value) <-> the internal yaw
// [rad]; the same factor for the swing rate (swing_vel_degps <-> yaw rate).
double YawFromReportedSwingDeg(double reported_deg);
double ReportedSwingDegFromYaw(double yaw_rad);

// Telemetry loop columns. boom_v_ref_mmps .. swing_v_ref_degps carry the velocity reference in
// the velocity schema's wire signs (the firmware prints -target for boom and stick, i.e. 1000 x
// the command it received, and 0 once a limit applies); pid_out_* carry the valve command in the
// firmware frame. These give both in internal signs.
core::AxisArray TelemetryVRefToInternal(const std::array<double, 4>& v_ref);
core::AxisArray TelemetryPidOutToInternal(const std::array<double, 4>& pid_out);

// fault_flags bit 4: set whenever a command was received once but none is valid now (after a
// watchdog timeout or a rejected command, until the next valid command), together with
// command_timed_out = 1. The controller's normal idle state, not a hardware fault.
inline constexpr std::uint32_t kFaultCommandTimeout = 1u << 4;

// The telemetry's swing_angle_deg is the IMU's yaw wrapped into [0, 360) (350 means 10 deg to
// the negative side). This gives the continuous signed angle [deg]: the branch of `reported`
// nearest `previous` (the last unwrapped value), or nearest 0 when there is none (the swing is
// limited to +-110 deg, so at start the branch within (-180, 180] is the machine's).
double UnwrapSwingDeg(double reported_deg, std::optional<double> previous_deg);

// Decimals used for command values on the wire (1e-6 m/s, 1e-6 of full action).
inline constexpr int kCommandDecimals = 6;

// Rounds a value to what the wire carries (kCommandDecimals decimals, -0 -> 0). Encoding a
// command and parsing it back gives exactly these values.
double WireRound(double v);

// The command as one JSON line, keys in the order of STM32-LINK.md, values in fixed notation
// with kCommandDecimals decimals and trailing zeros trimmed (zero prints as 0.0). Throws
// std::invalid_argument naming the axis for a non-finite value.
std::string EncodeCommand(const WireCommand& cmd);

// Strict, canonical decode of one command line (tests, tools: what EncodeCommand writes, and
// nothing else): a flat JSON object with exactly the keys of its schema. The STM32 itself is far
// more lenient; its parser is ParseCommandLikeFirmware (stm32_firmware.h). Unknown schema, a
// missing, duplicate or extra key, a non-number, a non-finite number, a sequence/stamp that is not
// an unsigned 32-bit integer, or trailing text give nullopt and *error naming the key and what was
// expected.
std::optional<WireCommand> ParseCommand(std::string_view line, std::string* error);

// One telemetry row, every column of STM32-LINK.md in wire units. Integers are unsigned; floats
// go out with 3 decimals (pid_out_* with 4).
struct TelemetryRow {
  std::uint32_t control_seq = 0;
  // STM32 clock [ms] at the control step / at the sensor sample.
  std::uint32_t control_stamp_ms = 0;
  std::uint32_t sensor_seq = 0;
  std::uint32_t sensor_stamp_ms = 0;
  std::uint32_t sensor_is_new = 0;
  // Last valid command: its seq, the sender's stamp, the STM32 clock at its receipt, its age.
  std::uint32_t command_rx_seq = 0;
  std::uint32_t command_source_stamp_ms = 0;
  std::uint32_t command_received_stamp_ms = 0;
  std::uint32_t command_age_ms = 0;
  // Held command of the active mode, as received (manual: action; velocity: m/s, rad/s).
  std::array<double, 4> command_action{0, 0, 0, 0};
  // Cable encoders: extension [mm] and rate [mm/s], boom, stick, bucket.
  std::array<double, 3> pos_mm{0, 0, 0};
  std::array<double, 3> vel_mmps{0, 0, 0};
  // Potentiometers (boom, bucket), stick from the linkage (180 - theta), IMU yaw [deg].
  double boom_angle_deg = 0, arm_angle_deg = 0, bucket_angle_deg = 0;
  double swing_angle_deg = 0, swing_vel_degps = 0;
  // Velocity references [mm/s; swing deg/s] and loop outputs (normalized).
  std::array<double, 4> v_ref{0, 0, 0, 0};
  std::array<double, 4> pid_out{0, 0, 0, 0};
  // Servo valve angles [deg, neutral 90], swing drive and pump [%].
  std::array<double, 3> valve_deg{90, 90, 90};
  double swing_percent = 0, pump_percent = 0;
  // PWM pulse widths [us]: boom, stick, bucket, swing, pump.
  std::array<std::uint32_t, 5> pwm{1500, 1500, 1500, 1500, 1000};
  // 1 manual, 2 velocity, 3 safe zero.
  std::uint32_t control_mode = 3;
  std::uint32_t homing_complete = 0, command_valid = 0, command_timed_out = 0;
  std::uint32_t control_enabled = 0, estop = 0;
  std::uint32_t limit_mask = 0, rs485_ok = 0, dwj_ok = 0, imu_ok = 0;
  std::uint32_t fault_flags = 0, dropped_command_frames = 0;
};

// Number of columns (schema_version included) and their names, in wire order.
std::size_t TelemetryColumnCount();
std::string_view TelemetryColumnName(std::size_t i);

// The header line: the column names joined by ','.
std::string TelemetryHeader();
// Empty if `line` is exactly the header, otherwise what differs (names the column).
std::string CheckTelemetryHeader(std::string_view line);
bool IsTelemetryHeader(std::string_view line);

// The row as one CSV line beginning with the schema.
std::string EncodeTelemetry(const TelemetryRow& row);
// Strict parse: exactly TelemetryColumnCount() fields, the schema first, unsigned decimal
// integers, finite decimal floats. nullopt and *error naming the column otherwise.
std::optional<TelemetryRow> ParseTelemetry(std::string_view line, std::string* error);

}  // namespace autodig::deploy
