// Tests hydraulics/identify.h on the real machine's own sweeps (data/real-machine): what the
// fit says about each cylinder's manual-mode speed per command direction, and that it does not
// invent dead zones the sweeps cannot show (they hold |joystick| >= 0.5).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>

#include "autodig/core/files.h"
#include "autodig/hydraulics/identify.h"
#include "autodig/hydraulics/machine_log.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::hydraulics {
namespace {

const std::string kData = AUTODIG_REAL_MACHINE_DATA;

TEST(IdentifyRealTest, SweepsGiveTheSpeedLimitsAndNoDeadZones) {
  if (!std::filesystem::exists(kData + "/boom.csv")) GTEST_SKIP() << "no " << kData;
  const std::vector<MachineLog> logs = ReadMachineLogDir(kData);
  const std::vector<LogSample> samples = MachineLogSamples(logs);
  // Each sweep drives one axis (bucket.csv also has one stick hold); the swing never moves.
  std::array<int, core::kNumAxes> count{};
  for (const LogSample& s : samples) count[s.axis]++;
  EXPECT_GT(count[core::kBoom], 1000);
  EXPECT_GT(count[core::kStick], 1000);
  EXPECT_GT(count[core::kBucket], 800);
  EXPECT_EQ(count[core::kSwing], 0);

  const MachineParams base = LoadMachineParams(core::AssetPath("machines/real.yaml"));
  const IdentifyResult r = Identify(samples, base);
  std::printf("%s", FormatIdentifyResult(r).c_str());
  // MACHINE-FACTS' per-direction fit over the whole sweeps, mm/s, in COMMAND directions
  // (boom/stick +: lengthening; bucket +: shortening): boom 25.8 / 29.7, stick 44.2 / 52.3,
  // bucket 44.7 / 36.8. This fit (hold slopes, the base's dead zones in the model) lands within
  // 8 % of them (measured: 27.0 / 30.1, 46.4 / 52.9, 48.1 / 37.0).
  const double expected[3][2] = {{25.8, 29.7}, {44.2, 52.3}, {44.7, 36.8}};
  for (int a = 0; a < 3; ++a)
    for (int d = 0; d < 2; ++d) {
      const DirectionFit& f = r.fit[a][d];
      ASSERT_TRUE(f.ok) << core::kAxisNames[a] << " " << d;
      EXPECT_NEAR(1e3 * f.speed_limit, expected[a][d], 0.10 * expected[a][d])
          << core::kAxisNames[a] << (d == 0 ? " +" : " -");
      EXPECT_FALSE(f.dead_zone_identified) << core::kAxisNames[a];
      EXPECT_GE(f.min_action, 0.5);
      EXPECT_GE(f.holds, 5);
    }
  EXPECT_FALSE(r.fit[core::kSwing][0].ok);
  // Applying the fit changes speed limits only; the dead zones stay the base's.
  const MachineParams m = ApplyIdentification(base, r);
  for (int a = 0; a < 3; ++a)
    for (bool pos : {true, false}) {
      EXPECT_EQ(m.hydraulics.axis[a].dir(pos).dead_zone,
                base.hydraulics.axis[a].dir(pos).dead_zone);
      EXPECT_EQ(m.hydraulics.axis[a].dir(pos).speed_limit, r.fit[a][pos ? 0 : 1].speed_limit);
    }
  EXPECT_NE(FormatIdentifyResult(r).find("n/i"), std::string::npos);
}

TEST(IdentifyRealTest, LogsFollowEachOtherOnOneClock) {
  MachineLog a, b;
  for (int i = 0; i < 5; ++i) {
    MachineLogRow r;
    r.time_s = 10.0 + 0.1 * i;
    r.action[core::kBoom] = 0.7;
    r.encoders_ok = r.imu_ok = r.adc_ok = true;
    a.rows.push_back(r);
    r.time_s = 1.0 + 0.1 * i;  // the second log's clock restarted (a reboot)
    r.action = {0, 0.5, 0, 0};
    r.encoders_ok = i > 0;  // the encoders come up late: that row gives no stick sample
    b.rows.push_back(r);
  }
  const std::vector<LogSample> s = MachineLogSamples({a, b}, 10.0);
  ASSERT_EQ(s.size(), 9u);
  EXPECT_EQ(s[0].axis, core::kBoom);
  EXPECT_EQ(s[5].axis, core::kStick);
  EXPECT_NEAR(s[5].time_s, 10.4 + 10.0 + 0.1, 1e-9);
}

}  // namespace
}  // namespace autodig::hydraulics
