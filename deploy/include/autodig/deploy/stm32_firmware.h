// The real STM32 controller's logic (firmware Embodied-Construction-Lab/F407, data_celect), as
// a model the emulator runs: its command receiver and parser, the mode supervisor, the velocity
// loop with its actuator limits, the valve / servo mapping and the telemetry it fills, column by
// column as STM32-LINK.md describes them. No clock, no I/O and no plant: the caller feeds bytes
// with their arrival time, runs the 20-Hz control step with a sensor sample, and asks for rows.
// Written from the firmware's behaviour (not its code); numbers are the firmware's constants
// unless FirmwareParams takes them from the machine file (gains, strokes, timeout, dead zone),
// where real.yaml holds the same values.
//
// Axis order everywhere [boom, stick, bucket, swing]. Values that the firmware keeps as float
// are float here too (strtof's rounding of a command is part of what reaches the loop).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/core/axes.h"
#include "autodig/core/state.h"
#include "autodig/deploy/link_protocol.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::deploy {

// The receiver's frame buffer holds 384 bytes with the terminator: a line of up to 383 bytes
// (without '\n'; every '\r' is skipped) is a frame; a longer one is dropped silently (counted in
// dropped_command_frames, no safe zero).
inline constexpr std::size_t kFirmwareMaxFrame = 383;
// Frames waiting between two passes of the main loop (a ring of 4 slots holds 3).
inline constexpr std::size_t kFirmwareFrameSlots = 3;

// One command as the firmware's parser reads it (wire signs, floats).
struct FirmwareCommand {
  core::CommandMode mode = core::CommandMode::kVelocity;
  std::array<float, 4> axis{0, 0, 0, 0};  // [boom, stick, bucket, swing] = [Y2, Y1, X2, X1]
  std::array<float, 2> aux{0, 0};         // Z1, Z2 (manual only)
  std::uint32_t seq = 0;
  std::uint32_t source_stamp_ms = 0;

  // As a WireCommand (the floats widened to double).
  WireCommand ToWire() const;
};

// The firmware's parser (STM32-LINK.md "How permissive the real parser is"): the schema is found
// by searching for "schema_version" (the manual schema is tried first), every value by searching
// for its quoted key (the first occurrence wins), optional blanks, ':', optional blanks, then
// strtof (so a leading '+', a hex float, "1e-3" are accepted); the number must be followed by
// optional blanks and ',' or '}'. Rejected: a missing key, a value strtof cannot read or reports
// out of range (1e999, also an underflow such as 1e-50), NaN or infinity; a command_seq /
// command_source_stamp_ms that is negative, not decimal or above 2^32 - 1. Extra keys and text
// after the object are ignored.
std::optional<FirmwareCommand> ParseCommandLikeFirmware(std::string_view frame);

// The firmware's zero test (mode claims, zero motion): manual, every axis and Z1, Z2 within the
// 0.15 dead zone; velocity, every axis within 1e-6.
bool FirmwareIsZero(const FirmwareCommand& c);

// Firmware constants and the machine-file values the firmware shares.
struct FirmwareParams {
  // Manual action dead zone (also applied to the velocity loop's valve output by the servo
  // map) and the command watchdog [ms] ("timed out" once more than this has passed).
  float dead_zone = 0.15f;
  std::uint32_t command_timeout_ms = 300;
  // Velocity loop: feedforward gains per target direction (1/full scale) and kp, internal axis
  // sign (positive boom/stick lengthen, bucket shortens, swing increases yaw).
  std::array<float, 4> ff_pos{1 / 30.0f, 1 / 60.0f, 1 / 61.0f, 1 / 50.0f};
  std::array<float, 4> ff_neg{1 / 30.0f, 1 / 42.5f, 1 / 36.5f, 1 / 50.0f};
  std::array<float, 4> kp{0.003f, 0.003f, 0.003f, 0.01f};
  // |swing_radps| is clamped to this before the loop [rad/s].
  float swing_ref_max_radps = 0.34f;
  // Actuator limits: encoder strokes [0.01 mm] and the yaw limit [deg] (yaw taken in
  // (-180, 180]).
  std::array<std::int32_t, 3> stroke_min_cmm{8000, 6000, 6000};
  std::array<std::int32_t, 3> stroke_max_cmm{19000, 22000, 16000};
  float swing_limit_deg = 110.0f;
};
// The gains, strokes, swing limit, dead zone (boom's) and timeout of a machine file.
FirmwareParams FirmwareParamsFrom(const hydraulics::MachineParams& p);

// One sensor sample as the firmware holds it.
struct FirmwareSensors {
  // Cable encoders [0.01 mm] and their rates [0.01 mm/s], positive lengthening; the sample's
  // sequence number and stamp (the encoder poll, 10 Hz).
  std::array<std::int32_t, 3> length_cmm{0, 0, 0};
  std::array<std::int32_t, 3> speed_cmmps{0, 0, 0};
  std::uint32_t sensor_seq = 0, sensor_stamp_ms = 0;
  // Potentiometer angles (boom, bucket) and the stick angle from the linkage [deg].
  double boom_angle_deg = 0, arm_angle_deg = 0, bucket_angle_deg = 0;
  // IMU: the integrated yaw wrapped into [0, 360) and the gyro rate [deg/s].
  float yaw_deg = 0, yaw_rate_degps = 0;
  bool encoder_ok = true, imu_ok = true;
};

// The IMU's yaw report: any angle [deg] wrapped into [0, 360).
float WrapYaw360(double yaw_deg);

class Stm32Firmware {
 public:
  explicit Stm32Firmware(FirmwareParams p = {});

  // Bytes from the UART at now_ms (boot = 0). Complete frames are parsed and applied at once
  // (the main loop does so between control steps). Returns the frames that parsed, in order.
  std::vector<FirmwareCommand> Receive(std::string_view bytes, std::uint32_t now_ms);
  // The 20-Hz control step: watchdog, manual mapping or velocity loop, servo outputs.
  void Control(std::uint32_t now_ms, const FirmwareSensors& s);
  // The telemetry row the firmware sends at now_ms (marks the sensor sample as sent).
  TelemetryRow Telemetry(std::uint32_t now_ms, const FirmwareSensors& s);
  // Safe zero from outside (the emulator's estop hook): as a rejected command does.
  void ForceSafeZero();

  // What the valves do: each axis's action after the dead zone, in [-1, 1], internal sign (the
  // firmware's axis sign), [boom, stick, bucket, swing]. The plant's input.
  const core::AxisArray& valve() const { return valve_; }

  // State for tests and the emulator's snapshot.
  struct Status {
    // control_mode as reported (1 manual, 2 velocity, 3 safe zero) and the supervisor's own
    // mode (0 safe zero, 1, 2).
    std::uint32_t control_mode = 3;
    std::uint32_t supervisor_mode = 0;
    bool command_valid = false, timed_out = false;
    FirmwareCommand command;  // the latest accepted command
    std::uint32_t rx_seq = 0;
    std::uint32_t control_seq = 0;
    std::uint32_t invalid_frames = 0;  // parse, sequence and mode rejections
    std::uint32_t parse_failures = 0;  // of those, frames that did not parse
    std::uint32_t dropped_frames = 0;  // receiver drops (over-long, queue full)
    core::AxisArray valve{0, 0, 0, 0};
    core::AxisArray target{0, 0, 0, 0};  // velocity loop targets [mm/s, deg/s], internal sign
    std::uint32_t limit_mask = 0;
  };
  Status status(std::uint32_t now_ms) const;

 private:
  void Apply(const std::string& frame, std::uint32_t now_ms, std::vector<FirmwareCommand>* out);
  void EnterSafeZero();
  bool CommandValid(std::uint32_t now_ms) const;
  void SetNeutral();
  void ServoMap(const std::array<float, 4>& action);
  std::array<float, 4> Limit(std::array<float, 4> v, const FirmwareSensors& s) const;

  FirmwareParams p_;
  // Receiver.
  std::string current_;
  bool dropping_ = false;
  std::uint32_t dropped_frames_ = 0;
  // Supervisor and the command.
  std::uint32_t mode_ = 0;  // 0 safe zero, 1 manual, 2 velocity
  FirmwareCommand latest_;
  std::uint32_t rx_seq_ = 0, source_stamp_ms_ = 0, received_ms_ = 0, last_valid_ms_ = 0;
  bool received_ = false, active_ = false, failsafe_ = true;
  std::uint32_t invalid_frames_ = 0, parse_failures_ = 0;
  // Control outputs.
  std::uint32_t control_seq_ = 0, last_control_ms_ = 0;
  std::array<float, 4> target_{0, 0, 0, 0}, valve_action_{0, 0, 0, 0};
  std::uint32_t limit_mask_ = 0;
  bool feedback_ready_ = false;
  // Servo map outputs: valve angles [deg] (boom, stick, bucket), swing and pump [%], PCA9685
  // counts (boom, stick, bucket, swing, pump), the plant's valve openings.
  std::array<float, 3> valve_deg_{90, 90, 90};
  float swing_percent_ = 0, pump_percent_ = 0;
  std::array<std::uint32_t, 5> pwm_{306, 306, 306, 306, 306};
  core::AxisArray valve_{0, 0, 0, 0};
  std::uint32_t last_sent_sensor_seq_ = 0;
};

// PCA9685 counts for a servo angle [deg] and for an ESC speed [%] (50 Hz, 26.54 MHz clock:
// 1500 us -> 306).
std::uint32_t ServoAngleToCount(float angle_deg);
std::uint32_t EscPercentToCount(float percent);

}  // namespace autodig::deploy
