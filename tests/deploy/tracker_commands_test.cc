// deploy/tools/tracker_commands.cc: autodig-deploy move / tasks as processes over a real pty
// against the in-process emulator (assets/machines/real.yaml), so that the test sees every
// command that reached the "STM32" (Stm32Emulator::RecordCommands) and its truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <random>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "autodig/core/files.h"
#include "autodig/core/kinematics.h"
#include "autodig/deploy/serial_port.h"
#include "autodig/deploy/stm32_emulator.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/task_file.h"
#include "autodig/policy/checkpoint.h"
#include "autodig/policy/tracker.h"
#include "proc_util.h"

namespace autodig::deploy {
namespace {

using testing::ProcResult;
using testing::Shell;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// A tracker-shaped policy: [38, 32, 4], weights ~ N(0, scale^2) (scale 0: all zero, the action
// is 0 and the tracker holds still), identity normalization.
void WritePolicy(const std::string& path, double scale, std::uint64_t seed,
                 const std::string& contract = policy::kTrackerObsContract) {
  policy::Checkpoint c;
  c.contract = {contract, policy::kTrackerObsDim, policy::kTrackerActDim};
  c.layer_sizes = {policy::kTrackerObsDim, 32, policy::kTrackerActDim};
  c.params.resize(policy::Mlp::NumParams(c.layer_sizes));
  std::mt19937_64 rng(seed);
  std::normal_distribution<float> g(0.0f, float(scale));
  for (float& p : c.params) p = scale > 0 ? g(rng) : 0.0f;
  c.log_std.assign(policy::kTrackerActDim, 0.0f);
  policy::SaveCheckpoint(path, c);
}

class TrackerCommandsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    params_ = hydraulics::LoadMachineParams(core::AssetPath("machines/real.yaml"));
    dir_ = std::filesystem::temp_directory_path() /
           ("autodig_deploy_tracker_test_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
    PtyPair p = OpenPty();
    pty_ = p.slave_path;
    keep_slave_ = std::move(p.slave);
    emu_ = std::make_unique<Stm32Emulator>(params_, std::move(p.master), cfg_);
    emu_->RecordCommands(true);
    emu_->Start();
  }
  void TearDown() override {
    emu_->Stop();
    std::filesystem::remove_all(dir_);
  }
  std::string Path(const std::string& n) const { return (dir_ / n).string(); }
  ProcResult Deploy(const std::string& args) {
    return Shell(std::string(AUTODIG_DEPLOY_BIN) + " " + args + " --port " + pty_);
  }
  // Every command that reached the controller is within the actuator limits of its direction.
  void ExpectWithinLimits(const std::vector<WireCommand>& cmds) {
    for (const auto& c : cmds) {
      ASSERT_EQ(c.mode, core::CommandMode::kVelocity) << "seq " << c.seq;
      const core::AxisArray v = WireToInternal(c.mode, c.value);  // recorded in wire signs
      for (std::size_t a = 0; a < core::kNumAxes; ++a) {
        const auto& ax = params_.hydraulics.axis[a];
        EXPECT_LE(v[a], ax.positive.speed_limit + 1e-6) << "seq " << c.seq << " axis " << a;
        EXPECT_GE(v[a], -ax.negative.speed_limit - 1e-6) << "seq " << c.seq << " axis " << a;
      }
    }
  }
  // The run ended with an all-zero command that the controller acknowledged.
  void ExpectReleasedWithAckedZero(const std::vector<WireCommand>& cmds) {
    ASSERT_FALSE(cmds.empty());
    EXPECT_TRUE(cmds.back().IsZero()) << "last seq " << cmds.back().seq;
    EXPECT_EQ(emu_->snapshot().firmware.rx_seq, cmds.back().seq);
    for (std::size_t i = 1; i < cmds.size(); ++i) EXPECT_GT(cmds[i].seq, cmds[i - 1].seq);
  }
  core::JointArray StartJoints() const {
    const hydraulics::Linkage l(params_.linkage);
    return {l.JointFromCylinder(core::kBoom, cfg_.initial_cyl_m[0]),
            l.JointFromCylinder(core::kStick, cfg_.initial_cyl_m[1]),
            l.JointFromCylinder(core::kBucket, cfg_.initial_cyl_m[2]), cfg_.initial_yaw_rad};
  }

  hydraulics::MachineParams params_;
  // The stick starts 15 mm from its stroke end (0.220 m), so that a task beyond it is near.
  EmulatorConfig cfg_ = [] {
    EmulatorConfig c;
    c.initial_cyl_m = {0.135, 0.205, 0.110};
    return c;
  }();
  std::filesystem::path dir_;
  std::string pty_;
  Fd keep_slave_;
  std::unique_ptr<Stm32Emulator> emu_;
};

TEST_F(TrackerCommandsTest, MoveRunsTheTrackerWithinLimitsAndReleasesWithAnAckedZero) {
  WritePolicy(Path("random.bin"), 0.5, 11);
  const ProcResult r =
      Deploy("move --policy " + Path("random.bin") +
             " --to 1.1 0.5 -0.9 --episode-time 2 --timeout 2 --json " + Path("move.json"));
  const bool success = r.out.find("result: success") != std::string::npos;
  EXPECT_EQ(r.status, success ? 0 : 1) << r.out;
  // It ran to success or the time limit, never into a fault.
  EXPECT_TRUE(success || r.out.find("result: FAILED: time limit") != std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("fault:"), std::string::npos) << r.out;
  // Planned: the pre-dig goal of the target (physical offset +0.6 m), three waypoints.
  EXPECT_NE(r.out.find("plan: approach to (1.100, 0.500, -0.300)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("waypoint 2: (1.100, 0.500, -0.300)"), std::string::npos) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(\n  t +1\.\d s  waypoint [12]/2  to it )")))
      << r.out;
  EXPECT_NE(r.out.find("handoff (none) -> 'rl_tracker' (velocity): claim seq 1 acknowledged"),
            std::string::npos)
      << r.out;
  EXPECT_TRUE(std::regex_search(
      r.out, std::regex(R"(release of 'rl_tracker': terminal zero seq \d+ acknowledged)")))
      << r.out;
  EXPECT_NE(r.out.find("watchdog: safe zero"), std::string::npos) << r.out;

  const auto cmds = emu_->recorded_commands();
  // The claim's zero, ~40 tracker commands (2 s at 20 Hz), the terminal zero.
  ASSERT_GE(cmds.size(), 30u);
  EXPECT_TRUE(cmds.front().IsZero());
  int nonzero = 0;
  for (const auto& c : cmds) nonzero += !c.IsZero();
  EXPECT_GE(nonzero, 20) << "the random policy should have commanded motion";
  ExpectWithinLimits(cmds);
  ExpectReleasedWithAckedZero(cmds);
  // Nothing more was sent: the controller's watchdog put it in safe zero.
  EXPECT_EQ(emu_->snapshot().firmware.control_mode, 3u);

  const std::string json = ReadAll(Path("move.json"));
  EXPECT_NE(json.find("\"released\":true"), std::string::npos) << json;
  EXPECT_NE(json.find("\"fault\":{\"any\":false"), std::string::npos) << json;
  EXPECT_NE(json.find(success ? "\"success\":true" : "\"success\":false"), std::string::npos);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(json, m, std::regex(R"("steps":(\d+))"))) << json;
  EXPECT_GE(std::stoi(m[1]), success ? 1 : 40);
  EXPECT_LE(std::stoi(m[1]), 41);
  // The control loop's timing: printed and in the JSON, finite (a benchmark, not a bound).
  EXPECT_NE(r.out.find("loop timing (tracker, 50-ms control loop, "), std::string::npos) << r.out;
  for (const char* key : {"period_median_ms", "period_p99_ms", "period_max_ms", "jitter_median_ms",
                          "jitter_p99_ms", "jitter_max_ms", "step_max_ms"}) {
    ASSERT_TRUE(std::regex_search(
        json, m, std::regex(std::string("\"loop_timing\":\\{[^}]*\"") + key + "\":([-0-9.e+]+)")))
        << key << "\n"
        << json;
    EXPECT_TRUE(std::isfinite(std::stod(m[1]))) << key;
    EXPECT_GE(std::stod(m[1]), 0.0) << key;
  }
  ASSERT_TRUE(std::regex_search(json, m, std::regex(R"("loop_timing":\{[^}]*"periods":(\d+))")));
  EXPECT_GE(std::stoi(m[1]), success ? 1 : 30);
  EXPECT_TRUE(std::regex_search(json, std::regex(R"("loop_timing":\{[^}]*"missed_periods":\d+)")));
}

TEST_F(TrackerCommandsTest, MoveTransportAndRawPointsAreCheckedForReach) {
  WritePolicy(Path("zero.bin"), 0.0, 1);
  // Out of reach: refused before any command.
  ProcResult r = Deploy("move --policy " + Path("zero.bin") + " --raw --to 5 0 0");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("plan: raw point (5.000, 0.000, 0.000) refused: "), std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("farther than max_clip_distance_m"), std::string::npos) << r.out;
  EXPECT_TRUE(emu_->recorded_commands().empty());
  // The default unloading location lies 9 cm out of reach: clipped, planned (no motion: the
  // all-zero policy, a short time limit).
  r = Deploy("move --policy " + Path("zero.bin") +
             " --mode transport --episode-time 0.2 --to -0.2 -1.4 0.1");
  EXPECT_NE(r.out.find("filter: clipped to the nearest reachable point at distance 0.0"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("result: FAILED: time limit"), std::string::npos) << r.out;
  emu_->RecordCommands(true);
  // Transport to a reachable point with the all-zero policy: no motion, time limit, clean end.
  const Eigen::Vector3d tip = core::Kinematics::Default().Tip(StartJoints());
  char to[96];
  std::snprintf(to, sizeof to, "%.4f %.4f %.4f", tip.x(), tip.y() + 0.3, tip.z() + 0.1);
  r = Deploy("move --policy " + Path("zero.bin") + " --mode transport --episode-time 0.5 --to " +
             to);
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("plan: transport to"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("target pitch 180.0 deg"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("result: FAILED: time limit"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("fault:"), std::string::npos) << r.out;
  const auto cmds = emu_->recorded_commands();
  for (const auto& c : cmds) EXPECT_TRUE(c.IsZero()) << "seq " << c.seq;
  ExpectReleasedWithAckedZero(cmds);
  const auto snap = emu_->snapshot();
  for (int a = 0; a < 3; ++a) EXPECT_NEAR(snap.position[a], cfg_.initial_cyl_m[a], 1e-4);
}

TEST_F(TrackerCommandsTest, BadPolicyFilesAreClearErrorsBeforeAnyMotion) {
  WritePolicy(Path("dig.bin"), 0.5, 3, "dig_obs.v1");
  ProcResult r = Deploy("move --policy " + Path("dig.bin") + " --to 1.1 0 -0.9");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("move: --policy: " + Path("dig.bin") +
                       ": observation contract mismatch: file has 'dig_obs.v1'"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("expected 'tracker_obs.v2'"), std::string::npos) << r.out;

  WritePolicy(Path("good.bin"), 0.5, 3);
  std::string bytes = ReadAll(Path("good.bin"));
  bytes[bytes.size() / 2] ^= 0x5a;
  core::WriteFileAtomic(Path("corrupt.bin"), bytes);
  r = Deploy("move --policy " + Path("corrupt.bin") + " --to 1.1 0 -0.9");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("move: --policy: " + Path("corrupt.bin")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("checksum"), std::string::npos) << r.out;

  core::WriteFileAtomic(Path("short.bin"), bytes.substr(0, 100));
  r = Deploy("tasks --policy " + Path("short.bin") + " --tasks " +
             core::AssetPath("tasks/p01_p10.yaml"));
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("tasks: --policy: " + Path("short.bin")), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("truncated"), std::string::npos) << r.out;

  r = Deploy("move --policy " + Path("/no/such/policy.bin") + " --to 1.1 0 -0.9");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("/no/such/policy.bin"), std::string::npos) << r.out;

  EXPECT_TRUE(emu_->recorded_commands().empty()) << "a bad file must cost no command";
}

TEST_F(TrackerCommandsTest, UsageErrors) {
  ProcResult r = Deploy("move --policy x --to 1 2");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--to needs 3 values"), std::string::npos) << r.out;
  r = Deploy("move --policy x --to 1 2 zz");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--to Z: expected a number"), std::string::npos) << r.out;
  r = Deploy("move --policy x --to 1 2 3 --mode dig");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--mode: expected approach or transport, got 'dig'"), std::string::npos);
  r = Deploy("move --to 1 2 3");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--policy is required"), std::string::npos) << r.out;
  r = Deploy("tasks --policy x --tasks " + core::AssetPath("tasks/p01_p10.yaml") +
             " --only P01,P99");
  EXPECT_EQ(r.status, 2) << r.out;
  EXPECT_NE(r.out.find("--only: no task 'P99'"), std::string::npos) << r.out;
  r = Shell(std::string(AUTODIG_DEPLOY_BIN) + " --help");
  EXPECT_EQ(r.status, 0);
  EXPECT_NE(r.out.find("move --port DEV --policy CKPT --to X Y Z"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("tasks --port DEV --policy CKPT --tasks FILE.yaml"), std::string::npos);
  EXPECT_TRUE(emu_->recorded_commands().empty());
}

// A fault mid-run (estop, a corrupt row, an operator's SIGINT) stops motion at once: the last
// command the controller received is a zero, the reason is printed, the exit status is 1.
TEST_F(TrackerCommandsTest, FaultsMidRunStopMotionAndAreReported) {
  WritePolicy(Path("random.bin"), 0.5, 11);
  const std::string move = "move --policy " + Path("random.bin") +
                           " --to 1.1 0.5 -0.9 --episode-time 5 --json " + Path("f.json");
  struct Case {
    const char* name;
    std::function<void()> inject;
    const char* reason;
  };
  const std::vector<Case> cases = {
      {"estop", [&] { emu_->SetEstop(true); }, "link: estop is pressed (estop=1)"},
      {"garbage", [&] { emu_->EmitGarbageRow(); }, "link: telemetry row did not parse"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.name);
    emu_->RecordCommands(true);
    std::thread injector([&] {
      std::this_thread::sleep_for(std::chrono::milliseconds(1200));
      c.inject();
    });
    const ProcResult r = Deploy(move);
    injector.join();
    emu_->SetEstop(false);
    EXPECT_EQ(r.status, 1) << r.out;
    EXPECT_NE(r.out.find("fault: machine_fault: "), std::string::npos) << r.out;
    EXPECT_NE(r.out.find(c.reason), std::string::npos) << r.out;
    EXPECT_NE(r.out.find("result: FAILED: motion stopped"), std::string::npos) << r.out;
    // Motion stopped: the controller is in safe zero, valves neutral (after an estop the link
    // sends nothing more: a zero would be a new claim).
    const auto snap = emu_->snapshot();
    EXPECT_EQ(snap.firmware.control_mode, 3u);
    for (double v : snap.firmware.valve) EXPECT_EQ(v, 0.0);
    EXPECT_NE(r.out.find("controller: control_mode 3 (safe zero)"), std::string::npos) << r.out;
    const auto cmds = emu_->recorded_commands();
    ASSERT_GE(cmds.size(), 15u);
    ExpectWithinLimits(cmds);
    const std::string json = ReadAll(Path("f.json"));
    EXPECT_NE(json.find("\"fault\":{\"any\":true,\"kind\":\"machine_fault\""), std::string::npos)
        << json;
  }
  // SIGINT from the operator.
  emu_->RecordCommands(true);
  const ProcResult r = Shell("sh -c '" + std::string(AUTODIG_DEPLOY_BIN) + " " + move + " --port " +
                             pty_ + " & p=$!; sleep 1.2; kill -INT $p; wait $p'");
  EXPECT_EQ(r.status, 1) << r.out;
  EXPECT_NE(r.out.find("fault: stopped by SIGINT"), std::string::npos) << r.out;
  const auto cmds = emu_->recorded_commands();
  ASSERT_GE(cmds.size(), 15u);
  EXPECT_TRUE(cmds.back().IsZero()) << r.out;
  EXPECT_EQ(emu_->snapshot().firmware.rx_seq, cmds.back().seq);
  EXPECT_EQ(emu_->snapshot().firmware.control_mode, 3u);
  EXPECT_NE(r.out.find("controller: control_mode 3 (safe zero)"), std::string::npos) << r.out;
}

// Two tasks whose initial joints lie 1-2 cm of stroke from the emulator's start.
planning::TaskFile TwoTasks(const hydraulics::Linkage& l) {
  const core::Kinematics& kin = core::Kinematics::Default();
  planning::TaskFile f;
  f.description = "two nearby tasks (tracker_commands_test)";
  // N2's stick lies 10 mm beyond its stroke end: clamped to it, as the simulator does.
  const core::CylArray cyl[2] = {{0.145, 0.210, 0.100}, {0.135, 0.230, 0.108}};
  const double yaw[2] = {0.10, 0.02};
  for (int i = 0; i < 2; ++i) {
    planning::WaypointTask t;
    t.name = i == 0 ? "N1" : "N2";
    core::JointArray q{l.JointFromCylinder(core::kBoom, cyl[i][0]),
                       l.JointFromCylinder(core::kStick, cyl[i][1]),
                       l.JointFromCylinder(core::kBucket, cyl[i][2]), yaw[i]};
    t.initial_joints = q;
    t.initial_tip = kin.Tip(q);
    t.initial_pitch = kin.Pitch(q);
    t.waypoints.mode = i == 0 ? planning::TaskMode::kApproach : planning::TaskMode::kTransport;
    t.waypoints.target_pitch = core::DegToRad(i == 0 ? 70.0 : 180.0);
    const Eigen::Vector3d goal = t.initial_tip + Eigen::Vector3d(0.1, 0.1, 0.05);
    t.waypoints.points = {t.initial_tip, 0.5 * (t.initial_tip + goal), goal};
    // Tight tolerances: the all-zero policy never arrives (the defaults, 0.40 / 0.25 m, would
    // count these 15-cm moves as done at the start).
    t.waypoints.intermediate_tolerance_m = 0.02;
    t.waypoints.endpoint_tolerance_m = 0.02;
    f.tasks.push_back(t);
  }
  return f;
}

TEST_F(TrackerCommandsTest, TasksPositionsTheMachineAndReportsEachTask) {
  const hydraulics::Linkage l(params_.linkage);
  const planning::TaskFile file = TwoTasks(l);
  planning::SaveTaskFile(file, Path("two.yaml"));
  WritePolicy(Path("zero.bin"), 0.0, 1);  // holds still after positioning: truth is checkable
  const ProcResult r =
      Deploy("tasks --policy " + Path("zero.bin") + " --tasks " + Path("two.yaml") +
             " --episode-time 1 --timeout 1 --json " + Path("t.json"));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_NE(r.out.find("port: " + pty_), std::string::npos) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(  N1     approach  FAILED  )"))) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(  N2     transport FAILED  )"))) << r.out;
  EXPECT_NE(r.out.find("time limit"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  all           0/2       2"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("fault:"), std::string::npos) << r.out;
  const std::string json = ReadAll(Path("t.json"));
  EXPECT_NE(json.find("\"tasks\":2,\"ran\":2,\"successes\":0"), std::string::npos) << json;
  std::smatch m;
  std::string rest = json;
  int positioned = 0;
  const std::regex pos_re(
      R"("positioned":true,"joint_error_rad":\[([^\]]*)\],"position_error_max_deg":([0-9.e-]+))");
  while (std::regex_search(rest, m, pos_re)) {
    ++positioned;
    EXPECT_LE(std::stod(m[2]), 2.0) << m[0];
    rest = m.suffix();
  }
  EXPECT_EQ(positioned, 2) << json;
  // The positioner hands over to the tracker with a confirmed terminal zero, twice.
  const std::regex handoff_re(
      R"("from":"positioner","to":"rl_tracker","to_mode":"velocity","ok":true,"error":"","terminal_zero":true,[^}]*"zero_acknowledged":true,"claim_acknowledged":true)");
  EXPECT_EQ(std::distance(std::sregex_iterator(json.begin(), json.end(), handoff_re),
                          std::sregex_iterator()),
            2)
      << json;

  EXPECT_NE(r.out.find("N2     initial joints clamped as in simulation: stick "), std::string::npos)
      << r.out;
  EXPECT_EQ(r.out.find("N1     initial joints clamped"), std::string::npos) << r.out;
  // Truth: the tracker held still after positioning N2, so the machine is at N2's joints (the
  // stick at its stroke end).
  const auto snap = emu_->snapshot();
  core::JointArray q = *file.tasks[1].initial_joints;
  q[core::kStick] = l.JointFromCylinder(core::kStick, l.StrokeMax(core::kStick));
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(l.JointFromCylinder(core::Axis(a), snap.position[a]), q[a], core::DegToRad(2.0))
        << "axis " << a;
  EXPECT_NEAR(snap.position[core::kSwing], q[core::kSwing], core::DegToRad(2.0));
  const auto cmds = emu_->recorded_commands();
  ExpectWithinLimits(cmds);
  ExpectReleasedWithAckedZero(cmds);
}

// A task that starts on the negative swing side (as P04 does, at -45 deg): the controller
// reports 315 deg, the link unwraps it, and the positioner swings there, not to +110.
TEST_F(TrackerCommandsTest, TasksStartingAtANegativeSwingArePositioned) {
  const hydraulics::Linkage l(params_.linkage);
  const core::Kinematics& kin = core::Kinematics::Default();
  planning::TaskFile f;
  f.description = "a task at -45 deg swing (tracker_commands_test)";
  planning::WaypointTask t;
  t.name = "NEG";
  const core::JointArray q{l.JointFromCylinder(core::kBoom, cfg_.initial_cyl_m[0]),
                           l.JointFromCylinder(core::kStick, cfg_.initial_cyl_m[1]),
                           l.JointFromCylinder(core::kBucket, cfg_.initial_cyl_m[2]),
                           core::DegToRad(-45.0)};
  t.initial_joints = q;
  t.initial_tip = kin.Tip(q);
  t.initial_pitch = kin.Pitch(q);
  t.waypoints.mode = planning::TaskMode::kApproach;
  t.waypoints.target_pitch = core::DegToRad(70.0);
  const Eigen::Vector3d goal = t.initial_tip + Eigen::Vector3d(0.1, 0.1, 0.05);
  t.waypoints.points = {t.initial_tip, 0.5 * (t.initial_tip + goal), goal};
  t.waypoints.intermediate_tolerance_m = 0.02;
  t.waypoints.endpoint_tolerance_m = 0.02;
  f.tasks.push_back(t);
  planning::SaveTaskFile(f, Path("neg.yaml"));
  WritePolicy(Path("zero.bin"), 0.0, 1);
  const ProcResult r = Deploy("tasks --policy " + Path("zero.bin") + " --tasks " +
                              Path("neg.yaml") + " --episode-time 0.5 --json " + Path("n.json"));
  EXPECT_EQ(r.status, 0) << r.out;
  EXPECT_EQ(r.out.find("fault:"), std::string::npos) << r.out;
  const std::string json = ReadAll(Path("n.json"));
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      json, m,
      std::regex(
          R"("positioned":true,"joint_error_rad":\[[^\]]*\],"position_error_max_deg":([0-9.e-]+))")))
      << json << "\n"
      << r.out;
  EXPECT_LE(std::stod(m[1]), 2.0) << m[0];
  const double yaw_deg = core::RadToDeg(emu_->snapshot().position[core::kSwing]);
  std::printf("negative-swing start: positioned at %.2f deg (target -45), error %s deg\n", yaw_deg,
              m[1].str().c_str());
  EXPECT_NEAR(yaw_deg, -45.0, 2.0);
  ExpectWithinLimits(emu_->recorded_commands());
}

// With a trained policy (AUTODIG_TRACKER_POLICY), the paper's P01-P10 protocol on the emulator;
// reported, not asserted.
TEST_F(TrackerCommandsTest, TrainedPolicyOnP01P10IfGiven) {
  const char* policy = std::getenv("AUTODIG_TRACKER_POLICY");
  if (!policy || !*policy) GTEST_SKIP() << "AUTODIG_TRACKER_POLICY not set";
  const ProcResult r = Deploy(std::string("tasks --policy ") + policy + " --tasks " +
                              core::AssetPath("tasks/p01_p10.yaml") + " --json " + Path("p.json"));
  std::cout << r.out << std::flush;
  EXPECT_EQ(r.status, 0) << "a motion fault stopped the protocol";
  EXPECT_NE(r.out.find("  all "), std::string::npos);
}

}  // namespace
}  // namespace autodig::deploy
