// Tests planning/src/dls.cc on sim::SimMachine: the DLS baseline (the paper's Table II) drives
// the simulated machine, hydraulics and STM32 velocity loop in the loop, through the 10-cm move
// at 45 deg upward (radially outward) to within 2 cm in 30 s, from matched initial states.
// What the controller sees is only what the STM32 reports (Read()); success is judged on the
// reported tip, as `autodig eval motion` does, and checked against the MuJoCo truth.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <vector>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/config.h"
#include "autodig/planning/dls.h"
#include "autodig/sim/mujoco_util.h"
#include "autodig/sim/sim_machine.h"

namespace autodig::sim {
namespace {

constexpr double kTolerance = 0.02;  // success radius [m] (Table II)
constexpr double kTimeout = 30.0;    // [s]

struct Trial {
  bool success = false;
  double time_s = 0.0;
  double error_m = 0.0;            // reported tip to target when it stopped
  double tip_discrepancy_m = 0.0;  // reported tip vs MuJoCo's tooth-tip site, then
  double pitch_change_deg = 0.0;
  // After arriving, the controller keeps running for kSettle: largest error meanwhile [m].
  double settled_max_error_m = 0.0;
  double settled_final_error_m = 0.0;
};

constexpr double kSettle = 3.0;  // [s]

// The 10-cm move at 45 deg upward, radially outward about the swing axis.
Eigen::Vector3d MoveTarget(const Eigen::Vector3d& start) {
  const core::Kinematics& kin = core::Kinematics::Default();
  Eigen::Vector3d radial = start - kin.swing_axis();
  radial.z() = 0;
  radial.normalize();
  return start + 0.10 * (std::cos(core::kPi / 4) * radial +
                         std::sin(core::kPi / 4) * Eigen::Vector3d::UnitZ());
}

Trial RunTrial(SimMachine* m, const planning::DlsController& dls, const core::JointArray& q0) {
  m->ResetJoints(q0);
  EXPECT_TRUE(m->Activate(core::CommandMode::kVelocity));
  core::MachineState s;
  m->Read(&s);
  const Eigen::Vector3d target = MoveTarget(s.tip_pos_m);
  const double pitch0 = s.bucket_pitch_rad;
  const int max_cycles = int(std::lround(kTimeout / m->control_period_s()));
  Trial t;
  int c = 0;
  for (; c < max_cycles; ++c) {
    if ((s.tip_pos_m - target).norm() <= kTolerance) {
      t.success = true;
      break;
    }
    const core::Command cmd = dls.Step(s, target, pitch0);
    EXPECT_EQ(cmd.mode, core::CommandMode::kVelocity);
    EXPECT_TRUE(m->Write(cmd));
    m->Cycle();
    m->Read(&s);
    EXPECT_EQ(s.lifecycle, core::Lifecycle::kActive);
  }
  t.time_s = c * m->control_period_s();
  t.error_m = (s.tip_pos_m - target).norm();
  t.tip_discrepancy_m = (m->truth().tip - s.tip_pos_m).norm();
  t.pitch_change_deg = core::RadToDeg(std::abs(core::AngleDiff(s.bucket_pitch_rad, pitch0)));
  if (!t.success) return t;
  // It stays there: no overshoot or drift out of the success radius while it keeps control.
  for (int k = 0; k < int(std::lround(kSettle / m->control_period_s())); ++k) {
    EXPECT_TRUE(m->Write(dls.Step(s, target, pitch0)));
    m->Cycle();
    m->Read(&s);
    t.settled_max_error_m = std::max(t.settled_max_error_m, (s.tip_pos_m - target).norm());
  }
  t.settled_final_error_m = (s.tip_pos_m - target).norm();
  return t;
}

class DlsSimTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { InstallMujocoHandlers(); }

  // Start poses: `autodig eval motion`'s five matched states (MotionTrials) and the five of
  // tests/planning/dls_test.cc, clamped into the stroke-derived joint ranges.
  static std::vector<core::JointArray> Starts(const hydraulics::Linkage& linkage) {
    std::vector<core::JointArray> qs = {{0.55, 1.75, 3.10, 0.0},   {0.40, 1.95, 3.00, 0.25},
                                        {0.70, 1.55, 3.25, -0.25}, {0.50, 2.05, 2.85, 0.45},
                                        {0.65, 1.65, 3.15, -0.45}, {0.45, 1.55, 3.2, 0.0},
                                        {0.60, 1.55, 3.0, 0.52},   {0.35, 1.80, 3.4, -0.52},
                                        {0.70, 1.45, 2.8, 1.05},   {0.50, 1.65, 3.6, -1.05}};
    for (auto& q : qs)
      for (int a = 0; a < 3; ++a)
        q[a] = std::clamp(q[a], linkage.JointMin(core::Axis(a)), linkage.JointMax(core::Axis(a)));
    return qs;
  }

  // Runs every start on the machine of `plant_yaml`, the controller set up from the training
  // machine and the shipped planner config.
  void RunAll(const std::string& plant_yaml, const char* label) {
    const auto training = hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"));
    const auto plant = hydraulics::LoadMachineParams(core::AssetPath(plant_yaml));
    const planning::PlannerConfig cfg =
        planning::LoadPlannerConfig(core::AssetPath("planning/planner.yaml"));
    SimMachine m(SimWorld::Default(), plant);
    // The controller knows the training machine's limits (as on the real machine).
    const hydraulics::Linkage linkage(training.linkage);
    const planning::DlsController dls(core::Kinematics::Default(), linkage,
                                      planning::AxisLimitsFromParams(training),
                                      planning::BoundsFromLinkage(linkage, cfg.ik), cfg.dls);
    std::vector<double> times;
    double worst_err = 0, worst_pitch = 0;
    for (const auto& q : Starts(linkage)) {
      const Trial t = RunTrial(&m, dls, q);
      std::printf(
          "%s: start [%.2f %.2f %.2f %+.2f]: %s in %.2f s, error %.2f cm, pitch change "
          "%.2f deg, tip vs MuJoCo %.2f mm; over the next %.0f s: max error %.2f cm, final %.2f "
          "cm\n",
          label, q[0], q[1], q[2], q[3], t.success ? "reached" : "NOT reached", t.time_s,
          100 * t.error_m, t.pitch_change_deg, 1e3 * t.tip_discrepancy_m, kSettle,
          100 * t.settled_max_error_m, 100 * t.settled_final_error_m);
      ASSERT_TRUE(t.success) << label << " start " << q[0] << " " << q[1] << " " << q[2] << " "
                             << q[3];
      EXPECT_LE(t.error_m, kTolerance);
      // The reported tip is URDF FK of the reported (quantized) joints; MuJoCo's site agrees to
      // the servo tracking error (measured <= 0.3 mm), so success on the report is real.
      EXPECT_LE(t.tip_discrepancy_m, 0.002);
      EXPECT_LE(t.settled_max_error_m, kTolerance);
      // ... and keeps closing in on the target (measured 0.35-0.8 cm after 3 s).
      EXPECT_LE(t.settled_final_error_m, 0.01);
      // The pitch is held in the null space: a few degrees at most (paper: 3.56 deg).
      EXPECT_LT(t.pitch_change_deg, 10.0);
      times.push_back(t.time_s);
      worst_err = std::max(worst_err, t.error_m);
      worst_pitch = std::max(worst_pitch, t.pitch_change_deg);
    }
    const double mean = std::accumulate(times.begin(), times.end(), 0.0) / times.size();
    double var = 0;
    for (double x : times) var += (x - mean) * (x - mean);
    const double sd = std::sqrt(var / (times.size() - 1));
    std::printf(
        "%s: %zu/%zu reached 2 cm, tracking time %.2f +- %.2f s (paper DLS 1.93 +- 0.11), "
        "max %.2f s, worst error %.2f cm, worst pitch change %.2f deg\n",
        label, times.size(), times.size(), mean, sd, *std::max_element(times.begin(), times.end()),
        100 * worst_err, worst_pitch);
    // Far inside the 30 s budget: the move is 10 cm at up to 10 cm/s.
    EXPECT_LT(mean, 10.0);
  }
};

TEST_F(DlsSimTest, TenCentimetreMoveAt45DegUpOnTheTrainingMachine) {
  RunAll("machines/training.yaml", "DLS on training machine");
}

// The same controller (training-machine limits) on the "real" machine: dead zones and lags
// 10-20 % off, speed limits a few % off. The paper's DLS ran on the real machine.
TEST_F(DlsSimTest, TenCentimetreMoveAt45DegUpOnTheRealMachine) {
  RunAll("machines/real.yaml", "DLS on real machine");
}

}  // namespace
}  // namespace autodig::sim
