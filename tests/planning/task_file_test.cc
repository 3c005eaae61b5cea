// Tests planning/src/task_file.cc, planning/src/config.cc and the shipped assets
// (assets/tasks/p01_p10.yaml, assets/planning/planner.yaml).
#include "autodig/planning/task_file.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "autodig/core/axes.h"
#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/config.h"
#include "reference_tasks.h"

namespace autodig::planning {
namespace {

const char* kOne = R"(
description: one task
tasks:
  - name: T1
    mode: transport
    initial_tip_m: [1.0, 0.2, -0.3]
    initial_pitch_deg: 150
    waypoints_m: [[1.0, 0.2, -0.3], [0.6, -0.6, 0.1], [-0.2, -1.3, 0.1]]
)";

std::string ErrorOf(const std::string& yaml) {
  try {
    ParseTaskFile(yaml, "t.yaml");
  } catch (const core::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(TaskFile, ParsesWithPerModeDefaults) {
  const TaskFile f = ParseTaskFile(kOne, "t.yaml");
  ASSERT_EQ(f.tasks.size(), 1u);
  const WaypointTask& t = f.tasks[0];
  EXPECT_EQ(t.name, "T1");
  EXPECT_EQ(f.description, "one task");
  EXPECT_EQ(t.waypoints.mode, TaskMode::kTransport);
  EXPECT_NEAR(t.waypoints.target_pitch, core::kPi, 1e-12);
  EXPECT_NEAR(t.initial_pitch, core::DegToRad(150), 1e-12);
  EXPECT_DOUBLE_EQ(t.waypoints.intermediate_tolerance_m, 0.40);
  EXPECT_DOUBLE_EQ(t.waypoints.endpoint_tolerance_m, 0.25);
  EXPECT_FALSE(t.initial_joints.has_value());
  ASSERT_EQ(t.waypoints.points.size(), 3u);
  EXPECT_EQ(t.waypoints.points[1], Eigen::Vector3d(0.6, -0.6, 0.1));
  EXPECT_NE(f.Find("T1"), nullptr);
  EXPECT_EQ(f.Find("T2"), nullptr);
}

TEST(TaskFile, WriteThenReadIsIdentity) {
  TaskFile f = ParseTaskFile(kOne, "t.yaml");
  f.tasks[0].initial_joints = core::JointArray{0.5, 1.6, 3.9, -0.3};
  f.tasks[0].waypoints.target_pitch = core::DegToRad(165.5);
  f.tasks[0].waypoints.endpoint_tolerance_m = 0.2;
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("planning_task_" + std::to_string(::getpid()) + ".yaml"))
                               .string();
  SaveTaskFile(f, path);
  const TaskFile g = LoadTaskFile(path);
  std::filesystem::remove(path);
  ASSERT_EQ(g.tasks.size(), 1u);
  const WaypointTask &a = f.tasks[0], &b = g.tasks[0];
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(g.description, f.description);
  EXPECT_NEAR((a.initial_tip - b.initial_tip).norm(), 0, 1e-9);
  EXPECT_NEAR(a.initial_pitch, b.initial_pitch, 1e-9);
  ASSERT_TRUE(b.initial_joints.has_value());
  for (int i = 0; i < 4; ++i) EXPECT_NEAR((*a.initial_joints)[i], (*b.initial_joints)[i], 1e-9);
  EXPECT_NEAR(a.waypoints.target_pitch, b.waypoints.target_pitch, 1e-9);
  EXPECT_EQ(a.waypoints.mode, b.waypoints.mode);
  EXPECT_DOUBLE_EQ(b.waypoints.endpoint_tolerance_m, 0.2);
  for (std::size_t k = 0; k < 3; ++k)
    EXPECT_NEAR((a.waypoints.points[k] - b.waypoints.points[k]).norm(), 0, 1e-9);
}

TEST(TaskFile, ErrorsNameFileAndKey) {
  std::string base = kOne;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = base;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return s.replace(at, from.size(), to);
  };
  std::string e = ErrorOf(with("mode: transport", "mode: carry"));
  EXPECT_NE(e.find("t.yaml: key 'tasks[0].mode'"), std::string::npos) << e;
  EXPECT_NE(e.find("approach, transport"), std::string::npos) << e;
  e = ErrorOf(with("initial_pitch_deg: 150", "initial_pitch_deg: 150\n    speed: 3"));
  EXPECT_NE(e.find("key 'tasks[0].speed': unknown key"), std::string::npos) << e;
  e = ErrorOf(with("[0.6, -0.6, 0.1]", "[0.6, -0.6]"));
  EXPECT_NE(e.find("key 'tasks[0].waypoints_m[1]': expected a list of 3 numbers"),
            std::string::npos)
      << e;
  e = ErrorOf(with("[0.6, -0.6, 0.1]", "[0.6, x, 0.1]"));
  EXPECT_NE(e.find("'tasks[0].waypoints_m[1][1]'"), std::string::npos) << e;
  e = ErrorOf(
      with("initial_pitch_deg: 150", "initial_pitch_deg: 150\n    endpoint_tolerance_m: 0"));
  EXPECT_NE(e.find("'tasks[0].endpoint_tolerance_m'"), std::string::npos) << e;
  EXPECT_NE(e.find("allowed range"), std::string::npos) << e;
  e = ErrorOf(with("    initial_pitch_deg: 150\n", ""));
  EXPECT_NE(e.find("'tasks[0].initial_pitch_deg': is required"), std::string::npos) << e;
  e = ErrorOf(with("description: one task", "descripton: one task"));
  EXPECT_NE(e.find("key 'descripton': unknown key"), std::string::npos) << e;
  e = ErrorOf(std::string(kOne) +
              "  - name: T1\n    initial_tip_m: [0, 0, 0]\n"
              "    initial_pitch_deg: 0\n    waypoints_m: [[0, 0, 0], [1, 0, 0]]\n");
  EXPECT_NE(e.find("'tasks[1].name': duplicate task name 'T1'"), std::string::npos) << e;
  EXPECT_NE(ErrorOf("description: x\n").find("'tasks': is required"), std::string::npos);
  e = ErrorOf(with("waypoints_m: [[1.0, 0.2, -0.3], ", "waypoints_m: ["));
  EXPECT_EQ(e, "");  // two points are enough
  e = ErrorOf(with("[[1.0, 0.2, -0.3], [0.6, -0.6, 0.1], [-0.2, -1.3, 0.1]]", "[[1, 0, 0]]"));
  EXPECT_NE(e.find("at least 2"), std::string::npos) << e;
  EXPECT_THROW(LoadTaskFile("/nonexistent/tasks.yaml"), core::ConfigError);
}

TEST(PlannerConfig, ShippedFileIsTheDefaultsAndRejectsBadValues) {
  const PlannerConfig shipped = LoadPlannerConfig(core::AssetPath("planning/planner.yaml"));
  EXPECT_EQ(core::ConfigToYaml(shipped), core::ConfigToYaml(PlannerConfig{}));
  try {
    core::LoadConfigFromString<PlannerConfig>("pre_dig:\n  pool_margin_m: 2\n", "p.yaml");
    ADD_FAILURE();
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("p.yaml: key 'pre_dig.pool_margin_m'"), std::string::npos);
  }
  EXPECT_THROW(core::LoadConfigFromString<PlannerConfig>("dls:\n  dead_zone: maybe\n", "p"),
               core::ConfigError);
}

// The shipped P01-P10: ten tasks, five per mode, three waypoints each, starts that are joint
// configurations, reachable endpoints, and exactly what BuildReferenceTasks builds.
TEST(ReferenceTasks, ShippedSetIsConsistentAndReachable) {
  const TaskFile f = LoadTaskFile(core::AssetPath("tasks/p01_p10.yaml"));
  ASSERT_EQ(f.tasks.size(), 10u);
  const PlannerConfig cfg = LoadPlannerConfig(core::AssetPath("planning/planner.yaml"));
  const core::Kinematics& kin = core::Kinematics::Default();
  // Within the cylinder strokes of both machine files, not just the URDF limits (which carry a
  // margin): a start outside would be clamped by the simulator and the emulator alike.
  const hydraulics::Linkage linkage(
      hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml")).linkage);
  const hydraulics::Linkage real(
      hydraulics::LoadMachineParams(core::AssetPath("machines/real.yaml")).linkage);
  const IkSolver ik(kin, BoundsFromLinkage(linkage, cfg.ik), cfg.ik);
  int approach = 0;
  for (std::size_t i = 0; i < 10; ++i) {
    const WaypointTask& t = f.tasks[i];
    char name[8];
    std::snprintf(name, sizeof name, "P%02zu", i + 1);
    EXPECT_EQ(t.name, name);
    const WaypointSet& w = t.waypoints;
    ASSERT_EQ(w.points.size(), 3u);
    approach += w.mode == TaskMode::kApproach;
    EXPECT_NEAR(core::RadToDeg(w.target_pitch), w.mode == TaskMode::kApproach ? 70 : 180, 1e-9);
    EXPECT_DOUBLE_EQ(w.intermediate_tolerance_m, 0.40);
    EXPECT_DOUBLE_EQ(w.endpoint_tolerance_m, 0.25);
    ASSERT_TRUE(t.initial_joints.has_value());
    EXPECT_TRUE(ik.bounds().Contains(*t.initial_joints, 1e-9)) << t.name;
    for (std::size_t a = 0; a < 3; ++a) {
      const core::Axis ax = core::Axis(a);
      EXPECT_GE((*t.initial_joints)[a], real.JointMin(ax) - 1e-9) << t.name << " axis " << a;
      EXPECT_LE((*t.initial_joints)[a], real.JointMax(ax) + 1e-9) << t.name << " axis " << a;
    }
    const core::FkResult fk = kin.Fk(*t.initial_joints);
    EXPECT_NEAR((fk.tip - t.initial_tip).norm(), 0.0, 1e-6);
    EXPECT_NEAR(core::AngleDiff(fk.pitch, t.initial_pitch), 0.0, 1e-6);
    EXPECT_NEAR((w.points[0] - t.initial_tip).norm(), 0.0, 1e-6);
    for (const auto& p : w.points) EXPECT_TRUE(ik.Solve(p).reachable) << t.name;
    // Long enough to be a motion, not a nudge.
    EXPECT_GT((w.points[2] - w.points[0]).norm(), 0.3) << t.name;
  }
  EXPECT_EQ(approach, 5);
  const TaskFile built = BuildReferenceTasks(ik, cfg);
  ASSERT_EQ(built.tasks.size(), f.tasks.size());
  for (std::size_t i = 0; i < built.tasks.size(); ++i)
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR((built.tasks[i].waypoints.points[k] - f.tasks[i].waypoints.points[k]).norm(), 0.0,
                  1e-3)
          << "regenerate with planning_make_reference_tasks";
}

}  // namespace
}  // namespace autodig::planning
