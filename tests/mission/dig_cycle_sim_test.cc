// mission::RunDigCycle on the real sim::SimMachine digging the soil pile (sim::SoilSim): the
// reference dig and Fixed Dig from the same pre-dig pose on fresh reset piles, carried to the
// truck, Fixed Dump, weighed on the scale. Each cycle is ~40 s of machine time, < 1 s wall.
#include <gtest/gtest.h>

#include <cmath>

#include "autodig/core/files.h"
#include "autodig/mission/dig_cycle.h"
#include "autodig/planning/config.h"
#include "autodig/sim/soil_world.h"

namespace autodig::mission {
namespace {

struct Outcome {
  DigCycleResult cycle;
  double truck_before_dump = 0, fill_before_dump = 0, fill_after_dump = 0, truck_after_dump = 0;
  double scale = 0, mass_balance_error = 0, deepest_cut = 0;
  double cut_x = 0, cut_y = 0;  // where the surface dropped most
  double period = 0;            // control period of the machine [s]
};

class DigCycleSimTest : public ::testing::Test {
 protected:
  DigCycleSimTest()
      : machine_(hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"))),
        soil_(soil::LoadSoilParams(core::AssetPath("soil/default.yaml"))),
        linkage_(machine_.linkage),
        planner_(planning::DefaultPlannerConfig()),
        ik_(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage_, planner_.ik),
            planner_.ik) {
    sim::InstallMujocoHandlers();
    // Dump pose as `autodig soil demo` sets it: pivot 5 cm beyond the bed centre, 0.17 m above
    // the rim.
    const Eigen::Vector2d axis = core::Kinematics::Default().swing_axis().head<2>();
    const Eigen::Vector2d c(soil_.truck.center_x, soil_.truck.center_y);
    const Eigen::Vector2d p = c + 0.05 * (c - axis).normalized();
    cfg_.carry.dump_pivot_xyz = {p.x(), p.y(), soil_.truck.rim_z + 0.17};
  }

  Outcome Run(DigMethod method, std::uint64_t seed, double level_height = -1) {
    soil::SoilParams sp = soil_;
    if (level_height >= 0) sp.reset.level_height = level_height;
    sim::SoilSim sim(sim::SimWorld::Default(), machine_, sp);
    const long warnings0 = sim::MujocoWarningCount();
    sim.ResetLevel(seed);
    std::vector<float> before, after;
    sim.soil().HeightImage(&before);
    const double zs = sim.soil().HeightAt(target_.x(), target_.y());
    const PreDigPose pre = PlanPreDigPose({target_.x(), target_.y(), zs}, ik_);
    EXPECT_TRUE(pre.ok) << pre.reason;
    sim.machine().ResetJoints(pre.q);
    Outcome o;
    o.period = sim.machine().control_period_s();
    o.cycle =
        RunDigCycle(&sim.machine(), method, cfg_, machine_, ik_, target_, zs,
                    [&](const std::string& phase, bool begin) {
                      if (phase != "dump") return;
                      (begin ? o.fill_before_dump : o.fill_after_dump) = sim.soil().FillMass();
                      (begin ? o.truck_before_dump : o.truck_after_dump) = sim.soil().TruckMass();
                    });
    o.scale = sim.soil().ScaleReading();
    o.mass_balance_error = sim.soil().MassBalanceError();
    sim.soil().HeightImage(&after);
    const auto& t = sim.soil().terrain();
    for (int i = 0; i < t.size(); ++i) {
      if (before[i] - after[i] > o.deepest_cut) {
        o.deepest_cut = before[i] - after[i];
        o.cut_x = t.CellX(i % t.nx());
        o.cut_y = t.CellY(i / t.nx());
      }
    }
    EXPECT_EQ(sim::MujocoWarningCount(), warnings0);
    EXPECT_EQ(sim::DataWarnings(sim.data()), "");
    return o;
  }

  hydraulics::MachineParams machine_;
  soil::SoilParams soil_;
  hydraulics::Linkage linkage_;
  planning::PlannerConfig planner_;
  planning::IkSolver ik_;
  DigCycleConfig cfg_;
  Eigen::Vector2d target_{1.1, 0.25};
};

// Everything a weighed cycle must satisfy, whichever dig ran; `cut`: the dig reached the soil.
void CheckWeighedCycle(const Outcome& o, double heaped_kg, bool cut = true) {
  ASSERT_TRUE(o.cycle.ok) << o.cycle.error;
  EXPECT_EQ(o.cycle.follower_timeouts, 0);
  for (const auto& st : o.cycle.dig_stages) EXPECT_FALSE(st.timed_out) << st.name;
  // Mass: exact integer bookkeeping; the brief's bound is 0.1 %.
  EXPECT_LT(o.mass_balance_error, 1e-3);
  // The dump empties the bucket, and all of it lands in the truck.
  EXPECT_LT(o.fill_after_dump, 0.01);
  EXPECT_NEAR(o.truck_after_dump - o.truck_before_dump, o.fill_before_dump - o.fill_after_dump,
              1e-9);
  // The scale shows the dumped mass within 0.05 kg (its division; soil that fell into the
  // truck during the carry counts too, as on a real scale).
  EXPECT_NEAR(o.scale, o.fill_before_dump - o.fill_after_dump, 0.05 + o.truck_before_dump);
  EXPECT_NEAR(o.scale, o.truck_after_dump, 0.025 + 1e-9);
  // No more than the heaped capacity.
  EXPECT_LE(o.scale, heaped_kg + 0.05);
  if (!cut) {
    EXPECT_LT(o.deepest_cut, 0.005);
    EXPECT_EQ(o.scale, 0.0);
  } else {
    EXPECT_GT(o.scale, 0.0);
    // The dig reshaped the pile where the bucket passed: a pit several cm deep in the bucket's
    // vertical plane through the target (about the swing axis; Fixed Dig digs at its own
    // absolute radius, ~0.3 m inside the target's), within half the bucket width of it.
    EXPECT_GT(o.deepest_cut, 0.06);  // measured 0.071-0.082 m over the tests here
    const Eigen::Vector2d axis = core::Kinematics::Default().swing_axis().head<2>();
    const double yaw_target = std::atan2(0.25 - axis.y(), 1.1 - axis.x());
    const double r_cut = std::hypot(o.cut_x - axis.x(), o.cut_y - axis.y());
    const double yaw_cut = std::atan2(o.cut_y - axis.y(), o.cut_x - axis.x());
    EXPECT_LT(std::abs(yaw_cut - yaw_target) * r_cut, 0.125 + 0.025);
    EXPECT_GT(r_cut, 0.6);
  }
  // Every phase change went through the motion interface as a handoff: the dig owner's claim
  // (the machine was inactive: no terminal zero), dig -> carry, carry -> dump, the dump's
  // release.
  const auto& h = o.cycle.handoffs;
  ASSERT_EQ(h.size(), 4u);
  for (const HandoffReport& r : h) EXPECT_TRUE(r.ok) << r.to << ": " << r.error;
  EXPECT_FALSE(h[0].terminal_zero);
  EXPECT_TRUE(std::isfinite(h[0].claim_ack.machine_s));
  EXPECT_EQ(h[1].from, h[0].to);
  EXPECT_EQ(h[1].to, "carry");
  EXPECT_EQ(h[2].from, "carry");
  EXPECT_EQ(h[2].to, "fixed_dump");
  EXPECT_EQ(h[3].from, "fixed_dump");
  EXPECT_TRUE(h[3].to.empty());
  EXPECT_TRUE(h[3].zero_ack.seen());
  for (int i : {1, 2}) {
    SCOPED_TRACE(h[i].to);
    ASSERT_TRUE(h[i].complete());
    // SimMachine acknowledges a command in the period it is written: terminal zero, claim and
    // first nonzero take one period each, so a handoff is two periods plus any zeros the new
    // owner sends first (measured: 0.10 s for both).
    EXPECT_TRUE(std::isfinite(h[i].handoff_s()));
    EXPECT_GE(h[i].handoff_s(), 2 * o.period - 1e-9);
    EXPECT_LT(h[i].handoff_s(), 0.5);
    EXPECT_NEAR(h[i].claim_ack.machine_s - h[i].zero_ack.machine_s, o.period, 1e-9);
    EXPECT_TRUE(std::isfinite(h[i].handoff_monotonic_s()));
    EXPECT_GE(h[i].handoff_monotonic_s(), 0.0);
  }
}

TEST_F(DigCycleSimTest, ReferenceDigFillsTheBucketAndTheScaleWeighsIt) {
  const Outcome o = Run(DigMethod::kReferenceDig, 1);
  CheckWeighedCycle(o, 7.5);
  // A competent dig fills the bucket (measured 6.76 kg after the dig, heaped capacity 7.5 kg);
  // the carry to the truck loses part of it, because near the unloading point the real
  // machine's bucket curls to at most ~115 deg of pitch (measured 4.65 kg on the scale).
  EXPECT_GT(o.fill_before_dump + o.truck_before_dump, 4.0);
  EXPECT_GT(o.scale, 4.0);
}

// Fixed Dig as the runtime runs it (normalized set-points): on the real machine's maps its
// entry leaves the teeth ~10 cm above the paper's nominal 0.30-m pile (surface at Z -0.70), and
// its curl keeps them above it: it completes all three stages and collects nothing. That the
// paper's Fixed Dig collected 2.68 kg says the real surface sits higher in fk_root than this
// scene's (the pool floor's height is not published).
TEST_F(DigCycleSimTest, FixedDigOnTheNominalPileCompletesAboveTheSurface) {
  const Outcome o = Run(DigMethod::kFixedDig, 1);
  CheckWeighedCycle(o, 7.5, /*cut=*/false);
  ASSERT_EQ(o.cycle.dig_stages.size(), 3u);
}

// A pile 0.40 m above the floor brings the surface to Fixed Dig's entry: it cuts and fills the
// bucket (measured 7.0 kg weighed), where on the nominal pile it collects nothing. The reference
// dig follows the surface wherever it is and weighs 5.7 kg here: its 165-deg curl lies past the
// bucket's retention optimum (135 deg, SoilParams' profile), so it spills before the carry.
// (With the earlier profile, level at 180 deg, the order was the other way: 4.40 vs 3.70 kg.)
TEST_F(DigCycleSimTest, OnAHigherPileBothDigSkillsCutAndFill) {
  const Outcome ref = Run(DigMethod::kReferenceDig, 1, 0.40);
  const Outcome fix = Run(DigMethod::kFixedDig, 1, 0.40);
  const Outcome nominal = Run(DigMethod::kFixedDig, 1);
  CheckWeighedCycle(ref, 7.5);
  CheckWeighedCycle(fix, 7.5);
  EXPECT_GT(fix.scale, 5.6);  // measured 7.0 kg
  EXPECT_GT(ref.scale, 4.5);  // measured 5.7 kg
  EXPECT_GT(fix.scale, nominal.scale + 5.0);
}

TEST_F(DigCycleSimTest, RepeatedRunsAreDeterministic) {
  const Outcome a = Run(DigMethod::kFixedDig, 3), b = Run(DigMethod::kFixedDig, 3);
  EXPECT_EQ(a.scale, b.scale);
  EXPECT_EQ(a.truck_after_dump, b.truck_after_dump);
  EXPECT_EQ(a.cycle.dig_s, b.cycle.dig_s);
}

}  // namespace
}  // namespace autodig::mission
