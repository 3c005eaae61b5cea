// Tests for hydraulics/linkage.h: cylinder <-> joint maps of boom, stick (triangles) and bucket
// (four-bar), both directions, the Jacobian, ranges and sign conventions.
#include "autodig/hydraulics/linkage.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace autodig::hydraulics {
namespace {

using core::Axis;
constexpr Axis kCyl[] = {core::kBoom, core::kStick, core::kBucket};
constexpr int kN = 2000;

TEST(LinkageTest, CylinderJointCylinderRoundTripOverWholeStroke) {
  const Linkage l{LinkageParams{}};
  for (Axis a : kCyl) {
    double worst = 0.0;
    for (int i = 0; i <= kN; ++i) {
      const double e = l.StrokeMin(a) + (l.StrokeMax(a) - l.StrokeMin(a)) * i / kN;
      const double back = l.CylinderFromJoint(a, l.JointFromCylinder(a, e));
      worst = std::max(worst, std::abs(back - e));
    }
    EXPECT_LT(worst, 1e-9) << core::kAxisNames[a];
  }
}

TEST(LinkageTest, JointCylinderJointRoundTripOverWholeRange) {
  const Linkage l{LinkageParams{}};
  for (Axis a : kCyl) {
    double worst = 0.0;
    for (int i = 0; i <= kN; ++i) {
      const double q = l.JointMin(a) + (l.JointMax(a) - l.JointMin(a)) * i / kN;
      const double back = l.JointFromCylinder(a, l.CylinderFromJoint(a, q));
      worst = std::max(worst, std::abs(back - q));
    }
    EXPECT_LT(worst, 1e-9) << core::kAxisNames[a];
  }
}

TEST(LinkageTest, RangesAndSensesAsSpecified) {
  const Linkage l{LinkageParams{}};
  // Boom: lengthening lowers it, ~+1.13 rad at 80 mm to ~-0.17 rad at 190 mm.
  EXPECT_NEAR(l.JointFromCylinder(core::kBoom, 0.080), 1.13, 0.01);
  EXPECT_NEAR(l.JointFromCylinder(core::kBoom, 0.190), -0.17, 0.01);
  // Stick: ~0.90 rad at 60 mm, ~2.42 rad at 220 mm (MACHINE-FACTS law of cosines + 0.55 rad).
  EXPECT_NEAR(l.JointFromCylinder(core::kStick, 0.060), 0.90, 0.01);
  EXPECT_NEAR(l.JointFromCylinder(core::kStick, 0.220), 2.42, 0.01);
  // Bucket: lengthening opens it, ~1.70 rad (curled) to ~4.30 rad (open), ~150 deg of travel.
  EXPECT_NEAR(l.JointFromCylinder(core::kBucket, 0.060), 1.70, 0.01);
  EXPECT_NEAR(l.JointFromCylinder(core::kBucket, 0.160), 4.30, 0.03);
  EXPECT_NEAR(core::RadToDeg(l.JointMax(core::kBucket) - l.JointMin(core::kBucket)), 150.0, 3.0);
  EXPECT_DOUBLE_EQ(l.StrokeMin(core::kBoom), 0.080);
  EXPECT_DOUBLE_EQ(l.StrokeMax(core::kStick), 0.220);
  EXPECT_DOUBLE_EQ(l.StrokeMax(core::kBucket), 0.160);
  EXPECT_NEAR(l.StrokeMax(core::kSwing), core::DegToRad(110.0), 1e-12);
  EXPECT_LT(l.JointMin(core::kBoom), l.JointMax(core::kBoom));
  EXPECT_DOUBLE_EQ(l.JointMin(core::kBoom), l.JointFromCylinder(core::kBoom, 0.190));
}

TEST(LinkageTest, StrictlyMonotonicWithTheMachinesSigns) {
  const Linkage l{LinkageParams{}};
  // Expected sense of dq/dL: boom -, stick +, bucket +.
  const double sense[] = {-1.0, 1.0, 1.0};
  for (Axis a : kCyl) {
    double prev = l.JointFromCylinder(a, l.StrokeMin(a));
    for (int i = 1; i <= kN; ++i) {
      const double e = l.StrokeMin(a) + (l.StrokeMax(a) - l.StrokeMin(a)) * i / kN;
      const double q = l.JointFromCylinder(a, e);
      ASSERT_GT((q - prev) * sense[a], 0.0) << core::kAxisNames[a] << " at " << e;
      prev = q;
    }
  }
}

TEST(LinkageTest, DlDqMatchesFiniteDifferences) {
  const Linkage l{LinkageParams{}};
  const double h = 1e-6;
  for (Axis a : kCyl) {
    double worst = 0.0, smallest = 1e9;
    for (int i = 0; i <= 200; ++i) {
      const double q = l.JointMin(a) + (l.JointMax(a) - l.JointMin(a)) * i / 200;
      const double fd = (l.CylinderFromJoint(a, q + h) - l.CylinderFromJoint(a, q - h)) / (2 * h);
      const double an = l.DlDq(a, q);
      worst = std::max(worst, std::abs(an - fd) / std::abs(fd));
      smallest = std::min(smallest, std::abs(an));
    }
    // Central differences at h = 1e-6 are good to ~1e-9 relative here.
    EXPECT_LT(worst, 1e-7) << core::kAxisNames[a];
    // Away from any singular position: at least 10 mm of cylinder per rad everywhere.
    EXPECT_GT(smallest, 0.010) << core::kAxisNames[a];
  }
  const double qmid = 0.5 * (l.JointMin(core::kBoom) + l.JointMax(core::kBoom));
  EXPECT_LT(l.DlDq(core::kBoom, qmid), 0.0);
  EXPECT_GT(l.DlDq(core::kStick, 1.5), 0.0);
  EXPECT_GT(l.DlDq(core::kBucket, 3.0), 0.0);
  EXPECT_EQ(l.DlDq(core::kSwing, 0.3), 1.0);
}

TEST(LinkageTest, StickReportedAngleIs180MinusTheta) {
  const Linkage l{LinkageParams{}};
  for (double e : {0.060, 0.100, 0.150, 0.220}) {
    const double L = 0.250 + e;
    const double theta = std::acos((0.42 * 0.42 + 0.12 * 0.12 - L * L) / (2 * 0.42 * 0.12));
    EXPECT_NEAR(l.StickReportedAngle(e), core::kPi - theta, 1e-12);
    EXPECT_NEAR(l.JointFromCylinder(core::kStick, e), theta + 0.55, 1e-12);
  }
}

TEST(LinkageTest, NormalizeMapsStrokeToMinusOneOne) {
  const Linkage l{LinkageParams{}};
  for (Axis a : {core::kBoom, core::kStick, core::kBucket, core::kSwing}) {
    EXPECT_NEAR(l.Normalize(a, l.StrokeMin(a)), -1.0, 1e-12);
    EXPECT_NEAR(l.Normalize(a, l.StrokeMax(a)), 1.0, 1e-12);
    EXPECT_NEAR(l.Normalize(a, 0.5 * (l.StrokeMin(a) + l.StrokeMax(a))), 0.0, 1e-12);
    EXPECT_NEAR(l.Denormalize(a, l.Normalize(a, 0.1234)), 0.1234, 1e-12);
  }
  EXPECT_NEAR(l.Denormalize(core::kBoom, 0.0), 0.135, 1e-12);
}

TEST(LinkageTest, SwingIsIdentity) {
  const Linkage l{LinkageParams{}};
  EXPECT_EQ(l.JointFromCylinder(core::kSwing, 0.7), 0.7);
  EXPECT_EQ(l.CylinderFromJoint(core::kSwing, -0.4), -0.4);
}

TEST(LinkageTest, RejectsGeometryThatDoesNotCloseOrIsSingular) {
  LinkageParams p;
  p.bucket.crank_length_m = 0.2;  // the coupler can no longer reach the bucket pin
  EXPECT_NE(Linkage::Check(p).find("linkage.bucket"), std::string::npos) << Linkage::Check(p);
  EXPECT_THROW(Linkage{p}, std::invalid_argument);

  p = LinkageParams{};
  p.boom.l0_m = 0.30;  // L beyond a + b: the triangle cannot close
  EXPECT_NE(Linkage::Check(p).find("linkage.boom"), std::string::npos);

  p = LinkageParams{};
  p.stick.stroke_max_m = 0.31;  // theta would pass 170 deg (near-singular)
  EXPECT_NE(Linkage::Check(p).find("linkage.stick"), std::string::npos) << Linkage::Check(p);

  p = LinkageParams{};
  p.bucket.rocker_branch = 0;
  EXPECT_NE(Linkage::Check(p).find("rocker_branch"), std::string::npos);
  EXPECT_TRUE(Linkage::Check(LinkageParams{}).empty()) << Linkage::Check(LinkageParams{});
}

}  // namespace
}  // namespace autodig::hydraulics
