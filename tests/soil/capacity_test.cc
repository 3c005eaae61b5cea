// Tests sim/soil/src/capacity.cc: retention by pitch against hand-computed polygon areas.
#include "autodig/soil/capacity.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/soil/params.h"

namespace autodig::soil {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

BucketProfile Default() { return BucketProfile{{0.20, 0.12, 0.0}, {0.0, 0.10, 0.0}}; }

TEST(Capacity, StruckAreaIsTheTriangle) { EXPECT_NEAR(Default().Area(), 0.01, 1e-15); }

TEST(Capacity, LevelMouthHoldsStruckPlusHeapTriangle) {
  // Mouth level and up (theta = -90 deg): triangle 0.01 m^2 + 45-deg heap over the 0.2 m mouth
  // (height 0.1 m): 0.01 m^2.
  const auto s = Default().Retained(-90 * kDeg, 45 * kDeg);
  EXPECT_NEAR(s.area, 0.02, 2e-7);  // midpoint-rule residual measured ~1e-8
  // Heap angle 30 deg: heap height 0.1 tan 30.
  EXPECT_NEAR(Default().Retained(-90 * kDeg, 30 * kDeg).area, 0.01 + 0.01 * std::tan(30 * kDeg),
              2e-7);
  // Centroid: triangle centroid (0.1067, 0.0333) weighted with the heap (0.1, -0.0333).
  EXPECT_NEAR(s.centroid[0], 0.5 * (0.32 / 3 + 0.1), 1e-4);
  EXPECT_NEAR(s.centroid[1], 0.0, 1e-4);
}

TEST(Capacity, TiltedByTheHeapAngleHoldsTheStruckVolume) {
  // Tilting the level mouth by exactly the heap angle makes the surface from the lower lip run
  // along the mouth: the retained section is the cavity itself.
  EXPECT_NEAR(Default().Retained(-45 * kDeg, 45 * kDeg).area, 0.01, 2e-7);
  EXPECT_NEAR(Default().Retained(-135 * kDeg, 45 * kDeg).area, 0.01, 2e-7);
}

TEST(Capacity, TeethDownHoldsTheWedgeBelowTheLipLine) {
  // theta = 180 deg: teeth straight down, mouth vertical. Hand clip (see design): triangle
  // T(0,-0.2), B(0.1,-0.12), P(0.0909,-0.1091) in (s, h): area = 0.02 * 0.0909 / 2.
  EXPECT_NEAR(Default().Retained(kPi, 45 * kDeg).area, 0.5 * 0.02 * (0.1 / 1.1), 2e-7);
}

TEST(Capacity, InvertedHoldsNothing) {
  EXPECT_EQ(Default().Retained(90 * kDeg, 45 * kDeg).area, 0.0);
  EXPECT_EQ(Default().Retained(60 * kDeg, 45 * kDeg).area, 0.0);
}

TEST(Capacity, TableIsContinuousAndRated) {
  const CapacityTable t(Default(), 0.25, 45 * kDeg);
  EXPECT_NEAR(t.MaxVolume(), 0.25 * 0.02, 0.25 * 0.02 * 0.01);  // heaped 5.0 L
  EXPECT_NEAR(t.MaxTheta(), -90 * kDeg, 3 * kDeg);
  EXPECT_NEAR(t.Volume(-90 * kDeg), 0.005, 1e-6);
  // 1500 kg/m^3: a full heaped scoop of 7-8 kg, as the scaled machine's.
  EXPECT_GE(t.MaxVolume() * 1500, 7.0);
  EXPECT_LE(t.MaxVolume() * 1500, 8.0);
  double worst = 0;
  for (int i = 0; i < 3600; ++i) {
    const double a = -kPi + i * (2 * kPi / 3600);
    worst = std::max(worst, std::abs(t.Volume(a + 0.1 * kDeg) - t.Volume(a)));
  }
  EXPECT_LT(worst, 0.01 * t.MaxVolume());  // no jumps: < 1% per 0.1 deg
  EXPECT_EQ(t.Volume(90 * kDeg), 0.0);
  // Wrapping.
  EXPECT_NEAR(t.Volume(-90 * kDeg + 2 * kPi), t.Volume(-90 * kDeg), 1e-12);
}

// The shipped profile (params.h, assets/soil/default.yaml) against the real machine: its
// calibrated linkage curls the bucket to kinematic pitch 115-135 deg over the pile (theta =
// pitch + 90 deg), and it carries ~7 kg per scoop, so the heaped load must stand there.
TEST(Capacity, ShippedProfileHoldsTheHeapAtTheRealCarryPitch) {
  const BucketParams b;
  ASSERT_GE(b.profile_x.size(), 3u);
  EXPECT_EQ(b.profile_x[0], 0.20);  // teeth at the URDF tool tip
  EXPECT_EQ(b.profile_z[0], 0.0);
  const CapacityTable t(BucketProfile{b.profile_x, b.profile_z}, b.width, b.heap_angle_deg * kDeg);
  auto kg_at_pitch = [&](double pitch_deg) { return 1500 * t.Volume((pitch_deg + 90) * kDeg); };
  EXPECT_NEAR(t.MaxVolume() * 1500, 7.5, 0.1);       // heaped (1:1), ~5 L
  EXPECT_NEAR(t.MaxTheta(), -135 * kDeg, 1 * kDeg);  // level mouth: theta = 135 + 90 - 360 deg
  EXPECT_GE(kg_at_pitch(130), 7.3);
  EXPECT_GE(kg_at_pitch(140), 7.3);  // the runtime's full-curl test pose
  EXPECT_GE(kg_at_pitch(115), 6.5);
  EXPECT_EQ(kg_at_pitch(45), 0.0);  // opened for the dump it holds nothing
}

}  // namespace
}  // namespace autodig::soil
