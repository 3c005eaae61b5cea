// Tests for hydraulics/linkage.h: the real machine's cylinder <-> joint maps (boom and bucket
// fitted polynomials, stick law of cosines), both directions, the Jacobian, ranges, sign
// conventions and the runtime's normalized units.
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

TEST(LinkageTest, RangesAndSensesOfTheRealMachine) {
  const Linkage l{LinkageParams{}};
  // The calibrated fit (MACHINE-FACTS: ~ 0.6214 L - 41.07 deg): grows with the cylinder.
  EXPECT_NEAR(core::RadToDeg(l.JointFromCylinder(core::kBoom, 0.120)), 0.62118 * 120 - 41.040,
              2e-3);
  EXPECT_NEAR(l.JointFromCylinder(core::kBoom, 0.190), 1.344, 0.005);
  // Stick: 180 deg - theta, ~160 deg at 60 mm to ~73 deg at 220 mm.
  EXPECT_NEAR(core::RadToDeg(l.JointFromCylinder(core::kStick, 0.060)), 160.0, 0.5);
  EXPECT_NEAR(core::RadToDeg(l.JointFromCylinder(core::kStick, 0.220)), 72.6, 0.5);
  // Bucket: the fit 275.098 - 0.99148 L deg (MACHINE-FACTS ~ 278.17 - 1.018 L): falls with the
  // cylinder (short = open), about 2.03 .. 3.76 rad over 60-160 mm.
  EXPECT_NEAR(core::RadToDeg(l.JointFromCylinder(core::kBucket, 0.100)), 275.098 - 99.148, 2e-3);
  EXPECT_NEAR(l.JointMax(core::kBucket), 3.763, 0.002);
  EXPECT_NEAR(l.JointMin(core::kBucket), 2.033, 0.002);
  EXPECT_DOUBLE_EQ(l.StrokeMin(core::kBoom), 0.080);
  EXPECT_DOUBLE_EQ(l.StrokeMax(core::kStick), 0.220);
  EXPECT_DOUBLE_EQ(l.StrokeMax(core::kBucket), 0.160);
  EXPECT_NEAR(l.StrokeMax(core::kSwing), core::DegToRad(110.0), 1e-12);
  EXPECT_LT(l.JointMin(core::kBoom), l.JointMax(core::kBoom));
  EXPECT_DOUBLE_EQ(l.JointMax(core::kBoom), l.JointFromCylinder(core::kBoom, 0.190));
  EXPECT_DOUBLE_EQ(l.JointMin(core::kStick), l.JointFromCylinder(core::kStick, 0.220));
  EXPECT_DOUBLE_EQ(l.JointMin(core::kBucket), l.JointFromCylinder(core::kBucket, 0.160));
}

TEST(LinkageTest, StrictlyMonotonicWithTheMachinesSigns) {
  const Linkage l{LinkageParams{}};
  // Expected sense of dq/dL: boom +, stick -, bucket -.
  const double sense[] = {1.0, -1.0, -1.0};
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

TEST(LinkageTest, QuadraticMapsInvertOnTheirMonotonicBranch) {
  LinkageParams p;
  // A curved fit, as `autodig calibrate` may write: slope stays negative over the stroke.
  p.bucket.coeffs = {5.2, -24.0, 30.0};
  const Linkage l{p};
  for (int i = 0; i <= 100; ++i) {
    const double e = 0.06 + 0.1 * i / 100;
    EXPECT_NEAR(l.CylinderFromJoint(core::kBucket, l.JointFromCylinder(core::kBucket, e)), e,
                1e-12);
  }
  p.bucket.coeffs = {5.2, -24.0, 120.0};  // vertex at 0.1 m: not monotonic
  EXPECT_NE(Linkage::Check(p).find("linkage.bucket.coeffs"), std::string::npos)
      << Linkage::Check(p);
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
  EXPECT_GT(l.DlDq(core::kBoom, qmid), 0.0);
  EXPECT_LT(l.DlDq(core::kStick, 1.5), 0.0);
  EXPECT_LT(l.DlDq(core::kBucket, 3.0), 0.0);
  EXPECT_EQ(l.DlDq(core::kSwing, 0.3), 1.0);
}

TEST(LinkageTest, StickReportedAngleIs180MinusTheta) {
  const Linkage l{LinkageParams{}};
  for (double e : {0.060, 0.100, 0.150, 0.220}) {
    const double L = 0.250 + e;
    const double theta = std::acos((0.42 * 0.42 + 0.12 * 0.12 - L * L) / (2 * 0.42 * 0.12));
    EXPECT_NEAR(l.StickReportedAngle(e), core::kPi - theta, 1e-12);
    EXPECT_NEAR(l.JointFromCylinder(core::kStick, e), core::kPi - theta, 1e-12);
  }
}

TEST(LinkageTest, NormalizedUnitsAreTheRuntimes) {
  const Linkage l{LinkageParams{}};
  // n = 1 - 2 (L - lo) / (hi - lo): +1 at the short end; ranges 70-190, 60-210, 60-170 mm.
  const double lo[] = {0.070, 0.060, 0.060}, hi[] = {0.190, 0.210, 0.170};
  for (Axis a : kCyl) {
    EXPECT_NEAR(l.Normalize(a, lo[a]), 1.0, 1e-12);
    EXPECT_NEAR(l.Normalize(a, hi[a]), -1.0, 1e-12);
    EXPECT_NEAR(l.Normalize(a, 0.5 * (lo[a] + hi[a])), 0.0, 1e-12);
    EXPECT_NEAR(l.Denormalize(a, l.Normalize(a, 0.1234)), 0.1234, 1e-12);
    EXPECT_EQ(l.Normalize(a, hi[a] + 0.05), -1.0);  // clamped
    EXPECT_LT(l.NormalizedPerMetre(a), 0.0);
  }
  // Fixed Dig's bucket -0.89 is 164 mm, beyond the 160-mm stroke (MACHINE-FACTS note).
  EXPECT_NEAR(l.Denormalize(core::kBucket, -0.89), 0.16395, 1e-9);
  EXPECT_NEAR(l.Normalize(core::kBucket, 0.160), -0.818182, 1e-6);
  EXPECT_NEAR(l.Denormalize(core::kBoom, 0.26), 0.1144, 1e-12);
}

TEST(LinkageTest, SwingIsIdentity) {
  const Linkage l{LinkageParams{}};
  EXPECT_EQ(l.JointFromCylinder(core::kSwing, 0.7), 0.7);
  EXPECT_EQ(l.CylinderFromJoint(core::kSwing, -0.4), -0.4);
}

TEST(LinkageTest, RejectsMapsThatAreNotMonotonicOrDoNotClose) {
  LinkageParams p;
  p.boom.coeffs = {0.5, 0.0, 0.0};  // the angle does not depend on the cylinder
  EXPECT_NE(Linkage::Check(p).find("linkage.boom.coeffs"), std::string::npos) << Linkage::Check(p);
  EXPECT_THROW(Linkage{p}, std::invalid_argument);

  p = LinkageParams{};
  p.stick.l0_m = 0.40;  // L beyond a + b: the triangle cannot close
  EXPECT_NE(Linkage::Check(p).find("linkage.stick"), std::string::npos);

  p = LinkageParams{};
  p.stick.stroke_max_m = 0.31;  // theta would pass 170 deg (near-singular)
  EXPECT_NE(Linkage::Check(p).find("linkage.stick"), std::string::npos) << Linkage::Check(p);

  p = LinkageParams{};
  p.normalized.hi_m[1] = 0.05;
  EXPECT_NE(Linkage::Check(p).find("linkage.normalized"), std::string::npos);
  EXPECT_TRUE(Linkage::Check(LinkageParams{}).empty()) << Linkage::Check(LinkageParams{});
}

}  // namespace
}  // namespace autodig::hydraulics
