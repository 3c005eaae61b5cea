// mission::PlanReferenceDig: a dig planned beyond the reach of its poses moves toward the swing
// axis until every pose is reachable (as an operator digs a little closer in), and says so.
#include "autodig/mission/reference_dig.h"

#include <gtest/gtest.h>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/planning/config.h"

namespace autodig::mission {
namespace {

class ReferenceDigPlanTest : public ::testing::Test {
 protected:
  ReferenceDigPlanTest()
      : machine_(hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml"))),
        linkage_(machine_.linkage),
        planner_(planning::DefaultPlannerConfig()),
        ik_(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage_, planner_.ik),
            planner_.ik) {}
  core::JointArray Start(const Eigen::Vector2d& xy) const {
    return PlanPreDigPose({xy.x(), xy.y(), -0.7}, ik_).q;
  }
  hydraulics::MachineParams machine_;
  hydraulics::Linkage linkage_;
  planning::PlannerConfig planner_;
  planning::IkSolver ik_;
};

TEST_F(ReferenceDigPlanTest, AReachableDigIsNotMoved) {
  const Eigen::Vector2d xy(1.15, 0.25);  // entry, drag, curl and lift all within reach
  const PlannedPath p = PlanReferenceDig({}, ik_, linkage_, xy, -0.7, Start(xy));
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_EQ(p.pulled_in_m, 0.0);
}

TEST_F(ReferenceDigPlanTest, ADigAtTheEdgeOfReachIsPulledInUntilReachable) {
  const Eigen::Vector2d xy(0.80, 1.06);  // radius ~1.32 m from the swing axis
  ReferenceDigConfig fixed_place;
  fixed_place.max_pull_in_m = 0.0;
  EXPECT_FALSE(PlanReferenceDig(fixed_place, ik_, linkage_, xy, -0.7, Start(xy)).ok);
  const PlannedPath p = PlanReferenceDig({}, ik_, linkage_, xy, -0.7, Start(xy));
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_GT(p.pulled_in_m, 0.0);
  EXPECT_LE(p.pulled_in_m, 0.30 + 1e-9);
  // Every pose reached; the entry moved radially inward by the reported distance.
  for (const PlannedPose& pose : p.poses) EXPECT_LT(pose.residual_m, 1e-3) << pose.label;
  const Eigen::Vector2d axis = core::Kinematics::Default().swing_axis().head<2>();
  const Eigen::Vector2d dir = (xy - axis).normalized();
  const Eigen::Vector2d entry = p.poses.front().tip.head<2>() - axis;
  EXPECT_NEAR(entry.normalized().dot(dir), 1.0, 1e-3);
}

TEST_F(ReferenceDigPlanTest, ADigTooCloseToTheMachineMovesOutward) {
  const Eigen::Vector2d xy(0.9, -0.15);  // the drag would end under the machine
  ReferenceDigConfig fixed_place;
  fixed_place.max_pull_in_m = 0.0;
  EXPECT_FALSE(PlanReferenceDig(fixed_place, ik_, linkage_, xy, -0.7, Start(xy)).ok);
  const PlannedPath p = PlanReferenceDig({}, ik_, linkage_, xy, -0.7, Start(xy));
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_LT(p.pulled_in_m, 0.0);
}

// An 18-cm-deep hole near the machine (the soak's failure, scoops 41 and 66): the full 0.30-m
// drag ends where the stick cannot curl the bucket to 165 deg, at any radial shift; a shorter
// drag reaches every pose. A dig that fits keeps the full drag.
TEST_F(ReferenceDigPlanTest, ADeepHoleNearTheMachineGetsAShorterDrag) {
  const Eigen::Vector2d xy(0.95, 0.127);
  const PlannedPath p = PlanReferenceDig({}, ik_, linkage_, xy, -0.88, Start(xy));
  ASSERT_TRUE(p.ok) << p.error;
  EXPECT_LT(p.drag_m, 0.30 - 1e-9);
  EXPECT_GT(p.drag_m, 0.0);
  for (const PlannedPose& pose : p.poses) EXPECT_LT(pose.residual_m, 1e-3) << pose.label;
  EXPECT_EQ(PlanReferenceDig({}, ik_, linkage_, xy, -0.80, Start(xy)).drag_m, 0.30);
}

TEST_F(ReferenceDigPlanTest, ADigFarOutOfReachFailsAndSaysHowFarItTried) {
  const Eigen::Vector2d xy(1.9, 1.3);
  const PlannedPath p = PlanReferenceDig({}, ik_, linkage_, xy, -0.7, Start({1.1, 0.6}));
  EXPECT_FALSE(p.ok);
  EXPECT_NE(p.error.find("moved radially"), std::string::npos) << p.error;
}

}  // namespace
}  // namespace autodig::mission
