// mission::Scheduler on the kinematic test double (with a 1-period acknowledgment latency): the
// order of the cycle's stages, the handoff between each, a dig skill in joystick semantics in
// place of the built-in digs, weighing, and a run that stops cleanly when selection finds
// nothing. The simulated site is covered end to end by the CLI tests (tests/apps).
#include "autodig/mission/scheduler.h"

#include <gtest/gtest.h>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "fake_machine.h"

namespace autodig::mission {
namespace {

// Pushes the boom for a fixed number of periods, then says it is done.
class PushSkill : public DigSkill {
 public:
  explicit PushSkill(int steps) : steps_(steps) {}
  const char* name() const override { return "push_skill"; }
  void Start(const core::MachineState&) override {
    ++starts;
    n_ = 0;
  }
  core::Command Step(const core::MachineState&) override {
    ++n_;
    core::Command c = core::Command::Zero(core::CommandMode::kNormalized);
    c.value[core::kBoom] = 0.5;
    return c;
  }
  bool done() const override { return n_ >= steps_; }
  int max_steps() const override { return 130; }
  int starts = 0;

 private:
  int steps_, n_ = 0;
};

class SchedulerTest : public ::testing::Test {
 protected:
  SchedulerTest()
      : params_(hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"))),
        linkage_(params_.linkage),
        planner_(planning::DefaultPlannerConfig()),
        ik_(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage_, planner_.ik),
            planner_.ik),
        machine_(linkage_) {
    machine_.ack_latency = 1;
    planner_.pre_dig.max_clip_distance_m = 3.0;
    // A flat, fully observed pile at Z -0.7.
    map_ = perception::ElevationMap::Empty(perception::GridGeometry{}, -1.0);
    for (int i = 0; i < map_.grid.size(); ++i) {
      map_.valid[i] = 1;
      map_.surface[i] = -0.7;
    }
    io_.observe = [this](perception::ElevationMap* m, double* t) {
      for (int k = 0; k < 3; ++k) machine_.Cycle();
      core::MachineState s;
      machine_.Read(&s);
      *t = s.stamp_s;
      *m = observe_empty_ ? perception::ElevationMap::Empty(map_.grid, -1.0) : map_;
      return true;
    };
    io_.weigh = [this] { return 6.0 + double(++weighed_); };
    io_.empty_and_tare = [this] { ++tared_; };
    io_.on_stage = [this](int scoop, const std::string& stage) {
      stages_.push_back(std::to_string(scoop) + ":" + stage);
    };
    cfg_.cycle.carry.dump_pivot_xyz = {-0.15, -0.80, -0.05};
  }

  hydraulics::MachineParams params_;
  hydraulics::Linkage linkage_;
  planning::PlannerConfig planner_;
  planning::IkSolver ik_;
  testing::FakeMachine machine_;
  perception::ElevationMap map_;
  MissionIo io_;
  SchedulerConfig cfg_;
  bool observe_empty_ = false;
  int weighed_ = 0, tared_ = 0;
  std::vector<std::string> stages_;
};

TEST_F(SchedulerTest, RunsEveryStageInOrderWithConfirmedHandoffs) {
  MotionInterface motion(&machine_, params_);
  CatalogTargets catalog({{1.1, 0.25}, {1.1, -0.05}});
  cfg_.scoops = 2;
  Scheduler scheduler(&motion, params_, ik_, planner_, &catalog, nullptr, cfg_);
  PushSkill skill(10);
  scheduler.set_dig_skill(&skill);
  const MissionReport rep = scheduler.Run(io_);
  ASSERT_TRUE(rep.ok) << rep.error;
  ASSERT_EQ(rep.scoops.size(), 2u);
  EXPECT_EQ(skill.starts, 2);
  EXPECT_EQ(tared_, 2);
  // The scale is read twice a scoop: before the dump (what fell in on the way) and after it.
  EXPECT_EQ(weighed_, 4);
  EXPECT_DOUBLE_EQ(rep.scoops[0].scale_before_dump_kg, 7.0);
  EXPECT_DOUBLE_EQ(rep.scoops[0].payload_kg, 8.0);
  EXPECT_DOUBLE_EQ(rep.scoops[1].scale_before_dump_kg, 9.0);
  EXPECT_DOUBLE_EQ(rep.total_kg, 8.0 + 10.0);
  const std::vector<std::string> expected{"1:select",    "1:approach", "1:dig",      "1:transport",
                                          "1:dump",      "2:select",   "2:approach", "2:dig",
                                          "2:transport", "2:dump"};
  EXPECT_EQ(stages_, expected);
  for (int i = 0; i < 2; ++i) {
    const ScoopReport& r = rep.scoops[i];
    EXPECT_TRUE(r.ok) << r.error;
    EXPECT_TRUE(r.failed_stage.empty()) << r.failed_stage;
    EXPECT_NEAR(r.target.y(), i == 0 ? 0.25 : -0.05, 1e-12);
    EXPECT_NEAR(r.target.z(), -0.7, 1e-12);
    EXPECT_GE(r.maps, 1);
    EXPECT_NEAR((r.dig_xy - Eigen::Vector2d(1.1, i == 0 ? 0.25 : -0.05)).norm(), 0.0, 1e-9);
    EXPECT_NEAR(r.dig_s, 10 * machine_.control_period_s(), 2 * machine_.control_period_s());
    // positioner -> push_skill -> carry -> fixed_dump -> release, each acknowledged.
    ASSERT_EQ(r.handoffs.size(), 5u);
    const char* owners[5] = {"positioner", "push_skill", "carry", "fixed_dump", ""};
    for (int k = 0; k < 5; ++k) {
      EXPECT_EQ(r.handoffs[k].to, owners[k]) << k;
      EXPECT_TRUE(r.handoffs[k].ok) << r.handoffs[k].error;
    }
    EXPECT_EQ(r.handoffs[1].to_mode, core::CommandMode::kNormalized);
    EXPECT_EQ(r.handoffs[2].to_mode, core::CommandMode::kVelocity);
    // Latency 1: claim ack and first-nonzero ack one period each.
    EXPECT_NEAR(r.handoffs[1].handoff_s(), 2 * machine_.control_period_s(), 1e-9);
  }
  // Nothing nonzero reached the wire before the claim of its own mode.
  core::CommandMode claimed = core::CommandMode::kVelocity;
  bool any_claim = false;
  for (const auto& f : machine_.wire) {
    if (f.claim) {
      claimed = f.cmd.mode;
      any_claim = true;
      continue;
    }
    if (!f.cmd.IsZero()) {
      EXPECT_TRUE(any_claim);
      EXPECT_EQ(f.cmd.mode, claimed);
    }
  }
}

TEST_F(SchedulerTest, NoTargetEndsTheRunCleanly) {
  MotionInterface motion(&machine_, params_);
  perception::TemporalTargetSelector selector;
  cfg_.scoops = 3;
  cfg_.selection_timeout_s = 1.0;
  cfg_.selection_retry_s = 0.5;
  observe_empty_ = true;
  Scheduler scheduler(&motion, params_, ik_, planner_, &selector, nullptr, cfg_);
  const MissionReport rep = scheduler.Run(io_);
  EXPECT_FALSE(rep.ok);
  ASSERT_EQ(rep.scoops.size(), 1u);
  EXPECT_FALSE(rep.scoops[0].target_found);
  EXPECT_EQ(rep.scoops[0].failed_stage, "select");
  EXPECT_NE(rep.error.find("no confirmed target"), std::string::npos) << rep.error;
  // 1.0 s + the 0.5-s retry of maps at 0.15 s.
  EXPECT_NEAR(rep.scoops[0].selection_s, 1.5, 0.35);
  EXPECT_EQ(weighed_, 0);
  EXPECT_FALSE(motion.owned());
}

TEST(CatalogTargetsTest, EachResetMovesToTheNextTargetWithTheMapsSurface) {
  perception::ElevationMap map = perception::ElevationMap::Empty(perception::GridGeometry{}, -1.0);
  CatalogTargets c({{1.1, 0.55}, {1.1, 0.25}});
  int ix, iy;
  ASSERT_TRUE(map.grid.CellOf(1.1, 0.25, &ix, &iy));
  map.valid[map.grid.Index(ix, iy)] = 1;
  map.surface[map.grid.Index(ix, iy)] = -0.66;
  c.Reset();
  EXPECT_FALSE(c.Update(map).has_value());  // nothing valid near (1.1, 0.55)
  c.Reset();
  const auto t = c.Update(map);
  ASSERT_TRUE(t.has_value());
  EXPECT_NEAR(t->position.z(), -0.66, 1e-12);
  c.Reset();
  EXPECT_EQ(c.index(), 0);  // wraps around
  EXPECT_THROW(CatalogTargets({}), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::mission
