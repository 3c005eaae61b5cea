// Tests for core/kinematics.h: URDF parsing, FK conventions and the analytic Jacobian.
#include "autodig/core/kinematics.h"

#include <gtest/gtest.h>

#include <random>

#include "autodig/core/files.h"

namespace autodig::core {
namespace {

JointArray RandomQ(std::mt19937_64& rng, const Kinematics& k) {
  JointArray q;
  for (int i = 0; i < 4; ++i)
    q[i] = std::uniform_real_distribution<double>(k.lower()[i], k.upper()[i])(rng);
  return q;
}

TEST(KinematicsTest, LoadsShippedUrdfWithChainFromMachineFacts) {
  const Kinematics& k = Kinematics::Default();
  EXPECT_NEAR(k.swing_axis().x(), -0.06, 1e-12);
  EXPECT_NEAR(k.swing_axis().z(), -0.18, 1e-12);
  // Swing limit ±110 deg (MACHINE-FACTS), in yaw.
  EXPECT_NEAR(k.upper()[kSwing], 1.92, 1e-12);
  EXPECT_NEAR(k.lower()[kSwing], -1.92, 1e-12);
}

TEST(KinematicsTest, LinkLengthsMatchMachineFacts) {
  const Kinematics& k = Kinematics::Default();
  std::mt19937_64 rng(1);
  for (int n = 0; n < 50; ++n) {
    FkResult r = k.Fk(RandomQ(rng, k));
    EXPECT_NEAR((r.arm_pivot - r.boom_pivot).norm(), 0.78, 1e-12);
    EXPECT_NEAR((r.bucket_pivot - r.arm_pivot).norm(), 0.35, 1e-12);
    EXPECT_NEAR((r.tip - r.bucket_pivot).norm(), 0.20, 1e-12);
  }
}

TEST(KinematicsTest, PitchIsMinusSumOfSagittalAnglesAndIgnoresYaw) {
  // All three arm joints turn about -Y of the swing body, so pitch = 0.52+2.95+3.67 - (b+a+k).
  const Kinematics& k = Kinematics::Default();
  std::mt19937_64 rng(2);
  for (int n = 0; n < 50; ++n) {
    JointArray q = RandomQ(rng, k);
    const double expected = WrapAngle(0.52 + 2.95 + 3.67 - q[kBoom] - q[kStick] - q[kBucket]);
    EXPECT_NEAR(AngleDiff(k.Pitch(q), expected), 0.0, 1e-12);
  }
}

// The machine runtime's own FK test pose (MACHINE-FACTS): URDF swing 0.3473, boom 0.85172, stick
// 1.82963, bucket 2.00713 rad puts the tooth tip at (0.767383, -0.299489, -0.301587) m in
// fk_root. The runtime's swing value is the URDF joint (axis (0, 0, -1): positive turns right);
// the machine coordinate here is the yaw, its negative.
TEST(KinematicsTest, GoldenPoseOfTheMachineRuntime) {
  const Kinematics& k = Kinematics::Default();
  const Eigen::Vector3d tip = k.Tip({0.85172, 1.82963, 2.00713, -0.3473});
  EXPECT_NEAR(tip.x(), 0.767383, 1e-6);
  EXPECT_NEAR(tip.y(), -0.299489, 1e-6);
  EXPECT_NEAR(tip.z(), -0.301587, 1e-6);
}

TEST(KinematicsTest, PositiveYawTurnsTheArmToTheLeft) {
  const Kinematics& k = Kinematics::Default();
  JointArray q{0.5, 1.6, 3.0, 0.0};
  const Eigen::Vector3d straight = k.Tip(q);
  EXPECT_NEAR(straight.y(), 0.0, 1e-12);
  q[kSwing] = 0.5;
  EXPECT_GT(k.Tip(q).y(), 0.1);
  // The swing rotates about the swing axis: the radius about it is kept.
  Eigen::Vector3d a = straight - k.swing_axis(), b = k.Tip(q) - k.swing_axis();
  EXPECT_NEAR(a.head<2>().norm(), b.head<2>().norm(), 1e-12);
  EXPECT_NEAR(a.z(), b.z(), 1e-12);
}

TEST(KinematicsTest, JacobianMatchesFiniteDifferences) {
  const Kinematics& k = Kinematics::Default();
  std::mt19937_64 rng(3);
  for (int n = 0; n < 100; ++n) {
    JointArray q = RandomQ(rng, k);
    Eigen::Matrix4d jac = k.Jacobian(q);
    for (int i = 0; i < 4; ++i) {
      const double h = 1e-6;
      JointArray qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      FkResult p = k.Fk(qp), m = k.Fk(qm);
      Eigen::Vector3d dtip = (p.tip - m.tip) / (2 * h);
      double dpitch = AngleDiff(p.pitch, m.pitch) / (2 * h);
      for (int r = 0; r < 3; ++r) EXPECT_NEAR(jac(r, i), dtip[r], 1e-7) << "row " << r;
      EXPECT_NEAR(jac(3, i), dpitch, 1e-7);
    }
  }
}

TEST(KinematicsTest, MalformedUrdfNamesTheProblem) {
  EXPECT_THROW(Kinematics::FromUrdfString("<robot", "bad.urdf"), std::runtime_error);
  try {
    Kinematics::FromUrdfString(R"(<robot name="r"><link name="fk_root"/></robot>)", "x.urdf");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.urdf"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("fk_root_to_base"), std::string::npos);
  }
}

}  // namespace
}  // namespace autodig::core
