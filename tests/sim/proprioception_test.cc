// sim::Proprioception: encoder quantization, velocity estimates, potentiometer and IMU noise
// statistics, the 11-D ACT layout and the telemetry columns from the same reading.
#include "autodig/sim/proprioception.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::sim {
namespace {

hydraulics::Linkage MachineLinkage() {
  return hydraulics::Linkage(
      hydraulics::LoadMachineParams(core::AssetPath("machines/training.yaml")).linkage);
}

ProprioceptionConfig Noiseless() {
  ProprioceptionConfig c;
  c.pot_noise_deg = 0;
  c.pot_resolution_deg = 0;
  c.imu_yaw_noise_deg = 0;
  c.imu_rate_noise_degps = 0;
  return c;
}

TEST(ProprioceptionTest, EncodersCountWholePulsesAndVelocityFollowsThem) {
  const hydraulics::Linkage link = MachineLinkage();
  Proprioception p(link, Noiseless());
  const double res = 0.0125e-3, rate = 0.0321;  // [m/s]
  ProprioTruth t;
  double worst = 0;
  for (int k = 0; k < 40; ++k) {
    t.stamp_s = 0.05 * k;
    t.cyl_pos_m = {0.1 + rate * t.stamp_s, 0.12 - 0.5 * rate * t.stamp_s, 0.1};
    const ProprioReading r = p.Measure(t);
    for (int a = 0; a < 3; ++a) {
      const double pulses = r.cyl_pos_m[a] / res;
      EXPECT_NEAR(pulses, std::round(pulses), 1e-6);
      worst = std::max(worst, std::abs(r.cyl_pos_m[a] - t.cyl_pos_m[a]));
    }
    if (k == 0) {
      EXPECT_EQ(r.cyl_vel_mps[0], 0.0);
    } else {
      // A difference of two readings within half a pulse each: one pulse per period at most.
      EXPECT_NEAR(r.cyl_vel_mps[0], rate, res / 0.05 + 1e-12);
      EXPECT_NEAR(r.cyl_vel_mps[1], -0.5 * rate, res / 0.05 + 1e-12);
      EXPECT_NEAR(r.cyl_vel_mps[2], 0.0, 1e-12);
    }
    EXPECT_EQ(r.sensor_seq, std::uint32_t(k + 1));
  }
  EXPECT_LE(worst, 0.5 * res + 1e-12);
}

TEST(ProprioceptionTest, JointAnglesComeFromPotsAndTheStickLinkage) {
  const hydraulics::Linkage link = MachineLinkage();
  Proprioception p(link, Noiseless());
  ProprioTruth t;
  t.cyl_pos_m = {0.12, 0.15, 0.11};
  t.yaw_rad = 0.3;
  t.yaw_rate_radps = -0.1;
  const ProprioReading r = p.Measure(t);
  EXPECT_NEAR(r.joint_rad[0], link.JointFromCylinder(core::kBoom, 0.12), 1e-12);
  EXPECT_NEAR(r.joint_rad[2], link.JointFromCylinder(core::kBucket, 0.11), 1e-12);
  EXPECT_NEAR(r.joint_rad[1], link.JointFromCylinder(core::kStick, r.cyl_pos_m[1]), 1e-12);
  EXPECT_NEAR(r.stick_reported_rad, link.StickReportedAngle(r.cyl_pos_m[1]), 1e-12);
  EXPECT_DOUBLE_EQ(r.swing_rad, 0.3);
  EXPECT_DOUBLE_EQ(r.swing_rate_radps, -0.1);
}

TEST(ProprioceptionTest, NoiseAndQuantizationFollowTheConfig) {
  const hydraulics::Linkage link = MachineLinkage();
  ProprioceptionConfig c;  // defaults: pot 0.1 deg noise, 0.088 deg steps; IMU 0.05 / 0.2
  Proprioception p(link, c);
  ProprioTruth t;
  t.cyl_pos_m = {0.12, 0.15, 0.11};
  t.yaw_rad = 0.2;
  t.yaw_rate_radps = 0.05;
  const double boom_true = core::RadToDeg(link.JointFromCylinder(core::kBoom, 0.12));
  const int n = 20000;
  double sb = 0, sb2 = 0, sy = 0, sy2 = 0, sr = 0, sr2 = 0;
  for (int k = 0; k < n; ++k) {
    const ProprioReading r = p.Measure(t);
    const double boom = core::RadToDeg(r.joint_rad[0]);
    // On the ADC grid.
    const double steps = boom / c.pot_resolution_deg;
    ASSERT_NEAR(steps, std::round(steps), 1e-6);
    const double eb = boom - boom_true;
    const double ey = core::RadToDeg(r.swing_rad - 0.2);
    const double er = core::RadToDeg(r.swing_rate_radps - 0.05);
    sb += eb, sb2 += eb * eb, sy += ey, sy2 += ey * ey, sr += er, sr2 += er * er;
  }
  // Gaussian sigma s quantized with step q: variance s^2 + q^2/12 (Sheppard).
  const double pot_sd = std::sqrt(c.pot_noise_deg * c.pot_noise_deg +
                                  c.pot_resolution_deg * c.pot_resolution_deg / 12);
  EXPECT_NEAR(std::sqrt(sb2 / n - (sb / n) * (sb / n)), pot_sd, 0.03 * pot_sd);
  EXPECT_NEAR(sb / n, 0.0, 4 * pot_sd / std::sqrt(n) + c.pot_resolution_deg / 2);
  EXPECT_NEAR(std::sqrt(sy2 / n), c.imu_yaw_noise_deg, 0.03 * c.imu_yaw_noise_deg);
  EXPECT_NEAR(std::sqrt(sr2 / n), c.imu_rate_noise_degps, 0.03 * c.imu_rate_noise_degps);
  // Reset restarts the same noise stream.
  p.Reset();
  const ProprioReading a = p.Measure(t);
  p.Reset();
  const ProprioReading b = p.Measure(t);
  EXPECT_EQ(a.joint_rad, b.joint_rad);
  EXPECT_EQ(a.swing_rad, b.swing_rad);
}

TEST(ProprioceptionTest, ActVectorAndTelemetryColumnsShareTheReading) {
  ProprioReading r;
  r.stamp_s = 1.2345;
  r.sensor_seq = 7;
  r.cyl_pos_m = {0.1, 0.2, 0.15};
  r.cyl_vel_mps = {0.01, -0.02, 0.03};
  r.joint_rad = {0.4, 1.5, 3.0};
  r.stick_reported_rad = 1.1;
  r.swing_rad = -0.2;
  r.swing_rate_radps = 0.05;
  const ActProprio v = ActProprioception(r);
  ASSERT_EQ(v.size(), 11u);
  const double expect[11] = {0.1, 0.2, 0.15, 0.01, -0.02, 0.03, 0.4, 1.1, 3.0, -0.2, 0.05};
  for (int i = 0; i < 11; ++i) EXPECT_DOUBLE_EQ(v[i], expect[i]) << kActProprioNames[i];
  const TelemetrySensorColumns t = TelemetryColumns(r);
  EXPECT_EQ(t.sensor_seq, 7u);
  EXPECT_EQ(t.sensor_stamp_ms, 1235);
  EXPECT_DOUBLE_EQ(t.stick_pos_mm, 200.0);
  EXPECT_DOUBLE_EQ(t.bucket_vel_mmps, 30.0);
  EXPECT_NEAR(t.arm_angle_deg, core::RadToDeg(1.1), 1e-12);
  EXPECT_NEAR(t.swing_vel_degps, core::RadToDeg(0.05), 1e-12);
}

TEST(ProprioceptionTest, ConfigFromYamlRejectsUnknownKeysAndRanges) {
  const auto c = core::LoadConfigFromString<ProprioceptionConfig>("pot_noise_deg: 0.3\n", "p.yaml");
  EXPECT_DOUBLE_EQ(c.pot_noise_deg, 0.3);
  EXPECT_THROW(core::LoadConfigFromString<ProprioceptionConfig>("pot_noize_deg: 1\n", "p.yaml"),
               core::ConfigError);
  EXPECT_THROW(core::LoadConfigFromString<ProprioceptionConfig>("period_s: -1\n", "p.yaml"),
               core::ConfigError);
}

}  // namespace
}  // namespace autodig::sim
