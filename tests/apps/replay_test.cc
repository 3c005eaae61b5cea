// `autodig sim --replay` and `autodig identify --log` on the real machine's own sweeps
// (data/real-machine): the simulated "real" machine (assets/machines/real.yaml) driven by the
// logged joystick inputs from the logged start strokes moves each cylinder at the logged
// manual-mode speeds, within 15 % per axis and direction at |joystick| >= 0.9.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "cli_harness.h"

namespace autodig::apps::testing {
namespace {

const std::string kData = AUTODIG_REAL_MACHINE_DATA;

bool HaveData() { return fs::exists(kData + "/boom.csv"); }

void ExpectReplayWithin15Percent(const std::string& file, const std::string& axis) {
  TempDir dir;
  const std::string real = core::AssetPath("machines/real.yaml");
  const RunResult r = RunCli("sim --replay '" + kData + "/" + file + "' --machine '" + real +
                                 "' --out t.csv --json speeds.json",
                             dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  std::printf("%s", r.out.c_str());
  const JsonValue j = ParseJson(Slurp(dir / "speeds.json"));
  int directions = 0;
  for (const JsonValue& row : j["speeds"].arr) {
    if (row["axis"].str != axis) continue;
    ++directions;
    EXPECT_GE(row["windows"].num, 5) << axis << " " << row["motion"].str;
    EXPECT_LE(std::abs(row["error_pct"].num), 15.0)
        << axis << " " << row["motion"].str << ": sim " << row["sim_mmps"].num << " log "
        << row["log_mmps"].num << " mm/s";
  }
  EXPECT_EQ(directions, 2) << axis;
  // The replay wrote telemetry from the log's first valid strokes (clamped to the stroke).
  const Csv csv = ParseCsv(Slurp(dir / "t.csv"));
  ASSERT_GT(csv.rows.size(), 1000u);
}

TEST(ReplayTest, BoomSweepSpeedsMatchTheLog) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  ExpectReplayWithin15Percent("boom.csv", "boom");
}

TEST(ReplayTest, StickSweepSpeedsMatchTheLog) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  ExpectReplayWithin15Percent("arm.csv", "stick");
}

TEST(ReplayTest, BucketSweepSpeedsMatchTheLog) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  ExpectReplayWithin15Percent("bucket.csv", "bucket");
}

TEST(ReplayTest, IdentifyReadsTheFolderOfSweeps) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  TempDir dir;
  const std::string real = core::AssetPath("machines/real.yaml");
  const RunResult r =
      RunCli("identify --log '" + kData + "' --base '" + real + "' --out m.yaml", dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  std::printf("%s", r.out.c_str());
  EXPECT_NE(r.out.find("boom.csv: sweep19, 1416 rows, moving: boom"), std::string::npos);
  EXPECT_NE(r.out.find("n/i"), std::string::npos) << "dead zones must be reported not identified";
  const auto base = hydraulics::LoadMachineParams(real);
  const auto fit = hydraulics::LoadMachineParams(dir / "m.yaml");
  // Command directions: boom/stick + lengthens, bucket + shortens; MACHINE-FACTS' fit (mm/s).
  const double expected[3][2] = {{25.8, 29.7}, {44.2, 52.3}, {44.7, 36.8}};
  for (int a = 0; a < 3; ++a)
    for (bool pos : {true, false}) {
      const double v = 1e3 * fit.hydraulics.axis[a].dir(pos).speed_limit;
      EXPECT_NEAR(v, expected[a][pos ? 0 : 1], 0.10 * expected[a][pos ? 0 : 1]) << a << pos;
      EXPECT_EQ(fit.hydraulics.axis[a].dir(pos).dead_zone,
                base.hydraulics.axis[a].dir(pos).dead_zone);
    }
  // A malformed machine log names the file, the line and the column.
  WriteText(dir / "bad.csv",
            "t,x1,x2,y1,y2,s_boom,s_stick,s_bucket,v_boom,v_stick,v_bucket,a_boom,a_stick,"
            "a_bucket,yaw,yaw_rate,rs485_ok,adc_ok,imu_ok\n"
            "100,0,0,0,0.5,abc,100,100,0,0,0,50,120,150,0,0,1,1,1\n");
  const RunResult bad = RunCli("identify --log bad.csv --out m2.yaml", dir);
  EXPECT_NE(bad.rc, 0);
  EXPECT_NE(bad.err.find("bad.csv:2: column 's_boom = boom encoder [mm]'"), std::string::npos)
      << bad.all();
}

}  // namespace
}  // namespace autodig::apps::testing
