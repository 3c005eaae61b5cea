// The STM32 side of the link, emulated: the hardware emulator behind the same wire contract,
// so that a deployment run against it takes exactly the path it would take on the machine.
//
// Every control period (50 ms on a steady clock, real time) it reads the command lines that
// arrived, hands each to hydraulics::ControllerStep (a line that does not parse takes the
// malformed path: safe zero), steps the actuator model over the period (no external load) and
// writes one telemetry row (the header first). Sensors refresh every 100 ms: cylinder encoders
// quantized to 0.0125 mm with rates from successive samples, boom/bucket "potentiometers" (the
// URDF joint angle), the stick angle 180 deg - theta from the linkage, the IMU yaw and rate. The
// velocity loop sees the sensed rates, as the STM32 does.
//
// Emulator-only choices (not in the contract): servo valves span 90 +- 45 deg over a valve of
// +-1; PWM is 1000-2000 us; the pump runs at pump_percent. Z1/Z2 (tracks) are not modelled: a
// manual command with a nonzero Z1 or Z2 is treated as malformed.
//
// Runs on its own thread between Start() and Stop(). The fault hooks and snapshot() are
// thread-safe.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "autodig/deploy/link_protocol.h"
#include "autodig/deploy/serial_port.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/controller.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::deploy {

struct EmulatorConfig {
  // Control/telemetry period and sensor refresh [s] (STM32-LINK.md).
  double control_period_s = 0.05;
  double sensor_period_s = 0.10;
  // Actuator integration steps per control period.
  int substeps = 5;
  // Cable-encoder resolution [m].
  double encoder_resolution_m = 0.0125e-3;
  // Initial cylinder encoder positions [m] (boom, stick, bucket) and yaw [rad].
  core::CylArray initial_cyl_m{0.135, 0.14, 0.11};
  double initial_yaw_rad = 0.0;
  // Fixed pump setting [%].
  double pump_percent = 60.0;
  // Servo throw for a full valve [deg] around the 90-deg neutral.
  double servo_throw_deg = 45.0;
};

class Stm32Emulator {
 public:
  // Takes the link's STM32 end (e.g. PtyPair::master). Throws std::invalid_argument naming the
  // field for a bad config, or the linkage's error.
  Stm32Emulator(hydraulics::MachineParams params, Fd link, EmulatorConfig config = {});
  ~Stm32Emulator();
  Stm32Emulator(const Stm32Emulator&) = delete;
  Stm32Emulator& operator=(const Stm32Emulator&) = delete;

  void Start();
  void Stop();
  bool running() const { return thread_.joinable(); }

  // Fault injection (tests): the estop button (safe zero, estop = 1, control disabled, while
  // held); a frozen sensor sample (sensor_seq and the readings stop updating); the next row
  // replaced by a corrupt one (a row cut short); fault_flags reported as given.
  void SetEstop(bool pressed);
  void FreezeSensors(bool frozen);
  void EmitGarbageRow();
  void SetFaultFlags(std::uint32_t flags);
  // Command recording (tests: what reached the controller): while on, every command line that
  // parsed is kept, in arrival order. Turning it on clears what was recorded.
  void RecordCommands(bool on);
  std::vector<WireCommand> recorded_commands() const;

  // What the emulator knows (truth, for tests; the deployment side never sees this).
  struct Snapshot {
    core::AxisArray position{0, 0, 0, 0};  // encoder [m] (unquantized) and yaw [rad]
    core::AxisArray velocity{0, 0, 0, 0};  // rate frame
    hydraulics::ControllerState controller;
    std::uint32_t control_seq = 0;
    std::uint32_t commands_received = 0;  // lines that parsed
    std::uint32_t malformed_lines = 0;
    std::uint32_t rows_dropped = 0;  // rows the link had no room for
  };
  Snapshot snapshot() const;

  const hydraulics::MachineParams& params() const { return params_; }

 private:
  void Run();
  void Period(std::uint32_t now_ms);
  void SampleSensors(std::uint32_t now_ms);
  TelemetryRow MakeRow(std::uint32_t now_ms) const;
  void WriteLine(const std::string& line);

  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  EmulatorConfig config_;
  Fd link_;
  LineReader reader_;

  std::thread thread_;
  std::atomic<bool> stop_{false};

  mutable std::mutex mu_;  // guards everything below
  hydraulics::ControllerState ctrl_;
  hydraulics::ActuatorState act_;
  core::AxisArray position_{0, 0, 0, 0};
  // Latest sensor sample.
  core::CylArray enc_m_{0, 0, 0};
  core::CylArray enc_vel_mps_{0, 0, 0};
  double yaw_rad_ = 0.0, yaw_rate_radps_ = 0.0;
  core::CylArray pot_rad_{0, 0, 0};
  bool have_sample_ = false;
  std::uint32_t sensor_seq_ = 0, sensor_stamp_ms_ = 0;
  bool sensor_is_new_ = false;
  std::uint32_t next_sensor_ms_ = 0;
  std::uint32_t control_seq_ = 0;
  std::uint32_t cmd_source_stamp_ms_ = 0, cmd_received_ms_ = 0;
  std::uint32_t commands_received_ = 0, malformed_ = 0, rows_dropped_ = 0;
  bool header_sent_ = false;
  bool estop_ = false, freeze_ = false, garbage_next_ = false;
  std::uint32_t fault_flags_ = 0;
  bool record_ = false;
  std::vector<WireCommand> recorded_;
};

}  // namespace autodig::deploy
