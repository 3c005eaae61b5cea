// deploy/src/link_protocol.cc: the STM32-LINK.md wire formats, both ways.
#include "autodig/deploy/link_protocol.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <vector>

namespace autodig::deploy {
namespace {

std::vector<std::string> Split(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string f; std::getline(ss, f, ',');) out.push_back(f);
  return out;
}

TEST(CommandCodec, ZeroCommandsAreByteForByteTheContractExamples) {
  WireCommand m;
  m.mode = core::CommandMode::kNormalized;
  EXPECT_EQ(EncodeCommand(m),
            R"({"schema_version":"stm32_manual_command.v1","X1":0.0,"Y1":0.0,"Z1":0.0,"X2":0.0,)"
            R"("Y2":0.0,"Z2":0.0,"command_seq":0,"command_source_stamp_ms":0})");
  WireCommand v;
  v.mode = core::CommandMode::kVelocity;
  EXPECT_EQ(EncodeCommand(v),
            R"({"schema_version":"stm32_velocity_command.v1","boom_mps":0.0,"stick_mps":0.0,)"
            R"("bucket_mps":0.0,"swing_radps":0.0,"command_seq":0,"command_source_stamp_ms":0})");
}

TEST(CommandCodec, ManualAxisMappingIsY2Y1X2X1) {
  WireCommand m;
  m.mode = core::CommandMode::kNormalized;
  m.value = {0.1, -0.2, 0.3, -0.45};  // boom, stick, bucket, swing
  m.seq = 4294967295u;
  m.source_stamp_ms = 123456;
  EXPECT_EQ(EncodeCommand(m),
            R"({"schema_version":"stm32_manual_command.v1","X1":-0.45,"Y1":-0.2,"Z1":0.0,)"
            R"("X2":0.3,"Y2":0.1,"Z2":0.0,"command_seq":4294967295,)"
            R"("command_source_stamp_ms":123456})");
}

TEST(CommandCodec, VelocityValuesInFixedNotation) {
  WireCommand v;
  v.value = {0.0123456789, -0.035, 1e-9, -0.5};
  v.seq = 7;
  EXPECT_EQ(EncodeCommand(v),
            R"({"schema_version":"stm32_velocity_command.v1","boom_mps":0.012346,)"
            R"("stick_mps":-0.035,"bucket_mps":0.0,"swing_radps":-0.5,"command_seq":7,)"
            R"("command_source_stamp_ms":0})");
  EXPECT_EQ(WireRound(-1e-9), 0.0);
  EXPECT_FALSE(std::signbit(WireRound(-1e-9)));
}

TEST(CommandCodec, NonFiniteValueIsRefusedNamingTheKey) {
  WireCommand v;
  v.value[core::kBucket] = std::numeric_limits<double>::quiet_NaN();
  try {
    EncodeCommand(v);
    FAIL() << "expected a throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("bucket_mps"), std::string::npos) << e.what();
  }
}

// Found by fuzz/command_json_fuzz: a value of 1e57 and more was printed into a 64-byte buffer
// (cut short: a different number on the wire), and WireRound overflowed to inf from ~1.8e302
// (an "inf" on the wire). Any finite value must encode and parse back to WireRound of it.
TEST(CommandCodec, HugeFiniteValuesRoundTripExactly) {
  WireCommand m;
  m.mode = core::CommandMode::kNormalized;
  m.value = {1.1307188735114441e62, 2.8523226895910381e61, std::numeric_limits<double>::max(),
             -std::numeric_limits<double>::max()};
  m.aux = {6.0112320434619676e62, 9.007199254740993e9};
  for (double v : m.value) EXPECT_EQ(WireRound(v), v);
  const std::string line = EncodeCommand(m);
  std::string error;
  const auto back = ParseCommand(line, &error);
  ASSERT_TRUE(back.has_value()) << error << "\n" << line;
  for (std::size_t a = 0; a < 4; ++a) EXPECT_EQ(back->value[a], WireRound(m.value[a])) << a;
  for (std::size_t k = 0; k < 2; ++k) EXPECT_EQ(back->aux[k], WireRound(m.aux[k])) << k;
}

TEST(CommandCodec, RoundTripOfRandomCommands) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  for (int i = 0; i < 500; ++i) {
    WireCommand c;
    c.mode = i % 2 ? core::CommandMode::kNormalized : core::CommandMode::kVelocity;
    for (double& x : c.value) x = u(rng) * (i % 3 ? 1.0 : 0.05);
    c.seq = static_cast<std::uint32_t>(rng());
    c.source_stamp_ms = static_cast<std::uint32_t>(rng());
    std::string err;
    const auto back = ParseCommand(EncodeCommand(c), &err);
    ASSERT_TRUE(back) << err;
    EXPECT_EQ(back->mode, c.mode);
    for (int a = 0; a < 4; ++a) EXPECT_EQ(back->value[a], WireRound(c.value[a])) << a;
    EXPECT_EQ(back->seq, c.seq);
    EXPECT_EQ(back->source_stamp_ms, c.source_stamp_ms);
    EXPECT_EQ(back->aux[0], 0.0);
  }
}

TEST(CommandCodec, ParseAcceptsWhitespaceAndKeyOrder) {
  std::string err;
  const auto c =
      ParseCommand(R"( { "command_seq" : 9, "Y2":0.5,"X1":-1,"Y1":0,"Z1":0,"X2":2.5e-1,"Z2":0,)"
                   R"("schema_version":"stm32_manual_command.v1","command_source_stamp_ms":1 } )",
                   &err);
  ASSERT_TRUE(c) << err;
  EXPECT_EQ(c->mode, core::CommandMode::kNormalized);
  EXPECT_EQ(c->value, (core::AxisArray{0.5, 0.0, 0.25, -1.0}));
  EXPECT_EQ(c->seq, 9u);
}

struct BadLine {
  const char* line;
  const char* expect;  // substring of the error
};

TEST(CommandCodec, ParseRejectsMalformedLinesWithAReason) {
  const std::string v = R"("schema_version":"stm32_velocity_command.v1")";
  const std::string tail = R"("command_seq":1,"command_source_stamp_ms":2)";
  const std::string axes = R"("boom_mps":0.0,"stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0)";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"", "expected '{'"},
      {"not json", "expected '{'"},
      {"{" + axes + "," + tail + "}", "missing key \"schema_version\""},
      {R"({"schema_version":"stm32_velocity_command.v9",)" + axes + "," + tail + "}",
       "unknown schema_version"},
      {R"({"schema_version":7,)" + axes + "," + tail + "}", "expected a string"},
      {"{" + v + R"(,"boom_mps":0.0,"stick_mps":0.0,"bucket_mps":0.0,)" + tail + "}",
       "missing key \"swing_radps\""},
      {"{" + v + "," + axes + "," + tail + R"(,"extra":1})", "unexpected key \"extra\""},
      {"{" + v + "," + axes + "," + tail + R"(,"boom_mps":1})", "duplicate key \"boom_mps\""},
      {"{" + v + R"(,"boom_mps":"0.1","stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0,)" + tail +
           "}",
       "boom_mps: expected a number"},
      {"{" + v + R"(,"boom_mps":NaN,"stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0,)" + tail +
           "}",
       "\"boom_mps\": expected a number"},
      {"{" + v + R"(,"boom_mps":1e999,"stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0,)" + tail +
           "}",
       "boom_mps: expected a finite number"},
      {"{" + v + "," + axes + R"(,"command_seq":-1,"command_source_stamp_ms":2})",
       "command_seq: expected an unsigned 32-bit integer"},
      {"{" + v + "," + axes + R"(,"command_seq":1.5,"command_source_stamp_ms":2})",
       "command_seq: expected an unsigned 32-bit integer"},
      {"{" + v + "," + axes + R"(,"command_seq":4294967296,"command_source_stamp_ms":2})",
       "command_seq: expected an unsigned 32-bit integer"},
      {"{" + v + "," + axes + "," + tail + "} x", "unexpected text after"},
      {"{" + v + "," + axes + "," + tail, "expected ',' or '}'"},
      {R"({"schema_version":"stm32_manual_command.v1","X1":0.0,"Y1":0.0,"Z1":0.0,"X2":0.0,)"
       R"("Y2":0.0,"command_seq":0,"command_source_stamp_ms":0})",
       "missing key \"Z2\""},
      {R"({"schema_version":"stm32_manual_command.v1","X1":0.0,"Y1":0.0,"Z1":0.0,"X2":0.0,)"
       R"("Y2":0.0,"Z2":0.0,"boom_mps":0.0,"command_seq":0,"command_source_stamp_ms":0})",
       "unexpected key \"boom_mps\""},
  };
  for (const auto& [line, expect] : cases) {
    std::string err;
    EXPECT_FALSE(ParseCommand(line, &err)) << line;
    EXPECT_NE(err.find(expect), std::string::npos) << "line: " << line << "\nerror: " << err;
  }
}

// The column list of STM32-LINK.md, verbatim.
constexpr const char* kContractColumns =
    "schema_version, control_seq, control_stamp_ms, sensor_seq, sensor_stamp_ms, sensor_is_new, "
    "command_rx_seq, command_source_stamp_ms, command_received_stamp_ms, command_age_ms, "
    "command_action_boom, command_action_stick, command_action_bucket, command_action_swing, "
    "boom_pos_mm, stick_pos_mm, bucket_pos_mm, boom_vel_mmps, stick_vel_mmps, bucket_vel_mmps, "
    "boom_angle_deg, arm_angle_deg, bucket_angle_deg, swing_angle_deg, swing_vel_degps, "
    "boom_v_ref_mmps, stick_v_ref_mmps, bucket_v_ref_mmps, swing_v_ref_degps, "
    "pid_out_boom, pid_out_stick, pid_out_bucket, pid_out_swing, "
    "valve_boom_deg, valve_stick_deg, valve_bucket_deg, swing_percent, pump_percent, "
    "pwm_boom, pwm_stick, pwm_bucket, pwm_swing, pwm_pump, "
    "control_mode, homing_complete, command_valid, command_timed_out, control_enabled, estop, "
    "limit_mask, rs485_ok, dwj_ok, imu_ok, fault_flags, dropped_command_frames";

TEST(TelemetryCodec, HeaderIsTheContractColumnList) {
  std::string expected;
  for (char c : std::string(kContractColumns))
    if (c != ' ') expected += c;
  EXPECT_EQ(TelemetryHeader(), expected);
  EXPECT_EQ(TelemetryColumnCount(), 55u);
  EXPECT_TRUE(IsTelemetryHeader(expected));
  EXPECT_EQ(TelemetryColumnName(54), "dropped_command_frames");
}

TEST(TelemetryCodec, HeaderCheckNamesTheFirstDifference) {
  std::string h = TelemetryHeader();
  const std::string swapped = [&] {
    std::string s = h;
    const auto a = s.find("boom_pos_mm"), b = s.find("stick_pos_mm");
    s.replace(b, 12, "boom_pos_mm");
    s.replace(a, 11, "stick_pos_mm");
    return s;
  }();
  EXPECT_NE(CheckTelemetryHeader(swapped).find("column 15 should be \"boom_pos_mm\""),
            std::string::npos)
      << CheckTelemetryHeader(swapped);
  EXPECT_NE(CheckTelemetryHeader(h + ",extra").find("extra"), std::string::npos);
  EXPECT_NE(CheckTelemetryHeader(h.substr(0, h.rfind(','))).find("dropped_command_frames"),
            std::string::npos);
}

TelemetryRow SampleRow() {
  TelemetryRow r;
  r.control_seq = 4294967295u;
  r.control_stamp_ms = 350;
  r.sensor_seq = 3;
  r.sensor_stamp_ms = 300;
  r.sensor_is_new = 1;
  r.command_rx_seq = 17;
  r.command_action = {0.5, -0.25, 0.0, 1.0};
  r.pos_mm = {135.25, 60.0125, 159.9875};
  r.vel_mmps = {-12.3456, 0.0, 41.9};
  r.arm_angle_deg = 88.1234;
  r.pid_out = {0.12346, -1.0, 0.0, 0.00004};
  r.valve_deg = {112.5, 90.0, 45.0};
  r.pwm = {1625, 1500, 1250, 1500, 1600};
  r.control_mode = 2;
  r.limit_mask = 0x41;
  r.fault_flags = 0;
  return r;
}

TEST(TelemetryCodec, RowFormatIsExact) {
  const std::vector<std::string> f = Split(EncodeTelemetry(SampleRow()));
  ASSERT_EQ(f.size(), 55u);
  EXPECT_EQ(f[0], "stm32_control_telemetry.v2");
  EXPECT_EQ(f[1], "4294967295");
  EXPECT_EQ(f[2], "350");
  EXPECT_EQ(f[6], "17");
  EXPECT_EQ(f[10], "0.500");
  EXPECT_EQ(f[11], "-0.250");
  EXPECT_EQ(f[14], "135.250");
  EXPECT_EQ(f[17], "-12.346");
  EXPECT_EQ(f[21], "88.123");
  EXPECT_EQ(f[29], "0.1235");  // pid_out_* with 4 decimals
  EXPECT_EQ(f[30], "-1.0000");
  EXPECT_EQ(f[32], "0.0000");
  EXPECT_EQ(f[33], "112.500");
  EXPECT_EQ(f[38], "1625");
  EXPECT_EQ(f[43], "2");
  EXPECT_EQ(f[49], "65");
  EXPECT_EQ(f[54], "0");
}

TEST(TelemetryCodec, RoundTrip) {
  const TelemetryRow r = SampleRow();
  const std::string line = EncodeTelemetry(r);
  std::string err;
  const auto back = ParseTelemetry(line, &err);
  ASSERT_TRUE(back) << err;
  EXPECT_EQ(EncodeTelemetry(*back), line);
  EXPECT_EQ(back->control_seq, r.control_seq);
  EXPECT_EQ(back->pwm, r.pwm);
  EXPECT_EQ(back->limit_mask, r.limit_mask);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(back->pos_mm[i], r.pos_mm[i], 5e-4);
  for (int i = 0; i < 4; ++i) EXPECT_NEAR(back->pid_out[i], r.pid_out[i], 5e-5);
}

// Found by fuzz/telemetry_csv_fuzz: a float column of 1e45 and more was printed into a 48-byte
// buffer, cut short (no decimals, the following columns lost in the same snprintf's slot). Any
// finite value must encode into a row that parses back to it.
TEST(TelemetryCodec, HugeFiniteValuesRoundTrip) {
  TelemetryRow row;
  row.arm_angle_deg = 2.718399954737309e45;
  row.pos_mm[0] = -std::numeric_limits<double>::max();
  row.pid_out[2] = std::numeric_limits<double>::max();
  std::string error;
  const auto back = ParseTelemetry(EncodeTelemetry(row), &error);
  ASSERT_TRUE(back.has_value()) << error;
  EXPECT_EQ(back->arm_angle_deg, row.arm_angle_deg);
  EXPECT_EQ(back->pos_mm[0], row.pos_mm[0]);
  EXPECT_EQ(back->pid_out[2], row.pid_out[2]);
  EXPECT_EQ(Split(EncodeTelemetry(row)).size(), TelemetryColumnCount());
}

TEST(TelemetryCodec, StrictParseNamesTheColumn) {
  const std::string good = EncodeTelemetry(SampleRow());
  std::vector<std::string> f = Split(good);
  auto join = [](const std::vector<std::string>& v) {
    std::string s;
    for (std::size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + v[i];
    return s;
  };
  auto error_of = [](const std::string& line) {
    std::string err;
    EXPECT_FALSE(ParseTelemetry(line, &err)) << line;
    return err;
  };
  auto with = [&](std::size_t i, const std::string& text) {
    auto g = f;
    g[i] = text;
    return join(g);
  };
  EXPECT_NE(error_of(with(18, "1.2.3")).find("stick_vel_mmps"), std::string::npos);
  EXPECT_NE(error_of(with(18, "nan")).find("stick_vel_mmps"), std::string::npos);
  EXPECT_NE(error_of(with(18, "")).find("stick_vel_mmps"), std::string::npos);
  EXPECT_NE(error_of(with(3, "-1")).find("sensor_seq"), std::string::npos);
  EXPECT_NE(error_of(with(3, "4294967296")).find("sensor_seq"), std::string::npos);
  EXPECT_NE(error_of(with(43, "2.0")).find("control_mode"), std::string::npos);
  EXPECT_NE(error_of(with(0, "stm32_control_telemetry.v1")).find("schema_version"),
            std::string::npos);
  EXPECT_NE(error_of(good + ",0").find("more than 55 columns"), std::string::npos);
  EXPECT_NE(error_of(good.substr(0, good.rfind(','))).find("dropped_command_frames"),
            std::string::npos);
  const std::vector<std::string> first20(f.begin(), f.begin() + 20);
  EXPECT_NE(error_of(join(first20)).find("55 columns expected, got 20 (missing boom_angle_deg)"),
            std::string::npos)
      << error_of(join(first20));
}

}  // namespace
}  // namespace autodig::deploy
