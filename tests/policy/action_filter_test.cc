// Tests policy::ActionFilter (policy/tracker.h): clamping to [-1, 1], NaN and infinities to
// zero, first-order smoothing, and each axis scaled by its own command-direction speed limit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "autodig/policy/tracker.h"

namespace autodig::policy {
namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
constexpr float kInf = std::numeric_limits<float>::infinity();

// Every axis and direction a different limit, so that a swapped axis or direction shows.
ActionFilterConfig DistinctLimits(double smoothing) {
  ActionFilterConfig c;
  c.smoothing = smoothing;
  c.speed_limit_pos = {1.0, 2.0, 3.0, 4.0};
  c.speed_limit_neg = {10.0, 20.0, 30.0, 40.0};
  return c;
}

TEST(ActionFilterTest, EachAxisAndDirectionIsScaledByItsOwnLimit) {
  ActionFilter f(DistinctLimits(1.0));  // no smoothing
  const float a[4] = {0.5f, -0.5f, 0.25f, -0.25f};
  core::Command c = f.Apply(a);
  EXPECT_EQ(c.mode, core::CommandMode::kVelocity);
  EXPECT_DOUBLE_EQ(c.value[0], 0.5 * 1.0);     // boom, positive: pos limit
  EXPECT_DOUBLE_EQ(c.value[1], -0.5 * 20.0);   // stick, negative: neg limit
  EXPECT_DOUBLE_EQ(c.value[2], 0.25 * 3.0);    // bucket, positive
  EXPECT_DOUBLE_EQ(c.value[3], -0.25 * 40.0);  // swing, negative
  const float b[4] = {-0.5f, 0.5f, -0.25f, 0.25f};
  c = f.Apply(b);
  EXPECT_DOUBLE_EQ(c.value[0], -0.5 * 10.0);
  EXPECT_DOUBLE_EQ(c.value[1], 0.5 * 2.0);
  EXPECT_DOUBLE_EQ(c.value[2], -0.25 * 30.0);
  EXPECT_DOUBLE_EQ(c.value[3], 0.25 * 4.0);
  // Full actions reach exactly the limits.
  const float full_pos[4] = {1, 1, 1, 1}, full_neg[4] = {-1, -1, -1, -1};
  c = f.Apply(full_pos);
  for (int a = 0; a < 4; ++a) EXPECT_DOUBLE_EQ(c.value[a], f.config().speed_limit_pos[a]) << a;
  c = f.Apply(full_neg);
  for (int a = 0; a < 4; ++a) EXPECT_DOUBLE_EQ(c.value[a], -f.config().speed_limit_neg[a]) << a;
}

TEST(ActionFilterTest, DefaultLimitsAreTheTrainingMachinesPerDirection) {
  // The paper's speed limits (assets/machines/training.yaml): cylinders m/s; swing rad/s, the
  // firmware's reference cap.
  ActionFilter f;
  EXPECT_DOUBLE_EQ(f.config().smoothing, 0.6);
  const float pos[4] = {1, 1, 1, 1}, neg[4] = {-1, -1, -1, -1};
  core::Command c = f.Apply(pos);
  const double expect_pos[4] = {0.0185, 0.0357, 0.0419, 0.34};
  for (int a = 0; a < 4; ++a) EXPECT_DOUBLE_EQ(c.value[a], 0.6 * expect_pos[a]) << a;
  f.Reset();
  c = f.Apply(neg);
  const double expect_neg[4] = {0.0351, 0.0444, 0.0342, 0.34};
  for (int a = 0; a < 4; ++a) EXPECT_DOUBLE_EQ(c.value[a], -0.6 * expect_neg[a]) << a;
}

TEST(ActionFilterTest, SmoothingIsFirstOrderWithTheNewActionWeight) {
  ActionFilter f(DistinctLimits(0.6));
  const float a[4] = {1.0f, -1.0f, 0.5f, 0.0f};
  double expect[4] = {0, 0, 0, 0};
  for (int step = 0; step < 5; ++step) {
    core::Command c = f.Apply(a);
    for (int k = 0; k < 4; ++k) {
      expect[k] += 0.6 * (double(a[k]) - expect[k]);  // y += s (x - y)
      EXPECT_NEAR(f.filtered()[std::size_t(k)], expect[k], 1e-12) << "step " << step;
      const double limit = expect[k] >= 0 ? f.config().speed_limit_pos[std::size_t(k)]
                                          : f.config().speed_limit_neg[std::size_t(k)];
      EXPECT_NEAR(c.value[std::size_t(k)], expect[k] * limit, 1e-12) << "step " << step;
    }
  }
  // First steps by hand: 0.6, 0.84, 0.936 of a full action.
  ActionFilter g(DistinctLimits(0.6));
  const float one[4] = {1, 1, 1, 1};
  EXPECT_DOUBLE_EQ(g.Apply(one).value[0], 0.6);
  EXPECT_DOUBLE_EQ(g.Apply(one).value[0], 0.84);
  EXPECT_NEAR(g.Apply(one).value[0], 0.936, 1e-12);
  // Releasing and then reversing the action: the filter stays positive (its positive limit)
  // and then crosses zero (the negative limit applies from that step on).
  const float zero[4] = {0, 0, 0, 0}, minus[4] = {-1, -1, -1, -1};
  EXPECT_NEAR(g.Apply(zero).value[0], 0.936 * 0.4 * 1.0, 1e-12);                // +0.3744
  EXPECT_NEAR(g.Apply(minus).value[0], (0.3744 - 0.6 * 1.3744) * 10.0, 1e-12);  // -0.45024
  // Reset() forgets the history.
  g.Reset();
  for (double v : g.filtered()) EXPECT_EQ(v, 0.0);
  EXPECT_DOUBLE_EQ(g.Apply(one).value[0], 0.6);
}

TEST(ActionFilterTest, ActionsAreClampedToPlusMinusOne) {
  ActionFilter f(DistinctLimits(1.0));
  const float a[4] = {5.0f, -3.0f, 1.5f, -100.0f};
  core::Command c = f.Apply(a);
  EXPECT_DOUBLE_EQ(c.value[0], 1.0);
  EXPECT_DOUBLE_EQ(c.value[1], -20.0);
  EXPECT_DOUBLE_EQ(c.value[2], 3.0);
  EXPECT_DOUBLE_EQ(c.value[3], -40.0);
  for (double v : f.filtered()) EXPECT_LE(std::abs(v), 1.0);
  // With smoothing the clamp comes first: 0.6 of a full action, not of 5.
  ActionFilter g(DistinctLimits(0.6));
  EXPECT_DOUBLE_EQ(g.Apply(a).value[0], 0.6);
}

TEST(ActionFilterTest, NonFiniteActionsCountAsZero) {
  ActionFilter f(DistinctLimits(1.0));
  const float nan[4] = {kNaN, kNaN, kNaN, kNaN};
  core::Command c = f.Apply(nan);
  EXPECT_TRUE(c.IsZero());
  // Infinities are not clamped to full speed: they are zero too.
  const float inf[4] = {kInf, -kInf, kInf, -kInf};
  EXPECT_TRUE(f.Apply(inf).IsZero());
  // Mixed: only the non-finite axes are zeroed.
  const float mixed[4] = {0.5f, kNaN, -0.5f, kInf};
  c = f.Apply(mixed);
  EXPECT_DOUBLE_EQ(c.value[0], 0.5);
  EXPECT_EQ(c.value[1], 0.0);
  EXPECT_DOUBLE_EQ(c.value[2], -15.0);
  EXPECT_EQ(c.value[3], 0.0);
  // With smoothing a NaN decays the filter toward zero; it does not poison it.
  ActionFilter g(DistinctLimits(0.6));
  const float one[4] = {1, 1, 1, 1};
  g.Apply(one);
  c = g.Apply(nan);
  for (int a = 0; a < 4; ++a) {
    EXPECT_NEAR(g.filtered()[std::size_t(a)], 0.6 * 0.4, 1e-12) << a;
    EXPECT_TRUE(std::isfinite(c.value[std::size_t(a)])) << a;
  }
}

TEST(ActionFilterTest, ZeroActionGivesExactlyZero) {
  ActionFilter f;
  const float zero[4] = {0, 0, 0, 0};
  EXPECT_TRUE(f.Apply(zero).IsZero());
}

}  // namespace
}  // namespace autodig::policy
