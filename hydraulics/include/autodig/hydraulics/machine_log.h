// Reader for the real machine's own logs, in the project's internal signs and SI units.
//
// Two formats, detected from the text:
//  - "sweep19": the STM32's legacy 19-column telemetry of data/real-machine/ (the single-axis
//    sweeps). Header `field_1,...,field_19` or named (e.g. `t,x1,x2,y1,y2,s_boom,...`); the
//    columns are taken by position, in the README's order: time since boot [ms], joystick X1,
//    X2, Y1, Y2, encoder lengths boom/stick/bucket [mm], their speeds [mm/s], reported angles
//    boom/stick/bucket [deg], swing yaw [deg, wrapped to [0, 360)], swing rate [deg/s], RS485 ok,
//    ADC ok, IMU ok. A host-capture section (`host_time,raw_line` header, then rows whose
//    raw_line is a controller line) may follow: an empty raw_line (boom.csv's last line holds
//    only NUL bytes) is skipped, a non-empty one is read as a row of the log's format.
//  - "telemetry_v2": the controller's 55-column telemetry of STM32-LINK.md (rows begin with
//    `stm32_control_telemetry.v2`). With a header line (`schema_version,...`) the columns are
//    found by name, so a subset with the needed columns reads too (e.g. `autodig sim`'s
//    telemetry); without one the 55 columns are taken in STM32-LINK.md's order. A repeated
//    header (a controller reboot) is accepted if it names the same columns.
//
// Signs (core/axes, hydraulics::kCommandToRate): `action` is the manual (joystick) action,
// [boom, stick, bucket, swing] = [Y2, Y1, X2, X1]: positive lengthens the boom and stick
// cylinders, SHORTENS the bucket cylinder, increases swing yaw. `position` / `velocity` are in
// the rate frame: encoder length [m] and its rate [m/s] (positive lengthening), swing yaw [rad]
// and rate [rad/s]. The yaw is unwrapped from the controller's [0, 360) into a continuous signed
// angle (the first valid sample is put into (-180, 180] deg); rows with imu_ok = 0 are unwrapped
// against the last valid yaw and do not move that reference.
//
// Rows are kept exactly as logged: the sensors refresh at 10 Hz while rows may come faster, so
// some rows repeat the previous sample; glitched or clamped samples (a potentiometer at its
// clamp, a bucket angle of 0, rows before the encoders came up with ok = 0) are not removed.
// Rejecting them is the consumer's job (the ok flags say which sensors were up).
//
// Malformed input throws std::runtime_error "<file>:<line>: column '<name>': <what was
// expected>". Blank lines are skipped; CR/LF line ends are accepted.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "autodig/core/axes.h"

namespace autodig::hydraulics {

struct MachineLogRow {
  // Controller time [s] (sweep19: time since boot; telemetry_v2: control_stamp_ms).
  double time_s = 0.0;
  // Manual action in the internal (= joystick) signs, [boom, stick, bucket, swing], [-1, 1].
  // telemetry_v2: command_action_* (after the dead zone; 0 in velocity mode).
  core::AxisArray action{0, 0, 0, 0};
  // Encoder [m] for the cylinders, swing yaw [rad] unwrapped (continuous, signed).
  core::AxisArray position{0, 0, 0, 0};
  // Cylinder rates [m/s], positive lengthening; swing rate [rad/s].
  core::AxisArray velocity{0, 0, 0, 0};
  // Boom (potentiometer), stick (law of cosines), bucket (potentiometer) angles as the
  // controller reported them [rad].
  std::array<double, 3> reported_angle_rad{0, 0, 0};
  // Sensor status flags: RS485 encoders, ADC potentiometers (telemetry_v2: adc_ok, else
  // dwj_ok, else true), IMU.
  bool encoders_ok = false, adc_ok = false, imu_ok = false;
};

struct MachineLog {
  std::string path;
  std::string format;  // "sweep19" or "telemetry_v2"
  std::vector<MachineLogRow> rows;
};

// "sweep19", "telemetry_v2", or "" when `text` is neither (e.g. an identification log).
// Looks only at the first non-blank line.
std::string DetectMachineLogFormat(const std::string& text);

// Parses one log; `name` stands for the file in errors and becomes MachineLog::path.
MachineLog ParseMachineLog(const std::string& text, const std::string& name);
MachineLog ReadMachineLog(const std::string& path);
// Every *.csv in `dir` (not recursive), sorted by file name. Throws std::runtime_error if the
// folder cannot be read or holds no *.csv.
std::vector<MachineLog> ReadMachineLogDir(const std::string& dir);

}  // namespace autodig::hydraulics
