// autodig sim: replays a command schedule on the simulated machine, headless, and writes the
// telemetry the STM32 would send (column names of STM32-LINK.md where a column applies).
// --replay drives the manual actions of one of the machine's own logs (a real sweep, STM32
// telemetry) from the log's first valid cylinder positions and compares the simulated
// manual-mode cylinder speeds with the logged ones.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_log.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/sim/sim_machine.h"
#include "cli.h"
#include "json.h"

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

// One recorded sample of a position trace (log or simulation): time [s], rate-frame positions.
struct TraceSample {
  double t = 0;
  core::AxisArray pos{};
};

// Linear interpolation of a time-ordered trace at t (clamped to its ends).
double TraceAt(const std::vector<TraceSample>& tr, std::size_t axis, double t) {
  if (t <= tr.front().t) return tr.front().pos[axis];
  if (t >= tr.back().t) return tr.back().pos[axis];
  const auto it = std::upper_bound(tr.begin(), tr.end(), t,
                                   [](double x, const TraceSample& s) { return x < s.t; });
  const TraceSample& b = *it;
  const TraceSample& a = *(it - 1);
  const double w = b.t > a.t ? (t - a.t) / (b.t - a.t) : 1.0;
  return a.pos[axis] + w * (b.pos[axis] - a.pos[axis]);
}

// Mean manual-mode speed per axis and command direction over windows of the log (MACHINE-FACTS
// "Manual-mode cylinder speeds"): inside every hold of one constant action with |a| >= min_action
// (rows with the axis's sensor up), after the first settle_s, consecutive windows of window_s;
// each window's speed is the position change over its duration, in the command direction. The
// simulated trace is read over the same windows. A window is left out where the logged or the
// simulated position comes within margin of the simulated machine's end stops (the sweeps ran
// past today's stroke limits, the model stops there).
struct SpeedCompare {
  int windows = 0;
  double log_sum = 0, sim_sum = 0;
};
using SpeedTable = std::array<std::array<SpeedCompare, 2>, core::kNumAxes>;

SpeedTable CompareSpeeds(const hydraulics::MachineLog& log, double t0,
                         const std::vector<TraceSample>& sim, const hydraulics::MachineParams& mp,
                         double min_action, double settle_s, double window_s) {
  SpeedTable table{};
  std::vector<TraceSample> trace;
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    const auto& stops = mp.hydraulics.axis[a];
    const double margin = a == core::kSwing ? 0.03 : 0.003;
    auto inside = [&](double x) {
      return x > stops.end_stop_min + margin && x < stops.end_stop_max - margin;
    };
    auto ok = [&](const hydraulics::MachineLogRow& r) {
      return (a == core::kSwing ? r.imu_ok : r.encoders_ok) && r.time_s >= t0;
    };
    trace.clear();
    for (const auto& r : log.rows)
      if (ok(r)) trace.push_back({r.time_s - t0, r.position});
    if (trace.size() < 2) continue;
    std::size_t i = 0;
    const auto& rows = log.rows;
    while (i < rows.size()) {
      if (!ok(rows[i]) || std::abs(rows[i].action[a]) < min_action) {
        ++i;
        continue;
      }
      std::size_t j = i + 1;
      while (j < rows.size() && ok(rows[j]) && rows[j].action[a] == rows[i].action[a]) ++j;
      const double action = rows[i].action[a];
      const double ts = rows[i].time_s - t0, te = rows[j - 1].time_s - t0;
      const double sign = hydraulics::kCommandToRate[a] * (action > 0 ? 1.0 : -1.0);
      for (double w0 = ts + settle_s; w0 + window_s <= te + 1e-9; w0 += window_s) {
        const double w1 = w0 + window_s;
        const double l0 = TraceAt(trace, a, w0), l1 = TraceAt(trace, a, w1);
        const double s0 = TraceAt(sim, a, w0), s1 = TraceAt(sim, a, w1);
        if (!inside(l0) || !inside(l1) || !inside(s0) || !inside(s1)) continue;
        SpeedCompare& c = table[a][action > 0 ? 0 : 1];
        c.windows++;
        c.log_sum += sign * (l1 - l0) / window_s;
        c.sim_sum += sign * (s1 - s0) / window_s;
      }
      i = j;
    }
  }
  return table;
}

const char* MotionName(std::size_t axis, bool positive_command) {
  if (axis == core::kSwing) return positive_command ? "yaw+" : "yaw-";
  return (hydraulics::kCommandToRate[axis] > 0) == positive_command ? "lengthening" : "shortening";
}

int Sim(const std::vector<std::string>& argv) {
  Args args("sim",
            "Replays a command schedule headless on the simulated machine and writes telemetry.\n"
            "Schedule CSV: time_s,mode,boom,stick,bucket,swing (mode manual|velocity; a row holds\n"
            "until the next). Telemetry CSV: STM32-LINK.md column names where they apply.\n"
            "--replay LOG.csv instead drives the manual actions of a machine log (a 19-column\n"
            "sweep of data/real-machine or STM32 telemetry) at their logged times, from the log's\n"
            "first valid cylinder positions, and prints the simulated vs the logged mean cylinder\n"
            "speed per axis and command direction at |action| >= --min-action (0.5-s windows).");
  args.Opt("commands", "", "schedule CSV (this or --replay)")
      .Opt("replay", "", "machine log whose manual actions to replay (this or --commands)")
      .Opt("min-action", "0.9", "--replay: compare speeds where |action| is at least this")
      .Opt("json", "", "--replay: write the speed comparison as JSON")
      .Opt("out", "telemetry.csv", "telemetry CSV")
      .Opt("machine", core::AssetPath("machines/training.yaml"), "machine parameters")
      .Opt("duration", "", "seconds to run (default: last schedule row + 1 s)")
      .Opt("initial", "0.135 0.14 0.11 0", "initial boom/stick/bucket strokes [m] and yaw [rad]",
           4);
  if (!args.Parse(argv)) return 0;
  const bool replay = !args.Get("replay").empty();
  if (replay == !args.Get("commands").empty())
    throw std::invalid_argument("give either --commands FILE.csv or --replay LOG.csv");
  std::vector<ScheduleRow> rows;
  core::AxisArray init{};
  hydraulics::MachineLog log;
  double t0 = 0.0;  // log time of the replay's start
  if (replay) {
    if (args.Has("initial"))
      throw std::invalid_argument("--replay starts from the log's positions; drop --initial");
    log = hydraulics::ReadMachineLog(args.Get("replay"));
    // The first row with the encoders up sets the start strokes and the replay's time zero.
    const auto first =
        std::find_if(log.rows.begin(), log.rows.end(), [](const auto& r) { return r.encoders_ok; });
    if (first == log.rows.end())
      throw std::runtime_error(args.Get("replay") + ": no row with the encoders up (rs485_ok)");
    t0 = first->time_s;
    for (int a = 0; a < 3; ++a) init[a] = first->position[a];
    const auto imu = std::find_if(first, log.rows.end(), [](const auto& r) { return r.imu_ok; });
    init[3] = imu == log.rows.end() ? 0.0 : imu->position[core::kSwing];
    for (auto it = first; it != log.rows.end(); ++it)
      rows.push_back({it->time_s - t0, core::CommandMode::kNormalized, it->action});
  } else {
    rows = ReadSchedule(args.Get("commands"));
    const auto init_text = args.GetAll("initial");
    for (int a = 0; a < 4; ++a) {
      const std::optional<double> x = ParseFinite(init_text.at(a));
      if (!x)
        throw std::invalid_argument("--initial: expected a finite number, got '" + init_text[a] +
                                    "'");
      init[a] = *x;
    }
  }
  const double min_action = args.GetDouble("min-action");
  if (!(min_action > 0.0 && min_action <= 1.0))
    throw std::invalid_argument("--min-action: expected a value in (0, 1]");
  const auto params = hydraulics::LoadMachineParams(args.Get("machine"));
  sim::InstallMujocoHandlers();
  sim::SimMachine m(sim::SimWorld::Default(), params);
  // Reset clamps the strokes to the machine's (the sweeps ran past today's limits).
  m.Reset({init[0], init[1], init[2]}, init[3]);
  const double duration = args.Has("duration") ? args.GetDouble("duration")
                          : replay             ? rows.back().t + m.control_period_s()
                                               : rows.back().t + 1.0;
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
  std::vector<TraceSample> trace;  // the simulated encoders / yaw, for --replay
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
    if (replay)
      trace.push_back({(c + 1) * m.control_period_s(),
                       {s.cyl_pos_m[0], s.cyl_pos_m[1], s.cyl_pos_m[2], s.swing_rad}});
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
  if (!replay) return 0;

  const SpeedTable table = CompareSpeeds(log, t0, trace, params, min_action, 0.5, 0.5);
  std::printf("replayed %s (%s, %zu rows) from strokes %.2f / %.2f / %.2f mm on %s\n",
              log.path.c_str(), log.format.c_str(), log.rows.size(), 1e3 * init[0], 1e3 * init[1],
              1e3 * init[2], args.Get("machine").c_str());
  std::printf("mean speed at |action| >= %.2f, 0.5-s windows after 0.5 s of each hold:\n",
              min_action);
  std::printf("axis    dir motion       windows  sim [mm/s]  log [mm/s]  error\n");
  Json j;
  j.Begin()
      .Str("log", log.path)
      .Str("machine", args.Get("machine"))
      .Num("min_action", min_action)
      .Num("window_s", 0.5)
      .Num("settle_s", 0.5)
      .BeginArray("speeds");
  for (std::size_t a = 0; a < core::kNumAxes; ++a)
    for (int d = 0; d < 2; ++d) {
      const SpeedCompare& c = table[a][d];
      if (c.windows == 0) continue;
      const auto axis = static_cast<core::Axis>(a);
      const double sim_v = hydraulics::ToLoopUnits(axis, c.sim_sum / c.windows);
      const double log_v = hydraulics::ToLoopUnits(axis, c.log_sum / c.windows);
      const double err = 100.0 * (sim_v - log_v) / log_v;
      std::printf("%-7s %-3s %-12s %7d  %10.2f  %10.2f  %+6.1f %%\n",
                  std::string(core::kAxisNames[a]).c_str(), d == 0 ? "+" : "-",
                  MotionName(a, d == 0), c.windows, sim_v, log_v, err);
      j.BeginObject()
          .Str("axis", std::string(core::kAxisNames[a]))
          .Str("command_direction", d == 0 ? "+" : "-")
          .Str("motion", MotionName(a, d == 0))
          .Int("windows", c.windows)
          .Num(a == core::kSwing ? "sim_degps" : "sim_mmps", sim_v)
          .Num(a == core::kSwing ? "log_degps" : "log_mmps", log_v)
          .Num("error_pct", err)
          .End();
    }
  j.EndArray().End();
  if (args.Has("json")) {
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return 0;
}

Register reg_sim("sim", "replay a command schedule headless, write STM32-style telemetry", Sim);

}  // namespace
}  // namespace autodig::apps
