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
// With no hook used the emulator behaves as the firmware does; the link-fault hooks model what
// happens on the wire or to the controller (a vanished port, a stalled or corrupted telemetry
// stream, late rows, a reboot, lost commands), each taking effect at the next control period.
//
// Runs on its own thread between Start() and Stop(). The fault hooks and snapshot() are
// thread-safe.
#pragma once

#include <atomic>
#include <chrono>
#include <cmath>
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
  // Link faults (tests, and autodig-emulator --inject). Each takes effect at the next control
  // period; Snapshot::fault_s says when.
  //  - Disconnect(): the port vanishes (a USB-serial adapter pulled): the emulator closes its
  //    end of the link, so the client's reads hang up, and keeps running without I/O (its
  //    command watchdog drops it to safe zero 300 ms after the last command).
  //  - StallTelemetry(true): no rows are sent (the port stays open, commands are still taken).
  //  - InjectBytes(b): the bytes go out on the telemetry line before the next row (noise).
  //  - DelayNextRow(n): the next row is held back and sent after the n rows that follow it (it
  //    arrives late, with an old control_seq).
  //  - Reboot(silent_s): the controller restarts: firmware state reset (safe zero, command_rx_seq
  //    0), its clock and control_seq / sensor_seq restart from zero, the IMU yaw restarts at 0
  //    where the machine stands (it integrates from boot), nothing is sent for silent_s, then the
  //    header and the rows of the new boot. The plant keeps its state.
  //  - DropCommands(true): the bytes the client sends are lost (a broken TX wire): the firmware
  //    sees no command and its watchdog drops it to safe zero.
  //  - DropToSafeZero(): the firmware leaves its mode on its own (as after a rejected command:
  //    control_mode 3, command_timed_out 1, fault bit 0x10), valves neutral at the next step.
  void Disconnect();
  void StallTelemetry(bool stalled);
  void InjectBytes(std::string bytes);
  void DelayNextRow(int rows);
  void Reboot(double silent_s = 0.1);
  void DropCommands(bool dropped);
  void DropToSafeZero();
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
    // Times on the steady clock (seconds since its epoch, as Stm32Machine::Now()); NaN if none.
    double fault_s = NAN;          // when the latest link-fault hook took effect
    double neutral_since_s = NAN;  // the control step since which every valve is neutral
    double last_accepted_s = NAN;  // when the firmware last accepted a command frame
    bool linked = true;            // false after Disconnect()
    std::uint32_t boots = 1;       // 1 + reboots
  };
  Snapshot snapshot() const;

  const hydraulics::MachineParams& params() const { return params_; }

 private:
  void Run();
  std::uint32_t NowMs() const;  // since boot (emulator thread)
  void ReadCommands();
  void Period();
  void ApplyPendingFaults(double now_s);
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
  // Link-fault state (see the hooks).
  std::chrono::steady_clock::time_point boot_;
  bool disconnect_pending_ = false, stall_ = false, drop_commands_ = false;
  bool reboot_pending_ = false;
  double reboot_silent_s_ = 0, silent_until_s_ = 0;
  std::string inject_bytes_;
  int delay_next_ = 0;  // > 0: hold the next row back for this many rows
  std::vector<std::pair<int, std::string>> held_rows_;  // (rows still to wait, line)
  double yaw_offset_rad_ = 0;  // the IMU's zero (the yaw at the latest boot)
  double fault_s_ = NAN, neutral_since_s_ = NAN, last_accepted_s_ = NAN;
  std::uint32_t boots_ = 1;
};

}  // namespace autodig::deploy
