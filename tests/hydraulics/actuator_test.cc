// Tests for hydraulics/actuator.h: dead zone, speed limits per direction (with the bucket's
// sign flip), lag, load slowdown, end stops, non-finite inputs, no allocation.
#include "autodig/hydraulics/actuator.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <new>

#include "alloc_counter.h"

namespace autodig::hydraulics::testing {
std::atomic<std::size_t> g_allocations{0};
}  // namespace autodig::hydraulics::testing

void* operator new(std::size_t n) {
  ++autodig::hydraulics::testing::g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) {
  ++autodig::hydraulics::testing::g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }

namespace autodig::hydraulics {
namespace {

constexpr double kDt = 0.01;
const core::AxisArray kZero{0, 0, 0, 0};

core::AxisArray MidPositions(const HydraulicParams& p) {
  core::AxisArray x{};
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    x[i] = 0.5 * (p.axis[i].end_stop_min + p.axis[i].end_stop_max);
  return x;
}

// Runs a constant valve for `seconds` with the positions held mid-stroke; returns the state.
ActuatorState Hold(const HydraulicParams& p, const core::AxisArray& valve, double seconds,
                   const core::AxisArray& load = kZero) {
  ActuatorState s;
  const core::AxisArray x = MidPositions(p);
  for (int k = 0; k < int(std::lround(seconds / kDt)); ++k)
    ActuatorStep(p, &s, valve, load, x, kDt);
  return s;
}

TEST(ActuatorTest, InsideTheDeadZoneNothingMoves) {
  const HydraulicParams p;
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    for (double sign : {1.0, -1.0}) {
      const DirectionParams& d = p.axis[i].dir(sign > 0);
      core::AxisArray u{0, 0, 0, 0};
      u[i] = sign * d.dead_zone;  // at the edge: still closed
      EXPECT_EQ(Hold(p, u, 2.0).velocity[i], 0.0) << core::kAxisNames[i];
      u[i] = sign * (d.dead_zone + 0.01);  // just past it: moves
      EXPECT_NE(Hold(p, u, 2.0).velocity[i], 0.0) << core::kAxisNames[i];
    }
}

TEST(ActuatorTest, FullValveReachesTheSpeedLimitOfEachDirection) {
  const HydraulicParams p;
  // Paper's limits in mm/s, command direction (the larger one shortens each cylinder); the
  // bucket's positive command shortens.
  const double pos_mmps[] = {18.5, 35.7, 41.9};
  const double neg_mmps[] = {35.1, 44.4, 34.2};
  for (std::size_t i = 0; i < core::kNumCylinders; ++i) {
    core::AxisArray u{0, 0, 0, 0};
    u[i] = 1.0;
    EXPECT_NEAR(Hold(p, u, 3.0).velocity[i], kCommandToRate[i] * pos_mmps[i] * 1e-3, 1e-12);
    u[i] = -1.0;
    EXPECT_NEAR(Hold(p, u, 3.0).velocity[i], -kCommandToRate[i] * neg_mmps[i] * 1e-3, 1e-12);
  }
  // Bucket explicitly: +1 shortens the cylinder (negative encoder rate).
  EXPECT_LT(Hold(p, {0, 0, 1.0, 0}, 1.0).velocity[core::kBucket], 0.0);
  // The swing at full drive: 50 deg/s, what the firmware's feedforward is calibrated to (its
  // speed_limit, 0.34 rad/s, is the firmware's reference cap).
  EXPECT_NEAR(Hold(p, {0, 0, 0, 1.0}, 5.0).velocity[core::kSwing], 0.873, 1e-8);  // lag settled
  EXPECT_EQ(p[core::kSwing].positive.speed_limit, 0.34);
}

TEST(ActuatorTest, LinearBetweenDeadZoneAndFullValve) {
  const HydraulicParams p;
  const AxisHydraulicParams& stick = p[core::kStick];
  // Halfway between the dead-zone edge and 1 gives half the limit.
  const double u = 0.5 * (1.0 + stick.negative.dead_zone);
  EXPECT_NEAR(ValveToSpeed(stick, -u), -0.5 * stick.negative.speed_limit, 1e-15);
  EXPECT_EQ(ValveToSpeed(stick, 2.0), stick.positive.speed_limit);  // clamped
}

TEST(ActuatorTest, FirstOrderLagWithTheDirectionsTimeConstant) {
  const HydraulicParams p;
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    for (double sign : {1.0, -1.0}) {
      const DirectionParams& d = p.axis[i].dir(sign > 0);
      core::AxisArray u{0, 0, 0, 0};
      u[i] = sign;
      ActuatorState s;
      const core::AxisArray x = MidPositions(p);
      const int n = 10;
      for (int k = 0; k < n; ++k) ActuatorStep(p, &s, u, kZero, x, kDt);
      const double target = sign * kCommandToRate[i] * d.valve_speed();
      EXPECT_NEAR(s.velocity[i], target * (1.0 - std::exp(-n * kDt / d.lag_s)),
                  1e-12 * std::abs(target))
          << core::kAxisNames[i];
      EXPECT_EQ(s.target[i], target);
    }
}

TEST(ActuatorTest, LoadSlowsLikeSqrtOfRemainingForce) {
  const HydraulicParams p;
  const double vmax = p[core::kBoom].positive.speed_limit;
  EXPECT_NEAR(Hold(p, {1, 0, 0, 0}, 3.0, {0.75, 0, 0, 0}).velocity[0], 0.5 * vmax, 1e-12);
  EXPECT_EQ(Hold(p, {1, 0, 0, 0}, 3.0, {1.2, 0, 0, 0}).velocity[0], 0.0);  // stalled
  // An assisting load does not speed it up beyond the unloaded limit by default...
  EXPECT_NEAR(Hold(p, {1, 0, 0, 0}, 3.0, {-1.0, 0, 0, 0}).velocity[0], vmax, 1e-12);
  // ...unless allowed, then like sqrt(1 - f) up to the cap.
  HydraulicParams q = p;
  q[core::kBoom].assist_speedup_max = 1.3;
  EXPECT_NEAR(Hold(q, {1, 0, 0, 0}, 3.0, {-0.44, 0, 0, 0}).velocity[0], 1.2 * vmax, 1e-12);
  EXPECT_NEAR(Hold(q, {1, 0, 0, 0}, 3.0, {-3.0, 0, 0, 0}).velocity[0], 1.3 * vmax, 1e-12);
}

TEST(ActuatorTest, LoadFractionTakesTheOpposingComponent) {
  const HydraulicParams p;
  // Boom lengthening (+) against a force pushing it shorter.
  EXPECT_NEAR(LoadFraction(p, core::kBoom, 0.5, -900.0), 900.0 / 9000.0, 1e-15);
  EXPECT_NEAR(LoadFraction(p, core::kBoom, -0.5, -650.0), -650.0 / 6500.0, 1e-15);  // assists
  // Bucket + shortens: a force pushing toward lengthening opposes it.
  EXPECT_NEAR(LoadFraction(p, core::kBucket, 0.5, 300.0), 300.0 / 3000.0, 1e-15);
  EXPECT_NEAR(LoadFraction(p, core::kBucket, -0.5, -400.0), 400.0 / 4000.0, 1e-15);
  EXPECT_EQ(LoadFraction(p, core::kStick, 0.0, 5000.0), 0.0);
}

TEST(ActuatorTest, EndStopsBlockOnlyOutwardMotion) {
  const HydraulicParams p;
  core::AxisArray x = MidPositions(p);
  x[core::kStick] = p[core::kStick].end_stop_max;
  x[core::kBucket] = p[core::kBucket].end_stop_min;
  ActuatorState s;
  // Stick + lengthens into its max stop; bucket + shortens into its min stop.
  for (int k = 0; k < 100; ++k) ActuatorStep(p, &s, {0, 1, 1, 0}, kZero, x, kDt);
  EXPECT_EQ(s.velocity[core::kStick], 0.0);
  EXPECT_EQ(s.velocity[core::kBucket], 0.0);
  for (int k = 0; k < 100; ++k) ActuatorStep(p, &s, {0, -1, -1, 0}, kZero, x, kDt);
  EXPECT_LT(s.velocity[core::kStick], 0.0);
  EXPECT_GT(s.velocity[core::kBucket], 0.0);
  // A moving axis that reaches the limit is no longer driven: the valve's lag carries it a
  // little past (the firmware limiter zeroes the target, it does not brake), never beyond the
  // mechanical stop at the limit + overtravel, and it comes to rest.
  core::AxisArray y = MidPositions(p);
  ActuatorState m;
  for (int k = 0; k < 1000; ++k) {
    ActuatorStep(p, &m, {1, 1, 1, 1}, kZero, y, kDt);
    IntegratePosition(p, m, &y, kDt);
  }
  EXPECT_GT(y[core::kBoom], p[core::kBoom].end_stop_max);
  EXPECT_LE(y[core::kBoom], p[core::kBoom].end_stop_max + p[core::kBoom].overtravel);
  // Boom + at 18.5 mm/s with a 0.10-s lag coasts ~1.9 mm.
  EXPECT_NEAR(y[core::kBoom] - p[core::kBoom].end_stop_max, 0.0185 * 0.10, 0.0005);
  EXPECT_LT(y[core::kBucket], p[core::kBucket].end_stop_min);
  EXPECT_GE(y[core::kBucket], p[core::kBucket].end_stop_min - p[core::kBucket].overtravel);
  EXPECT_LT(std::abs(m.velocity[core::kBoom]), 1e-9);
  EXPECT_EQ(y[core::kSwing], p[core::kSwing].end_stop_max + p[core::kSwing].overtravel);
  // With no overtravel the stop is rigid at the limit.
  HydraulicParams rigid = p;
  rigid[core::kBoom].overtravel = 0.0;
  core::AxisArray z = MidPositions(p);
  ActuatorState r;
  for (int k = 0; k < 1000; ++k) {
    ActuatorStep(rigid, &r, {1, 0, 0, 0}, kZero, z, kDt);
    IntegratePosition(rigid, r, &z, kDt);
  }
  EXPECT_EQ(z[core::kBoom], p[core::kBoom].end_stop_max);
  EXPECT_EQ(r.velocity[core::kBoom], 0.0);
}

TEST(ActuatorTest, NonFiniteInputsCountAsZero) {
  const HydraulicParams p;
  const double nan = std::nan("");
  ActuatorState s = Hold(p, {nan, INFINITY, 0.5, 0.5}, 1.0, {0, 0, nan, 0});
  EXPECT_EQ(s.velocity[0], 0.0);
  EXPECT_EQ(s.velocity[1], 0.0);
  EXPECT_TRUE(std::isfinite(s.velocity[2]) && s.velocity[2] != 0.0);
}

TEST(ActuatorTest, AllocationCounterSeesAllocations) {
  // Guards the no-allocation tests below against a counter that never counts.
  testing::AllocationScope scope;
  int* p = new int[64];
  asm volatile("" : : "g"(p) : "memory");  // keep the allocation from being elided
  delete[] p;
  EXPECT_GE(scope.count(), 1u);
}

TEST(ActuatorTest, StepDoesNotAllocate) {
  const HydraulicParams p;
  ActuatorState s;
  core::AxisArray x = MidPositions(p);
  testing::AllocationScope scope;
  for (int k = 0; k < 1000; ++k) {
    ActuatorStep(p, &s, {0.5, -0.7, 0.9, 0.3}, {0.1, 0.2, -0.1, 0.0}, x, kDt);
    IntegratePosition(p, s, &x, kDt);
  }
  EXPECT_EQ(scope.count(), 0u);
}

}  // namespace
}  // namespace autodig::hydraulics
