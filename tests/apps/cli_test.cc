// End-to-end tests of the `autodig` binary (apps/): help and errors of every subcommand,
// `sim` replaying a schedule (speed limits, dead zones, STM32-LINK telemetry columns),
// `identify` recovering a hidden machine, `plan --json`, and a corrupted policy file.
// The binary runs as a separate process in a temporary folder, as a user would run it.
#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "autodig/core/axes.h"
#include "autodig/core/files.h"
#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/machine_params.h"
#include "cli_harness.h"

namespace autodig::apps::testing {
namespace {

// Subcommand names listed by `autodig --help` ("  name   summary"; names may have a space).
std::vector<std::string> ListedSubcommands(const std::string& help) {
  std::vector<std::string> names;
  std::istringstream in(help);
  bool in_list = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("commands:", 0) == 0) {
      in_list = true;
      continue;
    }
    if (!in_list || line.rfind("  ", 0) != 0) continue;
    std::string rest = line.substr(2);
    const std::size_t gap = rest.find("  ");
    names.push_back(rest.substr(0, gap));
  }
  return names;
}

TEST(CliTest, HelpListsTheSubcommandsAndEachHelpExitsZero) {
  TempDir dir;
  const RunResult r = RunCli("--help", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const std::vector<std::string> names = ListedSubcommands(r.out);
  const std::set<std::string> listed(names.begin(), names.end());
  for (const char* expected :
       {"sim", "identify", "plan", "train tracker", "eval tracker", "eval motion", "bench sim"})
    EXPECT_TRUE(listed.count(expected)) << "'" << expected << "' missing from:\n" << r.out;
  for (const std::string& name : names) {
    const RunResult h = RunCli(name + " --help", dir);
    EXPECT_EQ(h.rc, 0) << name << ":\n" << h.all();
    EXPECT_NE(h.out.find("usage: autodig " + name), std::string::npos) << name << ":\n" << h.out;
  }
  // No arguments: the same list, but a usage error.
  const RunResult none = RunCli("", dir);
  EXPECT_NE(none.rc, 0);
  EXPECT_NE(none.out.find("commands:"), std::string::npos);
}

TEST(CliTest, UnknownOptionsAndCommandsAreClearErrors) {
  TempDir dir;
  RunResult r = RunCli("sim --bogus 3", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("unknown option --bogus"), std::string::npos) << r.all();
  r = RunCli("plan --target 1.1 0.25 -0.7 --frobnicate", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("unknown option --frobnicate"), std::string::npos) << r.all();
  r = RunCli("frobnicate", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("unknown command 'frobnicate'"), std::string::npos) << r.all();
  // A missing value.
  r = RunCli("plan --target 1.1 0.25", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("--target needs 3 value"), std::string::npos) << r.all();
}

// ---------------------------------------------------------------------------------------------
// autodig sim

// Hold lengths of the schedule [s]: the speed is measured over the last kWindow of each full
// hold, after the response lag (swing: 0.25 s) has settled to ~1 %.
constexpr double kHold = 1.5, kWindow = 0.6, kPause = 0.5, kDeadHold = 1.0, kSettle = 3.0;

struct Segment {
  int axis;
  double action;
  double t0, t1;  // [s]
};

// Full manual actions on each axis, both ways, then inside-dead-zone actions (|a| = 0.12 <
// the STM32's manual dead zone 0.15) on each axis, both ways.
std::string MakeSchedule(std::vector<Segment>* full, std::vector<Segment>* dead) {
  std::string csv = "time_s,mode,boom,stick,bucket,swing\n";
  double t = 0;
  auto row = [&](double time, int axis, double a) {
    char buf[128];
    double v[4] = {0, 0, 0, 0};
    if (axis >= 0) v[axis] = a;
    std::snprintf(buf, sizeof buf, "%.3f,manual,%.3f,%.3f,%.3f,%.3f\n", time, v[0], v[1], v[2],
                  v[3]);
    csv += buf;
  };
  row(0.0, -1, 0.0);
  t = 0.5;
  for (int a = 0; a < 4; ++a)
    for (double sign : {1.0, -1.0}) {
      row(t, a, sign);
      full->push_back({a, sign, t, t + kHold});
      t += kHold;
      row(t, -1, 0.0);
      t += kPause;
    }
  // The swing's lag (0.25 s) lets it coast: settle until its remaining motion is far below the
  // IMU's printed resolution before the dead-zone phase (20 deg/s * 0.25 s * e^-12 ~ 3e-5 deg).
  t += kSettle;
  for (int a = 0; a < 4; ++a)
    for (double sign : {1.0, -1.0}) {
      row(t, a, 0.12 * sign);
      dead->push_back({a, 0.12 * sign, t, t + kDeadHold});
      t += kDeadHold;
      row(t, -1, 0.0);
      t += kPause;
    }
  return csv;
}

// Column of an axis's position in the telemetry: mm for cylinders, deg for the swing.
const char* PosColumn(int axis) {
  static const char* cols[4] = {"boom_pos_mm", "stick_pos_mm", "bucket_pos_mm", "swing_angle_deg"};
  return cols[axis];
}

// Least-squares slope of a column over rows with t in [t0, t1] (t from control_stamp_ms).
double Slope(const Csv& csv, const std::string& col, double t0, double t1) {
  double n = 0, st = 0, sy = 0, stt = 0, sty = 0;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    const double t = 1e-3 * csv.Num(i, "control_stamp_ms");
    if (t < t0 || t > t1) continue;
    const double y = csv.Num(i, col);
    n += 1, st += t, sy += y, stt += t * t, sty += t * y;
  }
  if (n < 3) throw std::runtime_error("too few telemetry rows in the window");
  return (n * sty - st * sy) / (n * stt - st * st);
}

// Value of a column at the last row with t <= time.
double At(const Csv& csv, const std::string& col, double time) {
  double v = NAN;
  for (std::size_t i = 0; i < csv.rows.size(); ++i) {
    if (1e-3 * csv.Num(i, "control_stamp_ms") > time + 1e-9) break;
    v = csv.Num(i, col);
  }
  return v;
}

TEST(CliSimTest, ScheduleMovesEachAxisAtItsLimitAndNothingInsideTheDeadZone) {
  TempDir dir;
  std::vector<Segment> full, dead;
  WriteText(dir / "schedule.csv", MakeSchedule(&full, &dead));
  // Start strokes chosen so that every 1.5 s full-speed hold stays clear of the end stops.
  const RunResult r =
      RunCli("sim --commands schedule.csv --out telemetry.csv --initial 0.12 0.12 0.13 0", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const Csv csv = ParseCsv(Slurp(dir / "telemetry.csv"));
  ASSERT_GT(csv.rows.size(), 100u);
  // STM32-LINK.md's telemetry column names, wherever a column applies.
  for (const char* col : {"schema_version",        "control_seq",          "control_stamp_ms",
                          "command_rx_seq",        "command_action_boom",  "command_action_stick",
                          "command_action_bucket", "command_action_swing", "boom_pos_mm",
                          "stick_pos_mm",          "bucket_pos_mm",        "boom_vel_mmps",
                          "stick_vel_mmps",        "bucket_vel_mmps",      "boom_angle_deg",
                          "arm_angle_deg",         "bucket_angle_deg",     "swing_angle_deg",
                          "swing_vel_degps",       "pid_out_boom",         "pid_out_stick",
                          "pid_out_bucket",        "pid_out_swing",        "control_mode",
                          "command_timed_out"})
    EXPECT_GE(csv.Col(col), 0) << "telemetry lacks column " << col;
  for (const auto& row : csv.rows) {
    ASSERT_EQ(row.size(), csv.header.size());
    ASSERT_EQ(row[0], "stm32_control_telemetry.v2");
  }
  const auto params =
      hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml")).hydraulics;
  for (const Segment& s : full) {
    const auto& dir_params =
        s.action > 0 ? params.axis[s.axis].positive : params.axis[s.axis].negative;
    // Configured limit in telemetry units: mm/s for cylinders (encoder sign), deg/s for swing.
    const double unit = s.axis == core::kSwing ? core::RadToDeg(1.0) : 1e3;
    const double expected =
        s.action * hydraulics::kCommandToRate[s.axis] * dir_params.valve_speed() * unit;
    const double measured = Slope(csv, PosColumn(s.axis), s.t1 - kWindow, s.t1);
    std::printf("%-6s action %+.0f: %8.3f %s (configured %8.3f)\n",
                std::string(core::kAxisNames[s.axis]).c_str(), s.action, measured,
                s.axis == core::kSwing ? "deg/s" : "mm/s", expected);
    // The simulator's own test holds it to 3 % of the limit (SimMachineTest).
    EXPECT_NEAR(measured, expected, 0.03 * std::abs(expected))
        << core::kAxisNames[s.axis] << " action " << s.action;
  }
  for (const Segment& s : dead) {
    for (int a = 0; a < 4; ++a) {
      const double before = At(csv, PosColumn(a), s.t0), after = At(csv, PosColumn(a), s.t1);
      // One encoder pulse is 0.0125 mm; the swing IMU is printed to 0.001 deg.
      const double tol = a == core::kSwing ? 0.0015 : 0.026;
      EXPECT_NEAR(after, before, tol)
          << core::kAxisNames[a] << " moved while " << core::kAxisNames[s.axis] << " held "
          << s.action << " inside the dead zone";
    }
  }
}

TEST(CliSimTest, MalformedScheduleNamesFileAndLine) {
  TempDir dir;
  WriteText(dir / "bad.csv",
            "time_s,mode,boom,stick,bucket,swing\n0.0,manual,0,0,0,0\n0.5,manual,1.0,abc,0,0\n");
  RunResult r = RunCli("sim --commands bad.csv --out t.csv", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("bad.csv:3:"), std::string::npos) << r.all();
  EXPECT_NE(r.err.find("stick"), std::string::npos) << r.all();
  // Not finite, or trailing junk: rejected, not replayed (a NaN would drop to safe zero).
  WriteText(dir / "nan.csv", "time_s,mode,boom,stick,bucket,swing\n0.0,manual,nan,0,0,0\n");
  r = RunCli("sim --commands nan.csv --out t.csv", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("nan.csv:2:"), std::string::npos) << r.all();
  WriteText(dir / "junk.csv", "time_s,mode,boom,stick,bucket,swing\n0.0,manual,0,0,0.5x,0\n");
  r = RunCli("sim --commands junk.csv --out t.csv", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("junk.csv:2:"), std::string::npos) << r.all();
  WriteText(dir / "ok.csv", "time_s,mode,boom,stick,bucket,swing\n0.0,manual,0,0,0,0\n");
  r = RunCli("sim --commands ok.csv --out t.csv --initial 0.1 x 0.1 0", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("--initial: expected a finite number, got 'x'"), std::string::npos)
      << r.all();
  WriteText(dir / "short.csv", "time_s,mode,boom,stick,bucket,swing\n0.0,manual,0,0,0\n");
  r = RunCli("sim --commands short.csv --out t.csv", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("short.csv:2:"), std::string::npos) << r.all();
  EXPECT_NE(r.err.find("6 columns"), std::string::npos) << r.all();
  WriteText(dir / "mode.csv", "time_s,mode,boom,stick,bucket,swing\n0.0,turbo,0,0,0,0\n");
  r = RunCli("sim --commands mode.csv --out t.csv", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("mode.csv:2:"), std::string::npos) << r.all();
  EXPECT_FALSE(fs::exists(dir / "t.csv"));
  r = RunCli("sim --commands missing.csv --out t.csv", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("missing.csv"), std::string::npos) << r.all();
}

// ---------------------------------------------------------------------------------------------
// autodig identify

TEST(CliIdentifyTest, GeneratedLogOfTheRealMachineIsRecoveredWithinFivePercent) {
  TempDir dir;
  const std::string real = core::AssetPath("machines/real.yaml");
  RunResult r = RunCli("identify --generate log.csv --machine '" + real + "'", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  r = RunCli("identify --log log.csv --out m.yaml", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const auto truth = hydraulics::LoadMachineParams(real);
  const auto fitted = hydraulics::LoadMachineParams(dir / "m.yaml");
  const auto base = hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"));
  for (int a = 0; a < 4; ++a) {
    for (int d = 0; d < 2; ++d) {
      const auto& t =
          d == 0 ? truth.hydraulics.axis[a].positive : truth.hydraulics.axis[a].negative;
      const auto& f =
          d == 0 ? fitted.hydraulics.axis[a].positive : fitted.hydraulics.axis[a].negative;
      const auto& b = d == 0 ? base.hydraulics.axis[a].positive : base.hydraulics.axis[a].negative;
      const std::string name(core::kAxisNames[a]);
      std::printf("%-6s %s: dead zone %.4f (true %.4f, base %.4f), speed %.5f (true %.5f)\n",
                  name.c_str(), d == 0 ? "+" : "-", f.dead_zone, t.dead_zone, b.dead_zone,
                  f.valve_speed(), t.valve_speed());
      EXPECT_NEAR(f.dead_zone, t.dead_zone, 0.05 * t.dead_zone) << name << " dir " << d;
      EXPECT_NEAR(f.valve_speed(), t.valve_speed(), 0.05 * t.valve_speed()) << name << " dir " << d;
    }
  }
  // The fit moved away from the base machine where the two differ by more than the tolerance
  // (the output is the fit, not a copy of --base).
  bool moved = false;
  for (int a = 0; a < 4; ++a)
    moved |= std::abs(fitted.hydraulics.axis[a].negative.dead_zone -
                      base.hydraulics.axis[a].negative.dead_zone) > 0.01;
  EXPECT_TRUE(moved);
  // A malformed log names the file and the line.
  WriteText(dir / "bad_log.csv",
            "time_s,axis,action,position\n0.0,boom,0.0,0.1\n0.05,elbow,0.5,0.1\n");
  r = RunCli("identify --log bad_log.csv --out m2.yaml", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.err.find("bad_log.csv:3"), std::string::npos) << r.all();
}

// ---------------------------------------------------------------------------------------------
// autodig plan

std::array<double, 3> Xyz(const JsonValue& v) {
  EXPECT_EQ(v.type, JsonValue::kArray);
  EXPECT_EQ(v.arr.size(), 3u);
  if (v.arr.size() != 3) return {NAN, NAN, NAN};
  return {v[0].num, v[1].num, v[2].num};
}

TEST(CliPlanTest, JsonHasTheRawAndTheExecutedTargetAndThreeWaypoints) {
  TempDir dir;
  const RunResult r = RunCli("plan --target 1.1 0.25 -0.7 --json", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  JsonValue j;
  ASSERT_NO_THROW(j = ParseJson(r.out)) << r.out;
  ASSERT_TRUE(j["ok"].b);
  const auto raw = Xyz(j["raw_target"]), exec = Xyz(j["executed_target"]);
  EXPECT_NEAR(raw[0], 1.1, 1e-9);
  EXPECT_NEAR(raw[1], 0.25, 1e-9);
  EXPECT_NEAR(raw[2], -0.7, 1e-9);
  // Physical mode: X/Y kept, +0.6 m in Z (-0.1), then the execution filter Z <= -0.2 m.
  EXPECT_NEAR(exec[0], 1.1, 1e-6);
  EXPECT_NEAR(exec[1], 0.25, 1e-6);
  EXPECT_NEAR(exec[2], -0.2, 1e-6);
  bool max_z = false;
  for (const auto& f : j["filters_applied"].arr) max_z |= f.str == "max_z";
  EXPECT_TRUE(max_z) << r.out;
  EXPECT_EQ(j["mode"].str, "approach");
  EXPECT_NEAR(j["target_pitch_deg"].num, 70.0, 1e-6);
  const auto& w = j["waypoints"].arr;
  ASSERT_EQ(w.size(), 3u);
  const auto last = Xyz(w[2]["xyz"]);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(last[k], exec[k], 1e-6);
  for (const auto& p : w) EXPECT_TRUE(p["reachable"].b) << r.out;

  // Offline mode: 0.2723 m radially outward, 0.5957 m up; the radius about the swing axis grows.
  const RunResult off = RunCli("plan --target 1.1 0.25 -0.7 --mode offline --json", dir);
  ASSERT_EQ(off.rc, 0) << off.all();
  const JsonValue jo = ParseJson(off.out);
  const auto og = Xyz(jo["offset_goal"]);
  const double ax = -0.06;  // swing axis X (MACHINE-FACTS)
  EXPECT_NEAR(std::hypot(og[0] - ax, og[1]) - std::hypot(1.1 - ax, 0.25), 0.2723, 1e-5);
  EXPECT_NEAR(og[2], -0.7 + 0.5957, 1e-6);

  // A start pose from joints: the first waypoint is its tip, whatever the default start was.
  const RunResult js = RunCli("plan --target 1.1 0.25 -0.7 --joints 0.55 1.75 3.1 0.3 --json", dir);
  ASSERT_EQ(js.rc, 0) << js.all();
  const auto first = Xyz(ParseJson(js.out)["waypoints"][0]["xyz"]);
  const auto first_default = Xyz(w[0]["xyz"]);
  EXPECT_GT(std::hypot(first[0] - first_default[0], first[1] - first_default[1]), 0.05);
  EXPECT_GT(first[1], 0.0);  // yaw +0.3 rad: to the left
}

TEST(CliPlanTest, TransportAndHumanOutput) {
  TempDir dir;
  RunResult r = RunCli("plan --transport --start 1.0 0.3 -0.3 --json", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue j = ParseJson(r.out);
  EXPECT_EQ(j["mode"].str, "transport");
  EXPECT_NEAR(j["target_pitch_deg"].num, 180.0, 1e-6);
  const auto& w = j["waypoints"].arr;
  ASSERT_EQ(w.size(), 3u);
  const auto start = Xyz(w[0]["xyz"]), mid = Xyz(w[1]["xyz"]), goal = Xyz(w[2]["xyz"]);
  EXPECT_NEAR(start[0], 1.0, 1e-6);
  EXPECT_NEAR(start[2], -0.3, 1e-6);
  // The unloading location (-0.2, -0.9, 0.1), within reach: not clipped.
  EXPECT_LE(std::hypot(goal[0] + 0.2, goal[1] + 0.9, goal[2] - 0.1), 1e-6);
  EXPECT_GE(mid[2], goal[2] - 1e-9);  // transport raises the midpoint to the goal's height

  r = RunCli("plan --target 1.1 0.25 -0.7", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("executed target"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("max_z"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("midpoint"), std::string::npos) << r.out;
}

TEST(CliPlanTest, BadInputIsAClearError) {
  TempDir dir;
  struct Case {
    const char* args;
    const char* message;
  } cases[] = {
      {"plan", "--target X Y Z is required"},
      {"plan --target 1.1 abc -0.7", "--target: expected a finite number, got 'abc'"},
      {"plan --target 1.1 0.25 nan", "--target: expected a finite number, got 'nan'"},
      {"plan --target 1.1 0.25 -0.7 --mode sideways", "--mode: expected 'offline' or 'physical'"},
      {"plan --target 1.1 0.25 -0.7 --joints 9 9 9 9", "--joints outside the joint ranges"},
      {"plan --target 1.1 0.25 -0.7 --start 1 0 0 --joints 0.5 1.7 3 0", "not both"},
      {"plan --target 1.1 0.25 -0.7 --start 5 5 5", "--start is not reachable"},
      {"plan --target 1.1 0.25 -0.7 extra", "unexpected argument 'extra'"},
  };
  for (const Case& c : cases) {
    const RunResult r = RunCli(c.args, dir);
    EXPECT_EQ(r.rc, 1) << c.args << "\n" << r.all();
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.args << "\n" << r.all();
  }
  // An unreachable goal is a result (rejected, with the reason), exit 3.
  const RunResult far = RunCli("plan --target 1.75 1.35 -0.7 --json", dir);
  EXPECT_EQ(far.rc, 3) << far.all();
  const JsonValue j = ParseJson(far.out);
  EXPECT_FALSE(j["ok"].b);
  EXPECT_FALSE(j["reason"].str.empty());
}

// ---------------------------------------------------------------------------------------------
// A corrupted policy file

TEST(CliPolicyTest, CorruptedPolicyFileIsAClearErrorNamingTheFile) {
  TempDir dir;
  static const char kGarbage[] = "not a policy checkpoint\0\x01\x02";
  WriteText(dir / "garbage_policy.bin", std::string(kGarbage, sizeof kGarbage - 1));
  for (const char* cmd : {"eval tracker --episodes 1 --policy garbage_policy.bin",
                          "eval motion --policy garbage_policy.bin"}) {
    const RunResult r = RunCli(cmd, dir);
    EXPECT_EQ(r.rc, 1) << cmd << "\n" << r.all();
    EXPECT_NE(r.err.find("garbage_policy.bin"), std::string::npos) << cmd << "\n" << r.all();
  }
  const RunResult missing = RunCli("eval tracker --episodes 1 --policy nowhere.bin", dir);
  EXPECT_EQ(missing.rc, 1) << missing.all();
  EXPECT_NE(missing.err.find("nowhere.bin"), std::string::npos) << missing.all();
}

}  // namespace
}  // namespace autodig::apps::testing

namespace autodig::apps::testing {
namespace {

// `soil demo` end to end: both digs weighed on the scale, mass exact, the trace shows the
// bucket filling in the dig and emptying in the dump, and the height PNGs are written. On a
// 0.38-m pile, where Fixed Dig's entry reaches the soil (on the nominal 0.30-m pile it passes
// ~10 cm above it on the real machine's maps; see tests/mission/dig_cycle_sim_test.cc):
// measured 4.45 kg (reference) and 3.20 kg (Fixed Dig).
TEST(CliSoilTest, DemoWeighsBothDigsAndTracesTheBucket) {
  TempDir dir;
  const RunResult r = RunCli("soil demo --level-height 0.38 --json " + (dir / "demo.json") +
                                 " --trace " + (dir / "trace.csv") + " --png " + (dir / "png"),
                             dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue j = ParseJson(Slurp(dir / "demo.json"));
  const double cap = j["heaped_capacity_kg"].num;
  EXPECT_NEAR(cap, 7.5, 0.5);  // calibrated: a full heaped scoop of the scaled machine
  for (const char* m : {"reference_dig", "fixed_dig"}) {
    const double kg = j[std::string(m) + "_kg"].num;
    EXPECT_GT(kg, 3.0) << m;
    EXPECT_LE(kg, cap) << m;
    // The scale shows the truck's soil rounded to its 0.05-kg division.
    EXPECT_NEAR(kg, j[m]["truck_kg"].num, 0.025 + 1e-9) << m;
    EXPECT_NEAR(std::fmod(kg + 1e-9, 0.05), 0.0, 1e-6) << m;
    EXPECT_EQ(j[m]["mass_balance_error"].num, 0.0) << m;
    // Fixed Dump opens the bucket to ~52-55 deg pitch, where the 135-deg bucket has just emptied:
    // a gram may stay (measured 0.7 g).
    EXPECT_LT(j[m]["fill_after_dump_kg"].num, 0.01) << m;
  }
  EXPECT_EQ(j["mass_balance_error"].num, 0.0);
  EXPECT_EQ(j["mujoco_warnings"].num, 0.0);
  EXPECT_EQ(j["fixed_dig"]["stages"].arr.size(), 3u);
  // Both digs cut into the pile; the Fixed Dig's entry height is reported against the surface.
  for (const char* m : {"reference_dig", "fixed_dig"})
    EXPECT_GT(j[m]["max_tooth_depth_m"].num, 0.03) << m;
  ASSERT_EQ(j["fixed_dig"]["entry_tip_above_surface_m"].type, JsonValue::kNumber);
  EXPECT_NEAR(j["fixed_dig"]["entry_tip_above_surface_m"].num, 0.024, 0.01);
  EXPECT_EQ(j["reference_dig"]["entry_tip_above_surface_m"].type, JsonValue::kNull);

  const Csv t = ParseCsv(Slurp(dir / "trace.csv"));
  ASSERT_GT(t.rows.size(), 100u);
  const int method = t.Col("method"), phase = t.Col("phase");
  ASSERT_GE(method, 0);
  ASSERT_GE(phase, 0);
  for (const char* m : {"reference_dig", "fixed_dig"}) {
    double max_fill_dig = 0, max_force = 0, last_fill_dump = -1;
    for (std::size_t i = 0; i < t.rows.size(); ++i) {
      if (t.rows[i][method] != m) continue;
      const std::string& ph = t.rows[i][phase];
      if (ph == "dig") max_fill_dig = std::max(max_fill_dig, t.Num(i, "fill_kg"));
      if (ph == "dig") max_force = std::max(max_force, t.Num(i, "cut_force_n"));
      if (ph == "dump") last_fill_dump = t.Num(i, "fill_kg");
    }
    EXPECT_GT(max_fill_dig, 3.0) << m;            // filled while digging
    EXPECT_GT(max_force, 5.0) << m;               // against the soil's resistance
    EXPECT_LT(last_fill_dump, 0.01) << m;         // and emptied into the truck
  }
  for (const char* m : {"reference_dig", "fixed_dig"})
    EXPECT_GT(fs::file_size(dir / (std::string("png/soil_") + m + ".png")), 1000u) << m;
}

// On a 0.38-m pile: measured 4.30-4.75 kg (reference) and 2.35-3.55 kg (Fixed Dig) per scoop.
TEST(CliSoilTest, BlockWeighsFiveScoopsPerMethodOnOnePile) {
  TempDir dir;
  const RunResult r =
      RunCli("soil demo --block --level-height 0.38 --json " + (dir / "block.json"), dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("five-scoop block"), std::string::npos) << r.out;
  const JsonValue j = ParseJson(Slurp(dir / "block.json"));
  for (const char* m : {"reference_dig", "fixed_dig"}) {
    const JsonValue& s = j[std::string(m) + "_block_kg"];
    ASSERT_EQ(s.arr.size(), 5u) << m;
    double sum = 0;
    for (const JsonValue& v : s.arr) {
      EXPECT_GT(v.num, 1.0) << m;
      sum += v.num;
    }
    EXPECT_NEAR(sum, j[std::string(m) + "_total_kg"].num, 1e-9) << m;
  }
  EXPECT_EQ(j["mass_balance_error"].num, 0.0);
}

TEST(CliSoilTest, BadSoilFileNamesTheFieldAndWritesNothing) {
  TempDir dir;
  WriteText(dir / "bad.yaml", "material:\n  density: -3\n");
  const RunResult r =
      RunCli("soil demo --soil " + (dir / "bad.yaml") + " --json " + (dir / "out.json"), dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("density"), std::string::npos) << r.all();
  EXPECT_FALSE(fs::exists(dir / "out.json"));
}

}  // namespace
}  // namespace autodig::apps::testing

namespace autodig::apps::testing {
namespace {

// `mission run` end to end with the scripted motions: every stage of the cycle on the simulated
// pile, each scoop selected from LiDAR maps and weighed; every phase change a handoff.
TEST(CliMissionTest, ScriptedRunCompletesItsScoopsAndWeighsThem) {
  TempDir dir;
  const RunResult r = RunCli(
      "mission run --scoops 2 --json " + (dir / "m.json") + " --png " + (dir / "m.png"), dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue j = ParseJson(Slurp(dir / "m.json"));
  EXPECT_TRUE(j["ok"].b);
  EXPECT_EQ(j["scoops_completed"].num, 2.0);
  EXPECT_EQ(j["mass_balance_error"].num, 0.0);
  ASSERT_EQ(j["scoop"].arr.size(), 2u);
  double sum = 0;
  for (const JsonValue& s : j["scoop"].arr) {
    EXPECT_TRUE(s["ok"].b) << s["error"].str;
    EXPECT_GT(s["payload_kg"].num, 3.0);
    EXPECT_GT(s["maps"].num, 0.0);
    sum += s["payload_kg"].num;
    // approach, dig, transport (carry), dump, release: each a confirmed handoff.
    ASSERT_EQ(s["handoffs"].arr.size(), 5u);
    for (const JsonValue& h : s["handoffs"].arr) EXPECT_TRUE(h["ok"].b);
  }
  EXPECT_NEAR(sum, j["total_kg"].num, 1e-9);
  EXPECT_GT(fs::file_size(dir / "m.png"), 1000u);
}

// `mission soak`, three scoops with the scripted motions: every check (stages, MuJoCo warnings,
// soil mass, handoffs, memory) reported and passed.
TEST(CliMissionTest, SoakRunsItsScoopsAndReportsItsChecks) {
  TempDir dir;
  const RunResult r = RunCli("mission soak --scoops 3 --json " + (dir / "soak.json"), dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("soak: ok"), std::string::npos) << r.all();
  const JsonValue j = ParseJson(Slurp(dir / "soak.json"));
  EXPECT_TRUE(j["ok"].b);
  EXPECT_EQ(j["scoops"].num, 3.0);
  EXPECT_EQ(j["mujoco_warnings"].num, 0.0);
  EXPECT_EQ(j["mass_error_quanta"].num, 0.0);
  EXPECT_EQ(j["handoffs"].num, 15.0);  // five per scoop, all confirmed
  EXPECT_EQ(j["handoffs_unconfirmed"].num, 0.0);
  EXPECT_GT(j["rss_end_mib"].num, 10.0);
  ASSERT_EQ(j["scoop"].arr.size(), 3u);
  for (const JsonValue& s : j["scoop"].arr) EXPECT_GT(s["payload_kg"].num, 3.0);
  EXPECT_NE(RunCli("mission soak --scoops 0", dir).rc, 0);
}

TEST(CliMissionTest, BadOptionsAreClearErrors) {
  TempDir dir;
  RunResult r = RunCli("mission run --dig shovel", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--dig"), std::string::npos) << r.all();
  r = RunCli("mission run --policy " + (dir / "missing.bin"), dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("missing.bin"), std::string::npos) << r.all();
}

}  // namespace
}  // namespace autodig::apps::testing

namespace autodig::apps::testing {
namespace {

// `eval payload` with one pair: two five-scoop blocks on the catalog targets, the paper's table.
TEST(CliPayloadTest, OnePairWeighsTwoBlocksOfFiveCycles) {
  TempDir dir;
  const RunResult r = RunCli("eval payload --pairs 1 --json " + (dir / "p.json"), dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("mean per cycle"), std::string::npos) << r.out;
  const JsonValue j = ParseJson(Slurp(dir / "p.json"));
  EXPECT_EQ(j["cycles_a"].num, 5.0);
  EXPECT_EQ(j["cycles_b"].num, 5.0);
  EXPECT_EQ(j["incomplete_cycles"].num, 0.0);
  // On the nominal 0.30-m pile Fixed Dig's teeth pass above the surface on the real machine's
  // maps (measured about 5.7 vs 0.01 kg per cycle; tests/mission/dig_cycle_sim_test.cc).
  EXPECT_GT(j["mean_cycle_a_kg"].num, 4.0);
  // Fixed Dig's entry is ~10 cm above the nominal surface: crumbs at most (measured 0.01 kg).
  EXPECT_LT(j["mean_cycle_b_kg"].num, 0.1);
  EXPECT_NEAR(j["differences_kg"][0].num, j["total_a_kg"].num - j["total_b_kg"].num, 1e-9);
  ASSERT_EQ(j["index_mean_a_kg"].arr.size(), 5u);
}

}  // namespace
}  // namespace autodig::apps::testing

namespace autodig::apps::testing {
namespace {

TEST(CliSelectionTest, TwoPairsRunOneCycleEachPerSelector) {
  TempDir dir;
  const RunResult r = RunCli("eval selection --pairs 2 --json " + (dir / "s.json"), dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue j = ParseJson(Slurp(dir / "s.json"));
  EXPECT_EQ(j["completed_cycles"].num, 4.0);
  ASSERT_EQ(j["rows"].arr.size(), 2u);
  EXPECT_EQ(j["rows"][0]["surface"].str, "F");
  EXPECT_EQ(j["rows"][1]["surface"].str, "D");
  for (const JsonValue& row : j["rows"].arr) {
    EXPECT_GT(row["temporal_kg"].num, 1.0);
    EXPECT_GT(row["highest_kg"].num, 0.0);
  }
}

}  // namespace
}  // namespace autodig::apps::testing

namespace autodig::apps::testing {
namespace {

TEST(CliMissionTest, VideoFramesFollowTheMachineClock) {
  TempDir dir;
  const RunResult r = RunCli("mission run --scoops 1 --video " + (dir / "frames") +
                                 " --video-fps 0.5 --video-size 160 120 --json " + (dir / "m.json"),
                             dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  const JsonValue j = ParseJson(Slurp(dir / "m.json"));
  int frames = 0;
  for (const auto& e : fs::directory_iterator(dir / "frames"))
    frames += e.path().extension() == ".png";
  // One frame per 2 s of machine time (the selection's observation cycles included).
  EXPECT_NEAR(frames, j["duration_s"].num / 2.0, 3.0);
  EXPECT_GT(frames, 10);
}

}  // namespace
}  // namespace autodig::apps::testing
