// Tests planning/src/waypoints.cc and the pre-dig goal filters of planning/src/plan.cc.
#include "autodig/planning/waypoints.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/core/axes.h"
#include "autodig/planning/plan.h"

namespace autodig::planning {
namespace {

using core::DegToRad;
const Eigen::Vector2d kAxis(-0.06, 0.0);

Eigen::Vector3d AtAzimuth(double deg, double r, double z) {
  return FromCylindrical({r, DegToRad(deg), z}, kAxis);
}

TEST(SwingMidpoint, AveragesRadiusAndHeightAndBisectsAzimuth) {
  const Eigen::Vector3d m = SwingMidpoint(AtAzimuth(10, 1.0, -0.4), AtAzimuth(80, 1.4, 0.2), kAxis);
  const Cylindrical c = ToCylindrical(m, kAxis);
  EXPECT_NEAR(c.radius, 1.2, 1e-12);
  EXPECT_NEAR(c.z, -0.1, 1e-12);
  EXPECT_NEAR(c.azimuth, DegToRad(45), 1e-12);
}

TEST(SwingMidpoint, CrossesTheSeamTheShortWay) {
  // 170 deg -> -170 deg is a 20-deg move through 180 deg, not a 340-deg move through 0.
  Eigen::Vector3d m = SwingMidpoint(AtAzimuth(170, 1.0, 0.1), AtAzimuth(-170, 1.2, 0.3), kAxis);
  Cylindrical c = ToCylindrical(m, kAxis);
  EXPECT_NEAR(std::abs(c.azimuth), core::kPi, 1e-12);
  EXPECT_NEAR(c.radius, 1.1, 1e-12);
  EXPECT_NEAR(c.z, 0.2, 1e-12);
  EXPECT_LT(m.x(), kAxis.x() - 1.0);  // behind the swing axis, not in front
  // -175 deg -> 165 deg: shortest displacement -20 deg, midpoint 175 deg.
  m = SwingMidpoint(AtAzimuth(-175, 1.0, 0.0), AtAzimuth(165, 1.0, 0.0), kAxis);
  EXPECT_NEAR(ToCylindrical(m, kAxis).azimuth, DegToRad(175), 1e-12);
  // Symmetric: b -> a gives the same point.
  const Eigen::Vector3d m2 =
      SwingMidpoint(AtAzimuth(165, 1.0, 0.0), AtAzimuth(-175, 1.0, 0.0), kAxis);
  EXPECT_NEAR((m - m2).norm(), 0.0, 1e-12);
}

TEST(SwingMidpoint, WorksAboutAnOffsetAxisNotTheOrigin) {
  // Both points at radius 1 about the swing axis: the midpoint is too, about the origin it
  // is not.
  const Eigen::Vector3d m = SwingMidpoint(AtAzimuth(0, 1.0, 0), AtAzimuth(90, 1.0, 0), kAxis);
  EXPECT_NEAR((m.head<2>() - kAxis).norm(), 1.0, 1e-12);
  EXPECT_GT(std::abs(m.head<2>().norm() - 1.0), 1e-3);
}

TEST(Waypoints, ApproachHasThreePointsPitchAndTolerances) {
  const WaypointConfig cfg;
  const Eigen::Vector3d a = AtAzimuth(-90, 1.3, 0.1), b = AtAzimuth(10, 1.2, -0.3);
  const WaypointSet w = ApproachWaypoints(a, b, kAxis, cfg);
  ASSERT_EQ(w.points.size(), 3u);
  EXPECT_EQ(w.points[0], a);
  EXPECT_EQ(w.points[2], b);
  EXPECT_NEAR((w.points[1] - SwingMidpoint(a, b, kAxis)).norm(), 0.0, 1e-15);
  EXPECT_EQ(w.mode, TaskMode::kApproach);
  EXPECT_NEAR(w.target_pitch, DegToRad(70), 1e-12);
  EXPECT_DOUBLE_EQ(w.ToleranceFor(1), 0.40);
  EXPECT_DOUBLE_EQ(w.ToleranceFor(2), 0.25);
}

TEST(Waypoints, TransportRaisesTheMidpointToTheTargetHeight) {
  const WaypointConfig cfg;
  const Eigen::Vector3d unload(-0.2, -1.4, 0.1);
  // Mean height -0.2 is below the unloading height: raised to 0.1.
  WaypointSet w = TransportWaypoints(AtAzimuth(20, 1.1, -0.5), unload, kAxis, cfg);
  ASSERT_EQ(w.points.size(), 3u);
  EXPECT_NEAR(w.points[1].z(), 0.1, 1e-12);
  EXPECT_EQ(w.mode, TaskMode::kTransport);
  EXPECT_NEAR(w.target_pitch, core::kPi, 1e-12);
  // Radius and azimuth are still the midpoint rule's.
  const Cylindrical c = ToCylindrical(w.points[1], kAxis);
  const Cylindrical m = ToCylindrical(SwingMidpoint(w.points[0], unload, kAxis), kAxis);
  EXPECT_NEAR(c.radius, m.radius, 1e-12);
  EXPECT_NEAR(c.azimuth, m.azimuth, 1e-12);
  // Already above: kept (mean of 0.5 and 0.1).
  w = TransportWaypoints(AtAzimuth(20, 1.1, 0.5), unload, kAxis, cfg);
  EXPECT_NEAR(w.points[1].z(), 0.3, 1e-12);
  // Approach never raises.
  w = ApproachWaypoints(AtAzimuth(20, 1.1, -0.5), unload, kAxis, cfg);
  EXPECT_NEAR(w.points[1].z(), -0.2, 1e-12);
}

TEST(TaskModeNames, RoundTripAndReject) {
  EXPECT_EQ(ParseTaskMode(TaskModeName(TaskMode::kApproach)), TaskMode::kApproach);
  EXPECT_EQ(ParseTaskMode(TaskModeName(TaskMode::kTransport)), TaskMode::kTransport);
  EXPECT_THROW(ParseTaskMode("dig"), std::invalid_argument);
}

TEST(PreDigOffset, OfflineIsRadialAboutTheSwingAxisAndUp) {
  PreDigConfig cfg;
  cfg.mode = "offline";
  const Eigen::Vector3d g(1.1, 0.55, -0.7);
  const Eigen::Vector3d p = ApplyApproachOffset(g, kAxis, cfg);
  const Cylindrical cg = ToCylindrical(g, kAxis), cp = ToCylindrical(p, kAxis);
  EXPECT_NEAR(cp.radius - cg.radius, 0.2723, 1e-12);
  EXPECT_NEAR(cp.azimuth, cg.azimuth, 1e-12);
  EXPECT_NEAR(p.z() - g.z(), 0.5957, 1e-12);
}

TEST(PreDigOffset, PhysicalKeepsXyAndAddsZ) {
  const PreDigConfig cfg;  // physical by default
  const Eigen::Vector3d g(1.1, -0.35, -0.75);
  const Eigen::Vector3d p = ApplyApproachOffset(g, kAxis, cfg);
  EXPECT_EQ(p.head<2>(), g.head<2>());
  EXPECT_NEAR(p.z(), -0.15, 1e-12);
}

TEST(ExecutionFilters, PoolMarginMinXMaxZInOrder) {
  const PreDigConfig cfg;
  std::vector<std::string> applied;
  // Inside everything: untouched.
  Eigen::Vector3d p = ApplyExecutionFilters({1.1, 0.25, -0.3}, cfg, &applied);
  EXPECT_TRUE(applied.empty());
  EXPECT_EQ(p, Eigen::Vector3d(1.1, 0.25, -0.3));
  // x beyond the far pool edge, y within 0.15 m of the left edge, z too high.
  p = ApplyExecutionFilters({1.70, 1.30, -0.1}, cfg, &applied);
  EXPECT_NEAR(p.x(), 1.75 - 0.15, 1e-12);
  EXPECT_NEAR(p.y(), 1.35 - 0.15, 1e-12);
  EXPECT_NEAR(p.z(), -0.2, 1e-12);
  EXPECT_EQ(applied, (std::vector<std::string>{"pool_margin_x", "pool_margin_y", "max_z"}));
  // Near side: the pool margin takes x to 0.5, then X >= 0.9 to 0.9; y near the right edge.
  applied.clear();
  p = ApplyExecutionFilters({0.40, -0.80, -0.5}, cfg, &applied);
  EXPECT_NEAR(p.x(), 0.9, 1e-12);
  EXPECT_NEAR(p.y(), -0.85 + 0.15, 1e-12);
  EXPECT_EQ(applied, (std::vector<std::string>{"pool_margin_x", "pool_margin_y", "min_x"}));
  // Filters off: untouched.
  PreDigConfig off = cfg;
  off.apply_execution_filters = false;
  applied.clear();
  EXPECT_EQ(ApplyExecutionFilters({0.40, -0.80, -0.1}, off, &applied),
            Eigen::Vector3d(0.40, -0.80, -0.1));
  EXPECT_TRUE(applied.empty());
}

}  // namespace
}  // namespace autodig::planning
