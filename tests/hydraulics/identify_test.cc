// Tests for hydraulics/identify.h: logs from hidden parameters (with encoder quantization and
// noise) -> every dead zone and speed limit recovered within 5 %; CSV reading and its errors.
#include "autodig/hydraulics/identify.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <random>
#include <stdexcept>

namespace autodig::hydraulics {
namespace {

// The training machine with every dead zone and speed limit moved by up to +-25 % (and the
// lags by up to +-30 %), drawn from `seed`.
MachineParams Hidden(std::uint64_t seed) {
  MachineParams m;
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& ax : m.hydraulics.axis)
    for (DirectionParams* d : {&ax.positive, &ax.negative}) {
      d->dead_zone *= 1.0 + 0.25 * u(rng);
      (d->full_valve_speed > 0 ? d->full_valve_speed : d->speed_limit) *= 1.0 + 0.25 * u(rng);
      d->lag_s *= 1.0 + 0.3 * u(rng);
    }
  return m;
}

std::string ErrorOf(const std::string& text) {
  try {
    ParseIdentificationLog(text, "log.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(IdentifyTest, RecoversHiddenDeadZonesAndSpeedLimitsWithin5Percent) {
  for (std::uint64_t seed : {11u, 12u}) {
    const MachineParams hidden = Hidden(seed);
    std::mt19937_64 rng(seed + 100);
    const std::vector<LogSample> log = GenerateIdentificationLog(hidden, {}, &rng);
    // Identify knows only the nominal machine (end stops, software dead zone).
    const IdentifyResult r = Identify(log, MachineParams{});
    for (std::size_t i = 0; i < core::kNumAxes; ++i)
      for (int d = 0; d < 2; ++d) {
        const DirectionFit& f = r.fit[i][d];
        const DirectionParams& truth = hidden.hydraulics.axis[i].dir(d == 0);
        const std::string what = std::string(core::kAxisNames[i]) + (d == 0 ? " +" : " -") +
                                 " seed " + std::to_string(seed);
        ASSERT_TRUE(f.ok) << what;
        EXPECT_GE(f.holds, 5) << what;
        EXPECT_NEAR(f.dead_zone, truth.dead_zone, 0.05 * truth.dead_zone) << what;
        EXPECT_NEAR(f.speed_limit, truth.valve_speed(), 0.05 * truth.valve_speed()) << what;
      }
  }
}

TEST(IdentifyTest, WithoutNoiseTheFitIsNearlyExact) {
  // Calibrates the 5 % bound above: the method itself (lag transient, segmentation) is good to
  // well under 1 % on clean data.
  const MachineParams hidden = Hidden(5);
  LogGeneratorOptions o;
  o.position_noise_m = 0.0;
  o.encoder_resolution_m = 0.0;
  o.swing_noise_rad = 0.0;
  std::mt19937_64 rng(1);
  const IdentifyResult r = Identify(GenerateIdentificationLog(hidden, o, &rng), MachineParams{});
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    for (int d = 0; d < 2; ++d) {
      const DirectionParams& truth = hidden.hydraulics.axis[i].dir(d == 0);
      EXPECT_NEAR(r.fit[i][d].dead_zone, truth.dead_zone, 0.01 * truth.dead_zone);
      EXPECT_NEAR(r.fit[i][d].speed_limit, truth.valve_speed(), 0.01 * truth.valve_speed());
    }
}

TEST(IdentifyTest, FitGoesIntoTheMachineYaml) {
  const MachineParams hidden = Hidden(7);
  std::mt19937_64 rng(3);
  LogGeneratorOptions o;
  o.axes = {false, true, false, false};  // stick only
  const std::string path = ::testing::TempDir() + "/hyd_ident_log.csv";
  WriteIdentificationLog(path, GenerateIdentificationLog(hidden, o, &rng));
  const MachineParams base;
  const IdentifyResult r = Identify(ReadIdentificationLog(path), base);
  EXPECT_FALSE(r.fit[core::kBoom][0].ok);
  ASSERT_TRUE(r.fit[core::kStick][1].ok);
  const MachineParams out = ApplyIdentification(base, r);
  const std::string yaml = ::testing::TempDir() + "/hyd_ident.yaml";
  SaveMachineParams(out, yaml);
  const MachineParams back = LoadMachineParams(yaml);
  EXPECT_DOUBLE_EQ(back.hydraulics[core::kStick].negative.dead_zone,
                   r.fit[core::kStick][1].dead_zone);
  EXPECT_DOUBLE_EQ(back.hydraulics[core::kStick].positive.speed_limit,
                   r.fit[core::kStick][0].speed_limit);
  // Axes without data keep the base values.
  EXPECT_EQ(back.hydraulics[core::kBoom].positive.dead_zone,
            base.hydraulics[core::kBoom].positive.dead_zone);
  EXPECT_NE(FormatIdentifyResult(r).find("stick"), std::string::npos);
  std::remove(path.c_str());
  std::remove(yaml.c_str());
}

TEST(IdentifyTest, CsvRoundTrip) {
  const std::vector<LogSample> in = {{0.0, core::kBoom, 0.0, 0.1352},
                                     {0.05, core::kBoom, -0.35, 0.13515},
                                     {0.1, core::kSwing, 1.0, -0.25}};
  const std::vector<LogSample> out = ParseIdentificationLog(FormatIdentificationLog(in), "x");
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].axis, in[i].axis);
    EXPECT_NEAR(out[i].time_s, in[i].time_s, 1e-9);
    EXPECT_NEAR(out[i].action, in[i].action, 1e-9);
    EXPECT_NEAR(out[i].position, in[i].position, 1e-9);
  }
  // Column order from the header, comments and extra columns allowed.
  const auto v = ParseIdentificationLog(
      "# comment\naxis,position,note,action,time_s\nstick,0.1,x,0.5,1.0\n", "y");
  ASSERT_EQ(v.size(), 1u);
  EXPECT_EQ(v[0].axis, core::kStick);
  EXPECT_EQ(v[0].action, 0.5);
  EXPECT_EQ(v[0].time_s, 1.0);
}

// Found by fuzz/ident_log_fuzz: a time of 1e300 (a valid finite number in a log) was printed
// into a 128-byte buffer, cut short without its axis, action, position and newline, so the
// written log did not parse.
TEST(IdentifyTest, CsvRoundTripOfHugeValues) {
  const std::vector<LogSample> in = {{1e300, core::kStick, -1.0, -1e300},
                                     {1.7976931348623157e308, core::kStick, 0.5, 2.0}};
  const std::vector<LogSample> out = ParseIdentificationLog(FormatIdentificationLog(in), "x");
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].axis, in[i].axis);
    EXPECT_DOUBLE_EQ(out[i].time_s, in[i].time_s);
    EXPECT_DOUBLE_EQ(out[i].action, in[i].action);
    EXPECT_DOUBLE_EQ(out[i].position, in[i].position);
  }
}

TEST(IdentifyTest, MalformedLogsNameFileLineAndColumn) {
  const std::string head = "time_s,axis,action,position\n";
  std::string m = ErrorOf(head + "0.0,boom,0.1,0.1\n0.05,boom,abc,0.1\n");
  EXPECT_NE(m.find("log.csv:3: column 'action'"), std::string::npos) << m;
  m = ErrorOf(head + "0.0,bom,0.1,0.1\n");
  EXPECT_NE(m.find("log.csv:2: column 'axis'"), std::string::npos) << m;
  m = ErrorOf(head + "0.0,boom,0.1\n");
  EXPECT_NE(m.find("log.csv:2"), std::string::npos) << m;
  EXPECT_NE(m.find("expected 4 fields"), std::string::npos) << m;
  m = ErrorOf("time_s,axis,action\n");
  EXPECT_NE(m.find("log.csv:1: column 'position'"), std::string::npos) << m;
  m = ErrorOf(head + "0.0,boom,1.5,0.1\n");
  EXPECT_NE(m.find("column 'action'"), std::string::npos) << m;
  m = ErrorOf(head + "1.0,boom,0.1,0.1\n0.5,boom,0.1,0.1\n");
  EXPECT_NE(m.find("log.csv:3: column 'time_s'"), std::string::npos) << m;
  m = ErrorOf(head + "0.0,boom,0.1,nan\n");
  EXPECT_NE(m.find("column 'position'"), std::string::npos) << m;
  EXPECT_THROW(ReadIdentificationLog("/nonexistent/log.csv"), std::runtime_error);
  // Too little data to fit anything.
  EXPECT_THROW(Identify(ParseIdentificationLog(head + "0.0,boom,0.5,0.1\n", "z"), MachineParams{}),
               std::invalid_argument);
}

}  // namespace
}  // namespace autodig::hydraulics
