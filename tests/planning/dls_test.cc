// Tests planning/src/dls.cc and planning/src/hydraulics_glue.cc: the DLS baseline driving a
// kinematic plant (cylinder speeds through the linkage, speed limits, dead zones) and the
// hydraulics model (STM32 velocity loop + actuators), through the paper's 10-cm move at 45 deg
// upward.
#include "autodig/planning/dls.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <numeric>

#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/controller.h"
#include "autodig/hydraulics/linkage.h"
#include "autodig/hydraulics/machine_params.h"

// Counts heap allocations, to hold DlsController::Step to its "does not allocate".
static std::atomic<long> g_allocations{0};
void* operator new(std::size_t n) {
  ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace autodig::planning {
namespace {

using core::DegToRad;

class DlsTest : public ::testing::Test {
 public:
  const core::Kinematics& kin = core::Kinematics::Default();
  hydraulics::MachineParams params;  // the paper's defaults
  hydraulics::Linkage linkage{params.linkage};
  AxisLimits limits = AxisLimitsFromParams(params);
  JointBounds bounds = BoundsFromLinkage(linkage, IkConfig{});
  DlsConfig cfg;

  // Machine state from encoder positions [m] (cylinders) and yaw [rad].
  core::MachineState StateOf(const core::AxisArray& pos) const {
    core::MachineState s;
    for (std::size_t i = 0; i < 3; ++i) {
      s.cyl_pos_m[i] = pos[i];
      s.joint_rad[i] = linkage.JointFromCylinder(static_cast<core::Axis>(i), pos[i]);
    }
    s.swing_rad = pos[3];
    const core::FkResult fk = kin.Fk(JointsOf(s));
    s.tip_pos_m = fk.tip;
    s.bucket_pitch_rad = fk.pitch;
    return s;
  }
  core::AxisArray PosOf(const core::JointArray& q) const {
    core::AxisArray p;
    for (std::size_t i = 0; i < 4; ++i)
      p[i] = linkage.CylinderFromJoint(static_cast<core::Axis>(i), q[i]);
    return p;
  }
  // The paper's move: 10 cm at 45 deg upward, radially outward about the swing axis.
  Eigen::Vector3d MoveTarget(const Eigen::Vector3d& tip, double sign_out = 1.0) const {
    Eigen::Vector2d r = tip.head<2>() - kin.swing_axis().head<2>();
    r.normalize();
    const double c = std::cos(DegToRad(45));
    return tip + 0.1 * Eigen::Vector3d(sign_out * c * r.x(), sign_out * c * r.y(), c);
  }
};

struct Trial {
  bool success = false;
  double time_s = 0.0;       // until the tip is within 2 cm
  double final_error_m = 0;  // when it got there
  double pitch_change_deg = 0;
};

// Kinematic plant: each physics step (0.01 s) the encoder moves at the commanded speed of its
// direction through a dead zone (zero inside the velocity-mode dead zone d, linear from its
// edge to the speed limit: (|a| - d) / (1 - d) * limit), clamped to the stroke.
Trial RunKinematic(const DlsTest& t, const DlsController& dls, core::AxisArray pos,
                   const Eigen::Vector3d& target, bool plant_dead_zone) {
  Trial run;
  core::MachineState s = t.StateOf(pos);
  const double pitch0 = s.bucket_pitch_rad;
  core::Command cmd;
  for (int step = 0; step <= 3000; ++step) {
    const double time = step * 0.01;
    if (step % 5 == 0) {  // 20 Hz control
      s = t.StateOf(pos);
      const double err = (s.tip_pos_m - target).norm();
      if (err <= 0.02) {
        run = {true, time, err,
               core::RadToDeg(std::abs(core::AngleDiff(s.bucket_pitch_rad, pitch0)))};
        return run;
      }
      cmd = dls.Step(s, target, pitch0);
      EXPECT_EQ(cmd.mode, core::CommandMode::kVelocity);
    }
    for (std::size_t i = 0; i < 4; ++i) {
      const double v = cmd.value[i];
      const bool pos_dir = v >= 0;
      const double lim = pos_dir ? t.limits.speed_pos[i] : t.limits.speed_neg[i];
      const double dz = pos_dir ? t.limits.dead_zone_pos[i] : t.limits.dead_zone_neg[i];
      double speed = std::clamp(v, -lim, lim);
      if (plant_dead_zone) {
        const double a = std::abs(speed) / lim;
        speed = a <= dz ? 0.0 : (pos_dir ? 1 : -1) * (a - dz) / (1 - dz) * lim;
      }
      pos[i] += hydraulics::kCommandToRate[i] * speed * 0.01;
      const auto axis = static_cast<core::Axis>(i);
      pos[i] = std::clamp(pos[i], t.linkage.StrokeMin(axis), t.linkage.StrokeMax(axis));
    }
  }
  return run;
}

// The hydraulics model: STM32 velocity loop (feedforward + P), valve dead zones, lags.
Trial RunHydraulic(const DlsTest& t, const DlsController& dls, core::AxisArray pos,
                   const Eigen::Vector3d& target) {
  Trial run;
  const auto& p = t.params;
  hydraulics::ControllerState cs;
  hydraulics::ActuatorState as;
  core::Command claim = core::Command::Zero(core::CommandMode::kVelocity);
  claim.seq = 1;
  hydraulics::ControllerStep(p.controller, &cs, &claim, as.velocity, 0.01);
  core::MachineState s = t.StateOf(pos);
  const double pitch0 = s.bucket_pitch_rad;
  std::uint32_t seq = 1;
  const core::AxisArray no_load{0, 0, 0, 0};
  for (int step = 0; step <= 3000; ++step) {
    const double time = step * 0.01;
    core::Command cmd;
    const core::Command* arrived = nullptr;
    if (step % 5 == 0) {
      s = t.StateOf(pos);
      const double err = (s.tip_pos_m - target).norm();
      if (err <= 0.02) {
        run = {true, time, err,
               core::RadToDeg(std::abs(core::AngleDiff(s.bucket_pitch_rad, pitch0)))};
        return run;
      }
      cmd = dls.Step(s, target, pitch0);
      cmd.seq = ++seq;
      arrived = &cmd;
    }
    const core::AxisArray valve =
        hydraulics::ControllerStep(p.controller, &cs, arrived, as.velocity, 0.01);
    EXPECT_EQ(cs.mode, hydraulics::ControlMode::kVelocity);
    hydraulics::ActuatorStep(p.hydraulics, &as, valve, no_load, pos, 0.01);
    hydraulics::IntegratePosition(p.hydraulics, as, &pos, 0.01);
  }
  return run;
}

// Five matched starts across the workspace.
std::vector<core::JointArray> Starts() {
  return {{0.45, 1.55, 3.2, 0.0},
          {0.60, 1.55, 3.0, DegToRad(30)},
          {0.35, 1.80, 3.4, DegToRad(-30)},
          {0.70, 1.60, 2.8, DegToRad(60)},
          {0.50, 1.65, 3.6, DegToRad(-60)}};
}

TEST_F(DlsTest, JointRatesAndCommandsRoundTripWithTheBucketFlip) {
  const core::JointArray q{0.5, 1.6, 3.0, 0.2};
  const core::AxisArray qd{0.1, -0.2, 0.3, -0.4};
  const core::AxisArray cmd = JointRatesToCommand(linkage, q, qd);
  const core::AxisArray back = CommandToJointRates(linkage, q, cmd);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(back[i], qd[i], 1e-12);
  // Opening the bucket (joint angle up) shortens its cylinder: a POSITIVE bucket command.
  EXPECT_GT(JointRatesToCommand(linkage, q, {0, 0, 0.1, 0})[core::kBucket], 0.0);
  // Raising the boom (angle up) lengthens its cylinder: a positive boom command; a larger
  // stick angle shortens the stick cylinder: negative.
  EXPECT_GT(JointRatesToCommand(linkage, q, {0.1, 0, 0, 0})[core::kBoom], 0.0);
  EXPECT_LT(JointRatesToCommand(linkage, q, {0, 0.1, 0, 0})[core::kStick], 0.0);
  EXPECT_DOUBLE_EQ(JointRatesToCommand(linkage, q, {0, 0, 0, 0.1})[core::kSwing], 0.1);
  // Commands reproduce the encoder rate through a finite difference of the linkage.
  const double h = 1e-6;
  const double dl = (linkage.CylinderFromJoint(core::kStick, q[1] + h) -
                     linkage.CylinderFromJoint(core::kStick, q[1] - h)) /
                    (2 * h);
  EXPECT_NEAR(JointRatesToCommand(linkage, q, {0, 1.0, 0, 0})[core::kStick], dl, 1e-6);
}

TEST_F(DlsTest, ScaleToLimitsKeepsDirection) {
  core::AxisArray v{0.07, -0.01, 0.0, 0.1};
  const core::AxisArray v0 = v;
  const double s = ScaleToLimits(limits, &v);
  EXPECT_NEAR(s, limits.speed_pos[0] / 0.07, 1e-12);
  for (std::size_t i = 0; i < 4; ++i) EXPECT_NEAR(v[i], s * v0[i], 1e-15);
  EXPECT_NEAR(v[0], limits.speed_pos[0], 1e-15);
  core::AxisArray small{0.001, 0.001, 0.001, 0.001};
  EXPECT_EQ(ScaleToLimits(limits, &small), 1.0);
}

TEST_F(DlsTest, CommandsAreLimitedLiftedAndStopped) {
  const DlsController dls(kin, linkage, limits, bounds, cfg);
  const core::MachineState s = StateOf(PosOf({0.5, 1.6, 3.2, 0.0}));
  // Far target: every axis within its direction's limit.
  core::Command c = dls.Step(s, s.tip_pos_m + Eigen::Vector3d(0.5, 0.3, 0.4), s.bucket_pitch_rad);
  for (std::size_t i = 0; i < 4; ++i) {
    const double lim = c.value[i] >= 0 ? limits.speed_pos[i] : limits.speed_neg[i];
    EXPECT_LE(std::abs(c.value[i]), lim * (1 + 1e-12));
  }
  // 1 cm away: the axes that move are out of the velocity-mode dead zone.
  c = dls.Step(s, s.tip_pos_m + Eigen::Vector3d(0.0, 0.0, 0.01), s.bucket_pitch_rad);
  int moving = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    if (c.value[i] == 0.0) continue;
    ++moving;
    const bool pos = c.value[i] > 0;
    const double a = std::abs(c.value[i]) / (pos ? limits.speed_pos[i] : limits.speed_neg[i]);
    EXPECT_GE(a, (pos ? limits.dead_zone_pos[i] : limits.dead_zone_neg[i]) - 1e-12) << i;
  }
  EXPECT_GT(moving, 0);
  // Without the compensation the same command sits inside the dead zone on some axis.
  DlsConfig nolift = cfg;
  nolift.dead_zone = "off";
  const core::Command raw = DlsController(kin, linkage, limits, bounds, nolift)
                                .Step(s, s.tip_pos_m + Eigen::Vector3d(0.0, 0.0, 0.01));
  bool inside = false;
  for (std::size_t i = 0; i < 4; ++i) {
    const bool pos = raw.value[i] > 0;
    const double a = std::abs(raw.value[i]) / (pos ? limits.speed_pos[i] : limits.speed_neg[i]);
    inside |= a > 0 && a < (pos ? limits.dead_zone_pos[i] : limits.dead_zone_neg[i]);
  }
  EXPECT_TRUE(inside);
  // Within the stop radius: zero.
  EXPECT_TRUE(dls.Step(s, s.tip_pos_m + Eigen::Vector3d(0.002, 0, 0)).IsZero());
}

TEST_F(DlsTest, StepDoesNotAllocate) {
  const DlsController dls(kin, linkage, limits, bounds, cfg);
  const core::MachineState s = StateOf(PosOf({0.5, 1.6, 3.2, 0.3}));
  const Eigen::Vector3d target = s.tip_pos_m + Eigen::Vector3d(0.05, -0.02, 0.07);
  const long before = g_allocations.load();
  double sum = 0;
  for (int k = 0; k < 100; ++k) sum += dls.Step(s, target, s.bucket_pitch_rad).value[0];
  EXPECT_EQ(g_allocations.load(), before);
  EXPECT_NE(sum, 0.0);
}

TEST_F(DlsTest, JointAtItsBoundIsNotDrivenFurther) {
  const DlsController dls(kin, linkage, limits, bounds, cfg);
  core::JointArray q{0.5, bounds.upper[core::kStick], 3.2, 0.0};
  // Reaching outward would extend the stick further: the others take over.
  const Eigen::Vector3d tip = kin.Tip(q);
  Eigen::Vector3d out = tip - kin.swing_axis();
  out.z() = 0;
  const core::AxisArray qd = dls.JointRates(q, tip + 0.05 * out.normalized(), std::nullopt);
  EXPECT_LE(qd[core::kStick], 0.0);
}

TEST_F(DlsTest, TenCentimetreMoveAt45DegUpKinematicPlant) {
  const DlsController dls(kin, linkage, limits, bounds, cfg);
  std::vector<double> times;
  for (const auto& q : Starts()) {
    for (double dir : {1.0, -1.0}) {
      const core::AxisArray pos = PosOf(q);
      const Eigen::Vector3d target = MoveTarget(StateOf(pos).tip_pos_m, dir);
      const Trial r = RunKinematic(*this, dls, pos, target, /*plant_dead_zone=*/true);
      ASSERT_TRUE(r.success) << "start " << q[0] << " " << q[1] << " dir " << dir;
      EXPECT_LT(r.time_s, 10.0);
      EXPECT_LE(r.final_error_m, 0.02);
      EXPECT_LT(r.pitch_change_deg, 5.0);
      if (dir > 0) times.push_back(r.time_s);
      std::printf("kinematic plant, dir %+.0f: %.2f s, error %.1f cm, pitch change %.2f deg\n", dir,
                  r.time_s, 100 * r.final_error_m, r.pitch_change_deg);
    }
  }
  const double mean = std::accumulate(times.begin(), times.end(), 0.0) / times.size();
  std::printf("kinematic plant: mean tracking time (outward-up) %.2f s (paper's DLS 1.93 s)\n",
              mean);
}

TEST_F(DlsTest, TenCentimetreMoveAt45DegUpHydraulicModel) {
  const DlsController dls(kin, linkage, limits, bounds, cfg);
  std::vector<double> times;
  for (const auto& q : Starts()) {
    const core::AxisArray pos = PosOf(q);
    const Eigen::Vector3d target = MoveTarget(StateOf(pos).tip_pos_m);
    const Trial r = RunHydraulic(*this, dls, pos, target);
    ASSERT_TRUE(r.success) << "start " << q[0] << " " << q[1];
    EXPECT_LT(r.time_s, 10.0);
    EXPECT_LT(r.pitch_change_deg, 5.0);
    times.push_back(r.time_s);
  }
  const double mean = std::accumulate(times.begin(), times.end(), 0.0) / times.size();
  double var = 0;
  for (double t : times) var += (t - mean) * (t - mean);
  std::printf(
      "hydraulic model: tracking time %.2f +- %.2f s over %zu starts (paper 1.93 +- 0.11)\n", mean,
      std::sqrt(var / (times.size() - 1)), times.size());
}

// Without dead-zone handling the hydraulic model crawls or stalls short of 2 cm: the
// compensation is what makes the last centimetres. Plain lifting to the edge helps less.
TEST_F(DlsTest, DeadZoneHandlingMatters) {
  const core::AxisArray pos = PosOf(Starts()[0]);
  const Eigen::Vector3d target = MoveTarget(StateOf(pos).tip_pos_m);
  double time[3];
  const char* modes[3] = {"compensate", "lift", "off"};
  for (int m = 0; m < 3; ++m) {
    DlsConfig c = cfg;
    c.dead_zone = modes[m];
    const Trial r =
        RunHydraulic(*this, DlsController(kin, linkage, limits, bounds, c), pos, target);
    time[m] = r.success ? r.time_s : 1e9;
    if (r.success)
      std::printf("dead_zone %s: reached 2 cm in %.2f s\n", modes[m], r.time_s);
    else
      std::printf("dead_zone %s: not within 2 cm after 30 s\n", modes[m]);
  }
  EXPECT_LT(time[0], time[1]);
  EXPECT_LT(time[1], time[2]);
}

}  // namespace
}  // namespace autodig::planning
