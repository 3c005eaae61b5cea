// autodig sim: replays a command schedule on the simulated machine, headless, and writes the
// telemetry the STM32 would send (column names of STM32-LINK.md where a column applies).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/sim/sim_machine.h"
#include "cli.h"

namespace autodig::apps {
namespace {

// The whole field as a finite number, or nullopt.
std::optional<double> ParseFinite(const std::string& text) {
  try {
    std::size_t used = 0;
    const double x = std::stod(text, &used);
    if (used == text.size() && std::isfinite(x)) return x;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

struct ScheduleRow {
  double t = 0;
  core::CommandMode mode = core::CommandMode::kNormalized;
  core::AxisArray value{};
};

// Schedule CSV: header `time_s,mode,boom,stick,bucket,swing`; mode is `manual` (normalized
// actions in [-1, 1]) or `velocity` (m/s, m/s, m/s, rad/s). Each row holds from its time on.
std::vector<ScheduleRow> ReadSchedule(const std::string& path) {
  std::istringstream in(core::ReadFile(path));
  std::string line;
  int lineno = 0;
  std::vector<ScheduleRow> rows;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    if (lineno == 1 || line.rfind("time_s", 0) == 0) {
      if (line.rfind("time_s,mode,boom,stick,bucket,swing", 0) != 0)
        throw std::runtime_error(path + ":" + std::to_string(lineno) +
                                 ": expected header 'time_s,mode,boom,stick,bucket,swing'");
      continue;
    }
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) f.push_back(tok);
    if (f.size() != 6)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": expected 6 columns, got " +
                               std::to_string(f.size()));
    ScheduleRow r;
    static const char* kCols[6] = {"time_s", "mode", "boom", "stick", "bucket", "swing"};
    for (int c : {0, 2, 3, 4, 5}) {
      const std::optional<double> x = ParseFinite(f[c]);
      if (!x)
        throw std::runtime_error(path + ":" + std::to_string(lineno) + ": column " + kCols[c] +
                                 ": '" + f[c] + "' is not a finite number");
      (c == 0 ? r.t : r.value[c - 2]) = *x;
    }
    if (f[1] == "manual")
      r.mode = core::CommandMode::kNormalized;
    else if (f[1] == "velocity")
      r.mode = core::CommandMode::kVelocity;
    else
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": mode '" + f[1] +
                               "' is not 'manual' or 'velocity'");
    if (!rows.empty() && r.t < rows.back().t)
      throw std::runtime_error(path + ":" + std::to_string(lineno) + ": time goes backwards");
    rows.push_back(r);
  }
  if (rows.empty()) throw std::runtime_error(path + ": no schedule rows");
  return rows;
}

int Sim(const std::vector<std::string>& argv) {
  Args args("sim",
            "Replays a command schedule headless on the simulated machine and writes telemetry.\n"
            "Schedule CSV: time_s,mode,boom,stick,bucket,swing (mode manual|velocity; a row holds\n"
            "until the next). Telemetry CSV: STM32-LINK.md column names where they apply.");
  args.Opt("commands", "", "schedule CSV (required)")
      .Opt("out", "telemetry.csv", "telemetry CSV")
      .Opt("machine", core::AssetPath("machines/training.yaml"), "machine parameters")
      .Opt("duration", "", "seconds to run (default: last schedule row + 1 s)")
      .Opt("initial", "0.135 0.14 0.11 0", "initial boom/stick/bucket strokes [m] and yaw [rad]",
           4);
  if (!args.Parse(argv)) return 0;
  if (args.Get("commands").empty()) throw std::invalid_argument("--commands FILE.csv is required");
  const auto rows = ReadSchedule(args.Get("commands"));
  sim::InstallMujocoHandlers();
  sim::SimMachine m(sim::SimWorld::Default(), hydraulics::LoadMachineParams(args.Get("machine")));
  core::AxisArray init{};
  const auto init_text = args.GetAll("initial");
  for (int a = 0; a < 4; ++a) {
    const std::optional<double> x = ParseFinite(init_text.at(a));
    if (!x)
      throw std::invalid_argument("--initial: expected a finite number, got '" + init_text[a] +
                                  "'");
    init[a] = *x;
  }
  m.Reset({init[0], init[1], init[2]}, init[3]);
  const double duration = args.Has("duration") ? args.GetDouble("duration") : rows.back().t + 1.0;
  std::ostringstream out;
  out << "schema_version,control_seq,control_stamp_ms,command_rx_seq,command_action_boom,"
         "command_action_stick,command_action_bucket,command_action_swing,boom_pos_mm,stick_pos_mm,"
         "bucket_pos_mm,boom_vel_mmps,stick_vel_mmps,bucket_vel_mmps,boom_angle_deg,arm_angle_deg,"
         "bucket_angle_deg,swing_angle_deg,swing_vel_degps,pid_out_boom,pid_out_stick,"
         "pid_out_bucket,pid_out_swing,control_mode,command_timed_out,tip_x_m,tip_y_m,tip_z_m,"
         "bucket_pitch_deg\n";
  std::size_t next = 0;
  core::CommandMode active = rows[0].mode;
  m.Activate(active);
  const int cycles = int(std::ceil(duration / m.control_period_s()));
  core::MachineState s;
  for (int c = 0; c < cycles; ++c) {
    const double t = c * m.control_period_s();
    while (next + 1 < rows.size() && rows[next + 1].t <= t) ++next;
    const ScheduleRow& r = rows[next];
    if (r.t <= t) {
      if (r.mode != active) {  // a mode change is a handoff: zero of the old, claim of the new
        m.Write(core::Command::Zero(active));
        m.Cycle();
        active = r.mode;
        m.Activate(active);
      }
      m.Write(core::Command{r.mode, r.value, 0});
    }
    m.Cycle();
    m.Read(&s);
    const auto& ctl = m.controller();
    char line[1024];
    std::snprintf(
        line, sizeof line,
        "stm32_control_telemetry.v2,%d,%lld,%u,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,%.3f,"
        "%.3f,%.3f,%.3f,%.3f,%.3f,%.4f,%.4f,%.4f,%.4f,%d,%d,%.4f,%.4f,%.4f,%.3f\n",
        c, (long long)std::llround(s.stamp_s * 1000), s.command_rx_seq, ctl.command[0],
        ctl.command[1], ctl.command[2], ctl.command[3], 1e3 * s.cyl_pos_m[0], 1e3 * s.cyl_pos_m[1],
        1e3 * s.cyl_pos_m[2], 1e3 * s.cyl_vel_mps[0], 1e3 * s.cyl_vel_mps[1],
        1e3 * s.cyl_vel_mps[2], core::RadToDeg(s.joint_rad[0]),
        core::RadToDeg(m.linkage().StickReportedAngle(s.cyl_pos_m[1])),
        core::RadToDeg(s.joint_rad[2]), core::RadToDeg(s.swing_rad),
        core::RadToDeg(s.swing_rate_radps), ctl.pid_out[0], ctl.pid_out[1], ctl.pid_out[2],
        ctl.pid_out[3], int(ctl.mode), int(s.command_timed_out), s.tip_pos_m.x(), s.tip_pos_m.y(),
        s.tip_pos_m.z(), core::RadToDeg(s.bucket_pitch_rad));
    out << line;
  }
  core::WriteFileAtomic(args.Get("out"), out.str());
  std::printf("replayed %zu schedule rows over %.2f s (%d control periods) -> %s\n", rows.size(),
              cycles * m.control_period_s(), cycles, args.Get("out").c_str());
  std::printf(
      "final strokes [mm]: boom %.2f stick %.2f bucket %.2f, yaw %.2f deg, tip (%.3f, %.3f, %.3f) "
      "m\n",
      1e3 * s.cyl_pos_m[0], 1e3 * s.cyl_pos_m[1], 1e3 * s.cyl_pos_m[2], core::RadToDeg(s.swing_rad),
      s.tip_pos_m.x(), s.tip_pos_m.y(), s.tip_pos_m.z());
  return 0;
}

Register reg_sim("sim", "replay a command schedule headless, write STM32-style telemetry", Sim);

}  // namespace
}  // namespace autodig::apps
