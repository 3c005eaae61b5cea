// Tests hydraulics/calibration.h: the cylinder-to-joint fits on the real sweeps, the rejection of
// clamped, glitched and repeated samples, and a synthetic map recovered exactly.
#include "autodig/hydraulics/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <sstream>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::hydraulics {
namespace {

const std::string kData = AUTODIG_REAL_MACHINE_DATA;

TEST(CalibrationTest, RealSweepsFitWithinTheIssuesResiduals) {
  if (!std::filesystem::exists(kData + "/boom.csv")) GTEST_SKIP() << "no " << kData;
  const CalibrationResult r = CalibrateLinkage(ReadMachineLogDir(kData), LinkageParams{});
  // Done criteria: boom <= 1 deg, bucket <= 3 deg, stick <= 0.5 deg (MACHINE-FACTS measured
  // 0.75 / 2.4 with a quadratic and an exact stick).
  EXPECT_LE(r.axis[0].rms_deg, 1.0);
  EXPECT_LE(r.axis[2].rms_deg, 3.0);
  EXPECT_LE(r.axis[1].rms_deg, 0.5);
  EXPECT_GT(r.axis[0].rms_deg, 0.3);  // a real fit, not an interpolation
  // Slopes as MACHINE-FACTS: boom ~ +0.62 deg/mm, bucket ~ -1.02 deg/mm (in rad/m: x 17.45).
  const double boom_mid = r.linkage.boom.coeffs[1] + 2 * r.linkage.boom.coeffs[2] * 0.145;
  const double bucket_mid = r.linkage.bucket.coeffs[1] + 2 * r.linkage.bucket.coeffs[2] * 0.125;
  EXPECT_NEAR(core::RadToDeg(boom_mid) * 1e-3, 0.62, 0.08);
  EXPECT_NEAR(core::RadToDeg(bucket_mid) * 1e-3, -1.02, 0.15);
  // The boom's clamped readings below ~98 mm and the bucket's 0 / 230 glitches are rejected.
  EXPECT_GT(r.axis[0].rejected_clamped, 0);
  EXPECT_GT(r.axis[2].rejected_clamped + r.axis[2].rejected_glitch, 0);
  EXPECT_GT(r.axis[0].encoder_min_m, 0.095);
  EXPECT_GT(r.axis[0].used, 300);
  EXPECT_GT(r.axis[2].used, 200);
  EXPECT_GT(r.axis[1].used, 300);
  EXPECT_EQ(r.axis[0].logs.size(), 1u);
  EXPECT_NE(r.axis[0].logs[0].find("boom.csv"), std::string::npos);
}

TEST(CalibrationTest, TheShippedMachineFilesCarryTheFitOfTheRealSweeps) {
  if (!std::filesystem::exists(kData + "/boom.csv")) GTEST_SKIP() << "no " << kData;
  const CalibrationResult r = CalibrateLinkage(ReadMachineLogDir(kData), LinkageParams{});
  for (const char* f : {"machines/training.yaml", "machines/real.yaml"}) {
    const LinkageParams shipped = LoadMachineParams(core::AssetPath(f)).linkage;
    const Linkage a(shipped), b(r.linkage);
    for (core::Axis ax : {core::kBoom, core::kStick, core::kBucket})
      for (int i = 0; i <= 20; ++i) {
        const double e = a.StrokeMin(ax) + (a.StrokeMax(ax) - a.StrokeMin(ax)) * i / 20;
        EXPECT_NEAR(a.JointFromCylinder(ax, e), b.JointFromCylinder(ax, e), 1e-4)
            << f << " " << core::kAxisNames[ax] << " at " << e;
      }
  }
}

// A sweep log in the 19-column format from a known map, with clamps, glitches and repeats.
std::string SyntheticSweep(int axis, double c0_deg, double c1_deg_per_mm, int n, double lo_mm,
                           double hi_mm) {
  std::ostringstream o;
  o << "field_1";
  for (int i = 2; i <= 19; ++i) o << ",field_" << i;
  o << "\n";
  for (int i = 0; i < n; ++i) {
    const double L = lo_mm + (hi_mm - lo_mm) * (0.5 - 0.5 * std::cos(i * 0.05));
    double ang[3] = {45.0, 120.0, 150.0};
    double len[3] = {140.0, 120.0, 110.0};
    len[axis] = L;
    ang[axis] = c0_deg + c1_deg_per_mm * L;
    if (axis == 0) ang[0] = std::clamp(ang[0], 20.0, 90.0);
    if (i % 97 == 13) ang[axis] = 0.0;                      // glitch: reads 0
    if (i % 89 == 7) ang[axis] += 25.0;                     // glitch: far off
    for (int rep = 0; rep < (i % 5 == 0 ? 2 : 1); ++rep) {  // repeated rows
      o << 100 * i << ",0,0,0,0," << len[0] << "," << len[1] << "," << len[2] << ",0,0,0," << ang[0]
        << "," << ang[1] << "," << ang[2] << ",0,0,1,1,1\n";
    }
  }
  return o.str();
}

TEST(CalibrationTest, RecoversAKnownMapAndRejectsWhatItShould) {
  std::vector<MachineLog> logs;
  logs.push_back(ParseMachineLog(SyntheticSweep(0, -40.0, 0.6, 400, 80, 190), "boom.csv"));
  logs.push_back(ParseMachineLog(SyntheticSweep(2, 280.0, -1.0, 400, 60, 160), "bucket.csv"));
  const CalibrationResult r = CalibrateLinkage(logs, LinkageParams{});
  // Exact up to the 6 significant digits the synthetic log is printed with.
  EXPECT_LT(r.axis[0].rms_deg, 1e-3);
  EXPECT_LT(r.axis[2].rms_deg, 1e-3);
  EXPECT_NEAR(core::RadToDeg(r.linkage.boom.coeffs[0]), -40.0, 1e-3);
  EXPECT_NEAR(core::RadToDeg(r.linkage.boom.coeffs[1]) * 1e-3, 0.6, 1e-5);
  EXPECT_NEAR(core::RadToDeg(r.linkage.bucket.coeffs[1]) * 1e-3, -1.0, 1e-5);
  // Boom clamped at 20 deg below 100 mm: rejected as clamped, never fitted.
  EXPECT_GT(r.axis[0].rejected_clamped, 10);
  EXPECT_GE(r.axis[0].encoder_min_m, 0.0999);
  EXPECT_GT(r.axis[0].rejected_repeat, 50);
  EXPECT_GT(r.axis[2].rejected_glitch, 2);
  // No stick sweep: nothing checked.
  EXPECT_EQ(r.axis[1].used, 0);
}

TEST(CalibrationTest, WithoutABoomSweepItSaysSo) {
  std::vector<MachineLog> logs;
  logs.push_back(ParseMachineLog(SyntheticSweep(2, 280.0, -1.0, 200, 60, 160), "bucket.csv"));
  try {
    CalibrateLinkage(logs, LinkageParams{});
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no log sweeps the boom"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace autodig::hydraulics
