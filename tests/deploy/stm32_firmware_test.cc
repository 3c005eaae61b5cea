// deploy/src/stm32_firmware.cc (the real controller's logic the emulator runs) and the link's
// sign and yaw functions (link_protocol.h), without a pty or a clock: the parser's leniency, the
// mode supervisor, the velocity loop's signs and the telemetry columns as STM32-LINK.md and the
// firmware (Embodied-Construction-Lab/F407, data_celect) define them.
#include "autodig/deploy/stm32_firmware.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "autodig/core/files.h"
#include "autodig/deploy/link_protocol.h"
#include "autodig/hydraulics/machine_params.h"

namespace autodig::deploy {
namespace {

using core::CommandMode;

// ---- Signs and yaw -----------------------------------------------------------------------------

TEST(LinkSigns, VelocityBoomAndStickFlipAndTheSwingIsMirroredInBothSchemas) {
  // The controller's swing angle is the URDF joint (-yaw): positive X1 / swing_radps turns the
  // arm to the right, a positive internal swing (yaw) to the left.
  EXPECT_EQ(WireSigns(CommandMode::kNormalized), (core::AxisArray{1, 1, 1, -1}));
  EXPECT_EQ(WireSigns(CommandMode::kVelocity), (core::AxisArray{-1, -1, 1, -1}));
  const core::AxisArray internal{0.01, -0.02, 0.03, 0.1};
  EXPECT_EQ(InternalToWire(CommandMode::kVelocity, internal),
            (core::AxisArray{-0.01, 0.02, 0.03, -0.1}));
  EXPECT_EQ(InternalToWire(CommandMode::kNormalized, internal),
            (core::AxisArray{0.01, -0.02, 0.03, -0.1}));
  // The firmware frame: velocity boom and stick negated, swing as on the wire.
  EXPECT_EQ(WireToFirmware(CommandMode::kVelocity, {0.01, 0.02, 0.03, 0.1}),
            (core::AxisArray{-0.01, -0.02, 0.03, 0.1}));
  EXPECT_EQ(FirmwareToInternal({0.1, 0.2, 0.3, 0.4}), (core::AxisArray{0.1, 0.2, 0.3, -0.4}));
  EXPECT_DOUBLE_EQ(YawFromReportedSwingDeg(45.0), -core::DegToRad(45.0));
  EXPECT_DOUBLE_EQ(ReportedSwingDegFromYaw(core::DegToRad(-45.0)), 45.0);
  for (CommandMode m : {CommandMode::kNormalized, CommandMode::kVelocity})
    EXPECT_EQ(WireToInternal(m, InternalToWire(m, internal)), internal);
  // No "-0" goes out for a zero.
  EXPECT_FALSE(std::signbit(InternalToWire(CommandMode::kVelocity, {0, 0, 0, 0})[0]));
  // Telemetry: v_ref in the velocity schema's wire signs, pid_out in the firmware frame.
  EXPECT_EQ(TelemetryVRefToInternal({10, -5, 3, 2}), (core::AxisArray{-10, 5, 3, -2}));
  EXPECT_EQ(TelemetryPidOutToInternal({-0.3, 0.2, 0.1, 0.4}),
            (core::AxisArray{-0.3, 0.2, 0.1, -0.4}));
}

TEST(LinkSigns, SwingUnwrap) {
  // At start: the branch nearest 0.
  EXPECT_DOUBLE_EQ(UnwrapSwingDeg(350.0, std::nullopt), -10.0);
  EXPECT_DOUBLE_EQ(UnwrapSwingDeg(10.0, std::nullopt), 10.0);
  EXPECT_DOUBLE_EQ(UnwrapSwingDeg(0.0, std::nullopt), 0.0);
  EXPECT_DOUBLE_EQ(UnwrapSwingDeg(250.0, std::nullopt), -110.0);
  EXPECT_DOUBLE_EQ(UnwrapSwingDeg(110.0, std::nullopt), 110.0);
  EXPECT_DOUBLE_EQ(UnwrapSwingDeg(360.0, std::nullopt), 0.0);  // "360.000" after rounding
  // Continuous across the wrap, both ways.
  std::optional<double> prev;
  std::vector<double> got;
  for (double r : {355.0, 358.0, 359.9, 0.2, 3.0, 7.0, 2.0, 359.0, 340.0}) {
    prev = UnwrapSwingDeg(r, prev);
    got.push_back(*prev);
  }
  const std::vector<double> want{-5.0, -2.0, -0.1, 0.2, 3.0, 7.0, 2.0, -1.0, -20.0};
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < want.size(); ++i) EXPECT_NEAR(got[i], want[i], 1e-9) << i;
  // Beyond 180 of travel it keeps counting (it never jumps).
  EXPECT_NEAR(UnwrapSwingDeg(170.0, -170.0), -190.0, 1e-9);
  EXPECT_FLOAT_EQ(WrapYaw360(-10.0), 350.0f);
  EXPECT_FLOAT_EQ(WrapYaw360(-45.0), 315.0f);
  EXPECT_FLOAT_EQ(WrapYaw360(370.0), 10.0f);
  EXPECT_FLOAT_EQ(WrapYaw360(0.0), 0.0f);
}

// ---- The firmware's parser ---------------------------------------------------------------------

const std::string kV = R"({"schema_version":"stm32_velocity_command.v1",)";
const std::string kAxes = R"("boom_mps":0.01,"stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0)";
const std::string kTail = R"("command_seq":5,"command_source_stamp_ms":7)";

std::string Velocity(const std::string& boom, const std::string& tail = kTail) {
  return kV + R"("boom_mps":)" + boom + R"(,"stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0,)" +
         tail + "}";
}

TEST(FirmwareParser, ReadsWhatEncodeCommandWrites) {
  WireCommand w;
  w.mode = CommandMode::kNormalized;
  w.value = {0.5, -0.25, 0.125, -1.0};
  w.seq = 42;
  w.source_stamp_ms = 4000000000u;
  const auto c = ParseCommandLikeFirmware(EncodeCommand(w));
  ASSERT_TRUE(c);
  EXPECT_EQ(c->mode, CommandMode::kNormalized);
  EXPECT_EQ(c->axis, (std::array<float, 4>{0.5f, -0.25f, 0.125f, -1.0f}));
  EXPECT_EQ(c->seq, 42u);
  EXPECT_EQ(c->source_stamp_ms, 4000000000u);
  w.mode = CommandMode::kVelocity;
  w.value = {0.0123, -0.02, 0.0, 0.3};
  const auto v = ParseCommandLikeFirmware(EncodeCommand(w));
  ASSERT_TRUE(v);
  EXPECT_EQ(v->mode, CommandMode::kVelocity);
  EXPECT_EQ(v->axis, (std::array<float, 4>{0.0123f, -0.02f, 0.0f, 0.3f}));  // floats
}

TEST(FirmwareParser, AcceptsWhatTheRealParserAccepts) {
  struct Case {
    std::string line;
    float boom;
  };
  const std::vector<Case> ok = {
      {kV + kAxes + "," + kTail + R"(,"extra":1})", 0.01f},       // extra key
      {kV + kAxes + "," + kTail + "} trailing text", 0.01f},      // text after the object
      {Velocity("+0.02"), 0.02f},                                 // leading '+'
      {Velocity("0x1p-6"), 0.015625f},                            // hex float
      {Velocity("1e-3"), 0.001f},                                 // exponent
      {Velocity(" 0.03 "), 0.03f},                                // blanks around
      {kV + kAxes + "," + kTail + R"(,"boom_mps":0.5})", 0.01f},  // first one wins
      {R"({"boom_mps":0.04,"schema_version":"stm32_velocity_command.v1","stick_mps":0,)"
       R"("bucket_mps":0,"swing_radps":0,"command_seq":1,"command_source_stamp_ms":0})",
       0.04f},  // any key order
      {Velocity("0.01", R"("command_seq": +5,"command_source_stamp_ms":7)"), 0.01f},
  };
  for (const Case& c : ok) {
    const auto p = ParseCommandLikeFirmware(c.line);
    ASSERT_TRUE(p) << c.line;
    EXPECT_FLOAT_EQ(p->axis[0], c.boom) << c.line;
  }
}

TEST(FirmwareParser, RejectsWhatTheRealParserRejects) {
  const std::vector<std::string> bad = {
      "",
      "not json",
      Velocity("1e999"),  // out of range
      Velocity("1e-50"),  // underflow: strtof reports ERANGE
      Velocity("NaN"),
      Velocity("nan"),
      Velocity("inf"),
      Velocity("0.1oops"),                      // not followed by ',' or '}'
      Velocity("\"0.1\""),                      // a string
      kV + kAxes + "," + R"("command_seq":5)",  // missing field
      kV + R"("boom_mps":0.0,"stick_mps":0.0,"bucket_mps":0.0,)" + kTail + "}",  // no swing
      kV + R"("boom_mps":0.01,"stick_mps":0.0,"bucket_mps":0.0,"swing_radps":0.0,"command_seq":5)",
      Velocity("0.0", R"("command_seq":-1,"command_source_stamp_ms":7)"),
      Velocity("0.0", R"("command_seq":1.5,"command_source_stamp_ms":7)"),
      Velocity("0.0", R"("command_seq":4294967296,"command_source_stamp_ms":7)"),
      R"({"schema_version":"stm32_velocity_command.v9",)" + kAxes + "," + kTail + "}",
      R"({"schema_version":"stm32_manual_command.v1","X1":0.0,"Y1":0.0,"Z1":0.0,"X2":0.0,)"
      R"("Y2":0.0,"command_seq":0,"command_source_stamp_ms":0})",  // no Z2
  };
  for (const std::string& l : bad) EXPECT_FALSE(ParseCommandLikeFirmware(l)) << l;
  // A value truncated at the end of the frame (no terminator).
  EXPECT_FALSE(
      ParseCommandLikeFirmware(kV + kAxes + R"(,"command_seq":5,"command_source_stamp_ms":7)"));
}

TEST(FirmwareParser, ZeroClaims) {
  FirmwareCommand c;
  c.mode = CommandMode::kVelocity;
  c.axis = {1e-6f, -1e-6f, 0, 5e-7f};
  EXPECT_TRUE(FirmwareIsZero(c));  // |v| <= 1e-6 counts as zero
  c.axis[0] = 2e-6f;
  EXPECT_FALSE(FirmwareIsZero(c));
  c.mode = CommandMode::kNormalized;
  c.axis = {0.15f, -0.1f, 0.05f, -0.15f};
  c.aux = {0.1f, -0.15f};
  EXPECT_TRUE(FirmwareIsZero(c));  // inside the 0.15 dead zone: a claim
  c.axis[1] = 0.2f;
  EXPECT_FALSE(FirmwareIsZero(c));
  c.axis[1] = 0;
  c.aux[0] = 0.3f;  // a track
  EXPECT_FALSE(FirmwareIsZero(c));
}

// ---- The controller and its telemetry ----------------------------------------------------------

std::string Cmd(CommandMode mode, core::AxisArray wire, std::uint32_t seq) {
  WireCommand w;
  w.mode = mode;
  w.value = wire;
  w.seq = seq;
  return EncodeCommand(w) + "\n";
}

class FirmwareTest : public ::testing::Test {
 protected:
  FirmwareTest()
      : fw_(FirmwareParamsFrom(
            hydraulics::LoadMachineParams(core::AssetPath("machines/real.yaml")))) {
    s_.length_cmm = {13500, 14000, 11000};
    s_.sensor_seq = 1;
  }
  // Sends `line` at t_ms, runs a control step and returns the row.
  TelemetryRow Step(const std::string& line) {
    if (!line.empty()) fw_.Receive(line, t_);
    fw_.Control(t_, s_);
    TelemetryRow r = fw_.Telemetry(t_, s_);
    t_ += 50;
    return r;
  }
  Stm32Firmware fw_;
  FirmwareSensors s_;
  std::uint32_t t_ = 1000;
  std::uint32_t seq_ = 0;
};

TEST_F(FirmwareTest, BootIsSafeZeroWithNeutralOutputs) {
  const TelemetryRow r = Step("");
  EXPECT_EQ(r.control_mode, 3u);
  EXPECT_EQ(r.control_enabled, 0u);
  EXPECT_EQ(r.command_valid, 0u);
  EXPECT_EQ(r.command_timed_out, 0u);  // no command received yet
  EXPECT_EQ(r.fault_flags, 0u);
  EXPECT_EQ(r.command_age_ms, 0u);  // the firmware: 0 until the first command
  EXPECT_EQ(r.pump_percent, 0.0);
  EXPECT_EQ(r.swing_percent, 0.0);
  for (std::uint32_t p : r.pwm) EXPECT_EQ(p, 306u);  // PCA9685 counts, 1500 us
  for (double v : r.valve_deg) EXPECT_EQ(v, 90.0);
  EXPECT_EQ(r.homing_complete, 1u);
  EXPECT_EQ(r.estop, 0u);
  EXPECT_EQ(ServoAngleToCount(90.0f), 306u);
  EXPECT_EQ(EscPercentToCount(-30.0f), 245u);  // 1200 us
}

TEST_F(FirmwareTest, VelocityLoopSignsAndTelemetry) {
  TelemetryRow r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.control_mode, 2u);
  EXPECT_EQ(r.control_enabled, 1u);
  EXPECT_EQ(r.command_age_ms, 0u);
  // A zero target: exactly zero output, neutral valves, pump off.
  for (double v : r.pid_out) EXPECT_EQ(v, 0.0);
  for (std::uint32_t p : r.pwm) EXPECT_EQ(p, 306u);
  EXPECT_EQ(r.pump_percent, 0.0);

  // boom_mps = +0.01 on the wire: the loop's target is -10 mm/s (shortening) against the
  // encoder speed (at rest: ff -10/30 + kp * -10 = -0.3633).
  r = Step(Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0}, ++seq_));
  EXPECT_NEAR(fw_.status(t_).target[0], -10.0, 1e-4);
  EXPECT_NEAR(r.v_ref[0], 10.0, 1e-4);  // printed as 1000 x the command (see the report)
  EXPECT_NEAR(r.pid_out[0], -0.363333, 1e-4);
  EXPECT_LT(fw_.valve()[0], 0.0);          // the boom valve shortens
  EXPECT_GE(r.valve_deg[0], 73.0 - 1e-3);  // its negative band
  EXPECT_LE(r.valve_deg[0], 78.0 + 1e-3);
  EXPECT_EQ(r.pump_percent, -30.0);
  for (double a : r.command_action) EXPECT_EQ(a, 0.0);  // 0 in velocity mode
  EXPECT_EQ(r.limit_mask, 0u);
  EXPECT_EQ(r.command_age_ms, 0u);

  // Each axis at +0.01 (swing +0.1 rad/s): targets -10, -10, +10 mm/s, +5.73 deg/s; outputs as
  // the firmware's own test has them.
  r = Step(Cmd(CommandMode::kVelocity, {0.01, 0.01, 0.01, 0.1}, ++seq_));
  const auto st = fw_.status(t_);
  EXPECT_NEAR(st.target[0], -10.0, 1e-4);
  EXPECT_NEAR(st.target[1], -10.0, 1e-4);
  EXPECT_NEAR(st.target[2], 10.0, 1e-4);
  EXPECT_NEAR(st.target[3], 5.729578, 1e-4);
  EXPECT_NEAR(r.pid_out[0], -0.363333, 1e-4);
  EXPECT_NEAR(r.pid_out[1], -0.265294, 1e-4);
  EXPECT_NEAR(r.pid_out[2], 0.193934, 1e-4);
  EXPECT_NEAR(r.pid_out[3], 0.171887, 1e-4);
  EXPECT_NEAR(r.v_ref[2], 10.0, 1e-4);
  EXPECT_NEAR(r.v_ref[3], 5.729578, 1e-3);
  EXPECT_GT(fw_.valve()[2], 0.0);  // bucket: positive = shortening, as in manual X2

  // The loop closes on the measured speed: boom shortening at 10 mm/s is on target.
  s_.speed_cmmps[0] = -1000;
  r = Step(Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0}, ++seq_));
  EXPECT_NEAR(r.pid_out[0], -1.0 / 3.0, 1e-4);
  // A pid output inside the 0.15 dead zone closes the valve (the servo map's dead zone).
  s_.speed_cmmps[0] = 0;
  r = Step(Cmd(CommandMode::kVelocity, {0.001, 0, 0, 0}, ++seq_));
  EXPECT_NEAR(r.pid_out[0], -0.0363333, 1e-5);
  EXPECT_EQ(fw_.valve()[0], 0.0);
  EXPECT_EQ(r.valve_deg[0], 90.0);
}

TEST_F(FirmwareTest, LimitsZeroTheTargetAndSetTheMaskOnlyWhenTheyAct) {
  Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  s_.length_cmm[0] = 19000;  // the boom at its long end
  // Shortening is allowed (wire +), no mask.
  TelemetryRow r = Step(Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.limit_mask, 0u);
  EXPECT_NE(r.pid_out[0], 0.0);
  // Lengthening (wire -) is limited: target 0, output 0, bit 0.
  r = Step(Cmd(CommandMode::kVelocity, {-0.01, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.limit_mask, 1u);
  EXPECT_EQ(r.v_ref[0], 0.0);
  EXPECT_EQ(r.pid_out[0], 0.0);
  EXPECT_EQ(fw_.valve()[0], 0.0);
  // Bucket at its short end, shortening (wire +): bit 2.
  s_.length_cmm[2] = 6000;
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0.01, 0}, ++seq_));
  EXPECT_EQ(r.limit_mask, 4u);
  EXPECT_EQ(r.v_ref[2], 0.0);
  // Swing at +110 deg: increasing yaw limited (bit 3); the yaw taken in (-180, 180].
  s_.yaw_deg = 110.0f;
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0.1}, ++seq_));
  EXPECT_EQ(r.limit_mask, 8u);
  s_.yaw_deg = 250.0f;  // -110
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, -0.1}, ++seq_));
  EXPECT_EQ(r.limit_mask, 8u);
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0.1}, ++seq_));
  EXPECT_EQ(r.limit_mask, 0u);
  EXPECT_GT(r.v_ref[3], 0.0);
  // A zero command: nothing limited.
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.limit_mask, 0u);
}

TEST_F(FirmwareTest, TimeoutAndRejectionAreTheIdleFlagUntilTheNextValidCommand) {
  Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  TelemetryRow r = Step(Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.fault_flags, 0u);
  // Nothing for > 300 ms: safe zero, command_timed_out 1, fault bit 0x10, outputs neutral.
  for (int i = 0; i < 6; ++i) r = Step("");
  EXPECT_EQ(r.control_mode, 2u);  // 300 ms after the command, not yet
  r = Step("");
  EXPECT_EQ(r.control_mode, 3u);
  EXPECT_EQ(r.command_timed_out, 1u);
  EXPECT_EQ(r.fault_flags, kFaultCommandTimeout);
  EXPECT_EQ(r.control_enabled, 0u);
  EXPECT_EQ(r.command_valid, 0u);
  EXPECT_EQ(r.command_age_ms, 350u);
  for (double v : r.v_ref) EXPECT_EQ(v, 0.0);
  for (std::uint32_t p : r.pwm) EXPECT_EQ(p, 306u);
  EXPECT_EQ(fw_.valve(), (core::AxisArray{0, 0, 0, 0}));
  // It stays so: a nonzero command now is rejected (mode 3 needs a claim first).
  r = Step(Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.control_mode, 3u);
  EXPECT_EQ(r.fault_flags, kFaultCommandTimeout);
  EXPECT_EQ(r.dropped_command_frames, 1u);
  // The next claim clears it.
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.control_mode, 2u);
  EXPECT_EQ(r.command_timed_out, 0u);
  EXPECT_EQ(r.fault_flags, 0u);
  EXPECT_EQ(r.command_rx_seq, seq_);
  // A nonzero command of the other mode: rejected, safe zero, the idle flag.
  r = Step(Cmd(CommandMode::kNormalized, {0.5, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.control_mode, 3u);
  EXPECT_EQ(r.command_timed_out, 1u);
  EXPECT_EQ(r.fault_flags, kFaultCommandTimeout);
  EXPECT_EQ(r.dropped_command_frames, 2u);
  EXPECT_EQ(r.command_rx_seq, seq_ - 1);  // not accepted
}

TEST_F(FirmwareTest, DroppedFramesCountParseSequenceAndModeRejections) {
  TelemetryRow r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.dropped_command_frames, 0u);
  r = Step("{not a command}\n");  // parse: safe zero
  EXPECT_EQ(r.dropped_command_frames, 1u);
  EXPECT_EQ(r.control_mode, 3u);
  EXPECT_EQ(fw_.status(t_).parse_failures, 1u);
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.control_mode, 2u);
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, seq_));  // not newer: safe zero
  EXPECT_EQ(r.dropped_command_frames, 2u);
  EXPECT_EQ(r.control_mode, 3u);
  r = Step(Cmd(CommandMode::kVelocity, {0.01, 0, 0, 0}, ++seq_));  // nonzero in safe zero
  EXPECT_EQ(r.dropped_command_frames, 3u);
  EXPECT_EQ(r.control_mode, 3u);
  r = Step(Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_));
  EXPECT_EQ(r.control_mode, 2u);
  // A line longer than 383 bytes: dropped silently, counted, no safe zero.
  const std::string pad(400, ' ');
  std::string longline = Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_);
  longline.insert(1, pad);
  r = Step(longline);
  EXPECT_EQ(r.dropped_command_frames, 4u);
  EXPECT_EQ(r.control_mode, 2u);
  EXPECT_EQ(r.command_rx_seq, seq_ - 1);
  EXPECT_EQ(fw_.status(t_).dropped_frames, 1u);
  // 383 bytes is still a frame (the same command, padded with blanks before the first key).
  std::string exact = Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_);
  exact.insert(1, std::string(383 - (exact.size() - 1), ' '));
  ASSERT_EQ(exact.size(), 384u);
  r = Step(exact);
  EXPECT_EQ(r.command_rx_seq, seq_);
  EXPECT_EQ(r.dropped_command_frames, 4u);
  // A frame split over two reads, and a '\r' anywhere, are fine.
  const std::string split = Cmd(CommandMode::kVelocity, {0, 0, 0, 0}, ++seq_);
  fw_.Receive(split.substr(0, 40) + "\r", t_);
  r = Step(split.substr(40));
  EXPECT_EQ(r.command_rx_seq, seq_);
}

TEST_F(FirmwareTest, ManualModeDeadZoneAndTelemetry) {
  // A claim whose values lie inside the dead zone is a zero claim.
  TelemetryRow r = Step(Cmd(CommandMode::kNormalized, {0.1, -0.15, 0.05, 0.0}, ++seq_));
  EXPECT_EQ(r.control_mode, 1u);
  EXPECT_EQ(r.control_enabled, 1u);
  for (double a : r.command_action) EXPECT_EQ(a, 0.0);  // after the dead zone
  EXPECT_EQ(r.pump_percent, 0.0);
  r = Step(Cmd(CommandMode::kNormalized, {0.6, 0.1, -0.5, 1.0}, ++seq_));
  EXPECT_FLOAT_EQ(float(r.command_action[0]), 0.6f);
  EXPECT_EQ(r.command_action[1], 0.0);
  EXPECT_FLOAT_EQ(float(r.command_action[2]), -0.5f);
  EXPECT_FLOAT_EQ(float(r.command_action[3]), 1.0f);
  // Boom +0.6: 110 + (0.45 / 0.85) * 5 deg; bucket -0.5: 76 - (0.35 / 0.85) * 5 deg.
  EXPECT_NEAR(r.valve_deg[0], 110.0 + 0.45 / 0.85 * 5.0, 1e-3);
  EXPECT_EQ(r.valve_deg[1], 90.0);
  EXPECT_NEAR(r.valve_deg[2], 76.0 - 0.35 / 0.85 * 5.0, 1e-3);
  EXPECT_FLOAT_EQ(float(r.swing_percent), 20.0f);
  EXPECT_EQ(r.pump_percent, -30.0);
  EXPECT_EQ(r.pwm[4], 245u);
  EXPECT_GT(r.pwm[0], 306u);
  EXPECT_LT(r.pwm[2], 306u);
  // The plant's valves: the action after the dead zone, as is (manual = internal signs).
  EXPECT_NEAR(fw_.valve()[0], 0.6, 1e-6);
  EXPECT_EQ(fw_.valve()[1], 0.0);
  EXPECT_NEAR(fw_.valve()[2], -0.5, 1e-6);
  // No velocity loop: v_ref, pid_out, limit_mask 0 (even at a stroke end).
  s_.length_cmm[0] = 19000;
  r = Step(Cmd(CommandMode::kNormalized, {0.6, 0, 0, 0}, ++seq_));
  for (double v : r.v_ref) EXPECT_EQ(v, 0.0);
  for (double v : r.pid_out) EXPECT_EQ(v, 0.0);
  EXPECT_EQ(r.limit_mask, 0u);
  // Tracks (Z1, Z2) are accepted (not modelled).
  EXPECT_TRUE(fw_.Receive(R"({"schema_version":"stm32_manual_command.v1","X1":0.0,"Y1":0.0,)"
                          R"("Z1":0.5,"X2":0.0,"Y2":0.0,"Z2":0.0,"command_seq":)" +
                              std::to_string(++seq_) + R"(,"command_source_stamp_ms":0})" + "\n",
                          t_)
                  .size() == 1);
  EXPECT_EQ(fw_.status(t_).rx_seq, seq_);
}

TEST_F(FirmwareTest, CommandAgeAndStamps) {
  EXPECT_EQ(Step("").command_age_ms, 0u);
  EXPECT_EQ(Step("").command_age_ms, 0u);
  WireCommand w;
  w.mode = CommandMode::kVelocity;
  w.seq = 3;
  w.source_stamp_ms = 777;
  const std::uint32_t at = t_;
  TelemetryRow r = Step(EncodeCommand(w) + "\n");
  EXPECT_EQ(r.command_received_stamp_ms, at);
  EXPECT_EQ(r.command_source_stamp_ms, 777u);
  EXPECT_EQ(r.control_stamp_ms, at);
  r = Step("");
  EXPECT_EQ(r.command_age_ms, 50u);
  r = Step("");
  EXPECT_EQ(r.command_age_ms, 100u);
}

}  // namespace
}  // namespace autodig::deploy
