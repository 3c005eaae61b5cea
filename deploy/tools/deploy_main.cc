// autodig-deploy: the deployment binary (no simulator, no MuJoCo). Subcommands:
//   check --port DEV   watch the link, report rate/mode/faults, claim velocity mode with zeros.
//   move, tasks        the RL Tracker on the machine (tracker_commands.h).
#include <cmath>
#include <cstdio>
#include <exception>
#include <set>
#include <string>
#include <vector>

#include "autodig/core/files.h"
#include "autodig/deploy/serial_port.h"
#include "autodig/deploy/stm32_machine.h"
#include "autodig/hydraulics/machine_params.h"
#include "tool_util.h"
#include "tracker_commands.h"

namespace {

using autodig::deploy::Stm32Machine;

constexpr const char* kUsageHead =
    "usage: autodig-deploy <command> [options]\n"
    "\n"
    "commands:\n"
    "  check --port DEV [--duration S] [--machine FILE.yaml]\n"
    "      Opens the STM32 link (460800 8N1), reads telemetry for S seconds (default 2), prints\n"
    "      the row rate, the sensor rate, the control mode and any fault; then claims velocity\n"
    "      mode with an all-zero command and prints the claim's acknowledgment latency, and\n"
    "      waits for the controller's watchdog to drop back to safe zero. fault_flags 0x10\n"
    "      (command timed out) is the controller's idle state, not a fault, so check may run\n"
    "      again at once. Exit 0 if all is well, 1 on a fault, 2 on a usage error.\n"
    "\n";
constexpr const char* kUsageTail =
    "\n"
    "  --help   this text\n";

const std::string kUsage =
    std::string(kUsageHead) + autodig::deploy::tools::kTrackerUsage + kUsageTail;

int Usage(const std::string& why) {
  std::fprintf(stderr, "autodig-deploy: %s\n\n%s", why.c_str(), kUsage.c_str());
  return 2;
}

const char* ModeText(std::uint32_t m) {
  switch (m) {
    case 1:
      return "manual";
    case 2:
      return "velocity";
    case 3:
      return "safe zero";
    default:
      return "invalid";
  }
}

int Check(const std::vector<std::string>& args) {
  std::string port, machine = autodig::core::AssetPath("machines/real.yaml");
  double duration = 2.0;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--help" || a == "-h") {
      std::fputs(kUsage.c_str(), stdout);
      return 0;
    }
    if (a != "--port" && a != "--duration" && a != "--machine")
      return Usage("check: unknown argument '" + a + "' (known: --port, --duration, --machine)");
    if (i + 1 >= args.size()) return Usage("check: " + a + " needs a value");
    const std::string& v = args[++i];
    if (a == "--port") {
      port = v;
    } else if (a == "--machine") {
      machine = v;
    } else {
      std::size_t used = 0;
      try {
        duration = std::stod(v, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != v.size() || !(duration >= 0.2 && duration <= 600))
        return Usage("check: --duration: expected seconds in [0.2, 600], got '" + v + "'");
    }
  }
  if (port.empty()) return Usage("check: --port DEV is required (e.g. --port /dev/ttyTHS1)");

  const auto params = autodig::hydraulics::LoadMachineParams(machine);
  Stm32Machine m(autodig::deploy::OpenSerial(port), params);
  std::printf("port: %s (460800 8N1)\n", port.c_str());

  // 1. Watch.
  const double t0 = Stm32Machine::Now();
  double first_row_s = -1, last_row_s = -1;
  std::uint64_t first_rows = 0;
  std::set<std::uint32_t> sensor_seqs;
  while (Stm32Machine::Now() - t0 < duration && !m.faulted()) {
    if (!m.WaitRow(std::min(0.25, duration - (Stm32Machine::Now() - t0)))) continue;
    if (first_row_s < 0) {
      first_row_s = m.last_row_time_s();
      first_rows = m.rows_received();
    }
    last_row_s = m.last_row_time_s();
    sensor_seqs.insert(m.last_row()->sensor_seq);
  }
  if (!m.last_row()) {
    std::printf("telemetry: no rows in %.2f s (%llu lines that did not parse)\n",
                Stm32Machine::Now() - t0, static_cast<unsigned long long>(m.bad_lines()));
    if (m.faulted()) std::printf("fault: %s\n", m.fault().c_str());
    std::printf("check: FAILED (no telemetry; is the controller powered and on this port?)\n");
    return 1;
  }
  const double span = last_row_s - first_row_s;
  const double rate = span > 0 ? double(m.rows_received() - first_rows) / span : 0.0;
  const double sensor_rate = span > 0 ? double(sensor_seqs.size() - 1) / span : 0.0;
  std::printf("telemetry: %llu rows in %.2f s (%.1f rows/s), sensors %.1f Hz, %llu bad lines\n",
              static_cast<unsigned long long>(m.rows_received()), Stm32Machine::Now() - t0, rate,
              sensor_rate, static_cast<unsigned long long>(m.bad_lines()));
  const auto& r = *m.last_row();
  // fault_flags 0x10 with command_timed_out 1 is the controller's idle state after an earlier
  // session's last command (its watchdog) or a rejected command: not a fault.
  std::printf(
      "state: control_mode %u (%s), estop %u, fault_flags 0x%x%s, command_timed_out %u, "
      "command_rx_seq %u, dropped_command_frames %u\n",
      r.control_mode, ModeText(r.control_mode), r.estop, r.fault_flags,
      (r.fault_flags & autodig::deploy::kFaultCommandTimeout) ? " (0x10: idle after a command)"
                                                              : "",
      r.command_timed_out, r.command_rx_seq, r.dropped_command_frames);
  autodig::core::MachineState s;
  if (m.Read(&s))
    std::printf(
        "machine: boom %.3f mm, stick %.3f mm, bucket %.3f mm, swing %.2f deg; tip (%.3f, %.3f, "
        "%.3f) m, bucket pitch %.1f deg\n",
        r.pos_mm[0], r.pos_mm[1], r.pos_mm[2], r.swing_angle_deg, s.tip_pos_m.x(), s.tip_pos_m.y(),
        s.tip_pos_m.z(), autodig::core::RadToDeg(s.bucket_pitch_rad));
  if (m.faulted()) {
    std::printf("fault: %s\ncheck: FAILED\n", m.fault().c_str());
    return 1;
  }
  if (std::abs(rate - 20.0) > 3.0) std::printf("warning: row rate %.1f/s, expected 20/s\n", rate);

  // 2. Claim velocity mode with zeros.
  std::string why;
  if (!m.Activate(autodig::core::CommandMode::kVelocity, &why)) {
    std::printf("claim: velocity mode FAILED: %s\ncheck: FAILED\n", why.c_str());
    return 1;
  }
  const std::uint32_t seq = m.last_command_seq();
  const double latency_ms = (*m.AckTime(seq) - *m.SentTime(seq)) * 1e3;
  std::printf("claim: velocity mode acknowledged in %.1f ms (command_seq %u)\n", latency_ms, seq);

  // 3. Send nothing more: the controller's watchdog must drop to safe zero (~300 ms).
  const double ack_s = *m.AckTime(seq);
  while (m.lifecycle() == autodig::core::Lifecycle::kActive && !m.faulted() &&
         Stm32Machine::Now() - ack_s < 1.0)
    m.Cycle();
  if (m.faulted()) {
    std::printf("fault: %s\ncheck: FAILED\n", m.fault().c_str());
    return 1;
  }
  if (m.lifecycle() == autodig::core::Lifecycle::kActive) {
    std::printf("watchdog: still in velocity mode 1 s after the last command\ncheck: FAILED\n");
    return 1;
  }
  std::printf(
      "watchdog: safe zero %.0f ms after the claim's acknowledgment (command_timed_out %u)\n",
      (m.last_row_time_s() - ack_s) * 1e3, m.last_row()->command_timed_out);
  std::printf("check: OK\n");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return Usage("a command is required");
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::fputs(kUsage.c_str(), stdout);
    return 0;
  }
  try {
    const std::vector<std::string> rest(args.begin() + 1, args.end());
    if (args[0] == "check") return Check(rest);
    if (args[0] == "move") return autodig::deploy::tools::Move(rest);
    if (args[0] == "tasks") return autodig::deploy::tools::Tasks(rest);
    return Usage("unknown command '" + args[0] + "' (known: check, move, tasks)");
  } catch (const autodig::deploy::tools::UsageError& e) {
    return Usage(e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "autodig-deploy: %s\n", e.what());
    return 1;
  }
}
