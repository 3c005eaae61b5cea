#include "autodig/core/axes.h"

#include <gtest/gtest.h>

namespace autodig::core {
namespace {

TEST(AxesTest, WrapAngleMapsIntoHalfOpenInterval) {
  EXPECT_DOUBLE_EQ(WrapAngle(kPi), kPi);
  EXPECT_DOUBLE_EQ(WrapAngle(-kPi), kPi);
  EXPECT_NEAR(WrapAngle(3 * kPi / 2), -kPi / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-5.0), -5.0 + 2 * kPi, 1e-12);
}

TEST(AxesTest, AngleDiffTakesTheShortWayAcrossTheSeam) {
  EXPECT_NEAR(AngleDiff(DegToRad(179), DegToRad(-179)), DegToRad(-2), 1e-12);
  EXPECT_NEAR(AngleDiff(DegToRad(-179), DegToRad(179)), DegToRad(2), 1e-12);
}

TEST(AxesTest, AxisOrderIsBoomStickBucketSwing) {
  EXPECT_EQ(kAxisNames[kBoom], "boom");
  EXPECT_EQ(kAxisNames[kStick], "stick");
  EXPECT_EQ(kAxisNames[kBucket], "bucket");
  EXPECT_EQ(kAxisNames[kSwing], "swing");
}

}  // namespace
}  // namespace autodig::core
