// The STM32 side of the link, emulated: the hardware emulator behind the same wire contract,
// so that a deployment run against it takes exactly the path it would take on the machine.
//
// The controller is Stm32Firmware (stm32_firmware.h), the real firmware's logic: its lenient
// parser and 383-byte frame buffer, the mode supervisor, the velocity loop in the firmware's
// signs, the actuator limits, the servo map and the telemetry columns as the firmware fills them
// (yaw in [0, 360), fault bit 0x10 and command_timed_out after a timeout or rejection, ...).
// Command bytes are handed to it as they arrive (stamped on the emulator's millisecond clock,
// boot = Start()); every control period (50 ms, real time) it runs the control step, one
// telemetry row goes out (the header first) and the actuator model is stepped over the period
// with the valves the firmware set (no external load). Sensors: the cable encoders are polled
// every 100 ms (pulses of 0.0125 mm, reported in 0.01 mm, rates from successive polls), the IMU
// yaw and gyro every period; boom/bucket "potentiometers" give the joint angle, the stick angle
// is 180 deg - theta from the linkage. The reported yaw is the plant's yaw wrapped into [0, 360).
//
// Emulator-only (not in the firmware): the fault hooks below; the estop hook forces safe zero
// and reports estop = 1 (the real firmware always reports 0); tracks (Z1/Z2) are not modelled.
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
#include "autodig/deploy/stm32_firmware.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::deploy {

struct EmulatorConfig {
  // Control/telemetry period and sensor refresh [s] (STM32-LINK.md).
  double control_period_s = 0.05;
  double sensor_period_s = 0.10;
  // Actuator integration steps per control period.
  int substeps = 5;
  // Cable-encoder resolution (one pulse) [m].
  double encoder_resolution_m = 0.0125e-3;
  // Initial cylinder encoder positions [m] (boom, stick, bucket) and yaw [rad] (signed; the
  // IMU reports it wrapped into [0, 360) deg).
  core::CylArray initial_cyl_m{0.135, 0.14, 0.11};
  double initial_yaw_rad = 0.0;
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
  // replaced by a corrupt one (a row cut short); fault_flags OR-ed into the firmware's own.
  void SetEstop(bool pressed);
  void FreezeSensors(bool frozen);
  void EmitGarbageRow();
  void SetFaultFlags(std::uint32_t flags);
  // Command recording (tests: what reached the controller): while on, every command frame that
  // the firmware's parser read is kept, in arrival order, as on the wire (wire signs; values as
  // the firmware's floats). Turning it on clears what was recorded.
  void RecordCommands(bool on);
  std::vector<WireCommand> recorded_commands() const;

  // What the emulator knows (truth, for tests; the deployment side never sees this).
  struct Snapshot {
    core::AxisArray position{0, 0, 0, 0};  // encoder [m] (unquantized) and yaw [rad]
    core::AxisArray velocity{0, 0, 0, 0};  // rate frame
    Stm32Firmware::Status firmware;        // at the last control period
    std::uint32_t control_seq = 0;
    std::uint32_t commands_received = 0;  // frames that parsed
    std::uint32_t malformed_lines = 0;    // frames that did not parse
    std::uint32_t rows_dropped = 0;       // rows the link had no room for
  };
  Snapshot snapshot() const;

  const hydraulics::MachineParams& params() const { return params_; }

 private:
  void Run();
  void ReadCommands(std::uint32_t now_ms);
  void Period(std::uint32_t now_ms);
  void SampleEncoders(std::uint32_t now_ms);
  void SampleImuAndPots();
  void WriteLine(const std::string& line);

  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  EmulatorConfig config_;
  Fd link_;

  std::thread thread_;
  std::atomic<bool> stop_{false};

  mutable std::mutex mu_;  // guards everything below
  Stm32Firmware fw_;
  Stm32Firmware::Status fw_status_;
  hydraulics::ActuatorState act_;
  core::AxisArray position_{0, 0, 0, 0};
  // Latest sensor sample, as the firmware holds it.
  FirmwareSensors sensors_;
  std::array<long long, 3> last_pulses_{0, 0, 0};
  bool have_sample_ = false;
  std::uint32_t next_sensor_ms_ = 0;
  std::uint32_t commands_received_ = 0, malformed_ = 0, rows_dropped_ = 0;
  bool header_sent_ = false;
  bool estop_ = false, freeze_ = false, garbage_next_ = false;
  std::uint32_t fault_flags_ = 0;
  bool record_ = false;
  std::vector<WireCommand> recorded_;
};

}  // namespace autodig::deploy
