// One literal telemetry row, written out by hand in the column order of
// /work/shared/STM32-LINK.md, parsed by deploy::ParseTelemetry: every one of the 55 columns must
// land in its own field. Every value is distinct (flags included: the parser does not range-check
// them), so two swapped columns (say stick_vel_mmps and bucket_vel_mmps) cannot go unnoticed the
// way they do in an encode/parse round trip, which shares the codec's column table.
#include <gtest/gtest.h>

#include <string>

#include "autodig/deploy/link_protocol.h"

namespace autodig::deploy {
namespace {

// Column index: name = value.
constexpr const char* kRow =
    "stm32_control_telemetry.v2,"  // 0 schema_version
    "1201,"                        // 1 control_seq
    "60050,"                       // 2 control_stamp_ms
    "1199,"                        // 3 sensor_seq
    "60040,"                       // 4 sensor_stamp_ms
    "1,"                           // 5 sensor_is_new
    "877,"                         // 6 command_rx_seq
    "123456,"                      // 7 command_source_stamp_ms
    "60031,"                       // 8 command_received_stamp_ms
    "19,"                          // 9 command_age_ms
    "0.101,"                       // 10 command_action_boom
    "-0.202,"                      // 11 command_action_stick
    "0.303,"                       // 12 command_action_bucket
    "-0.404,"                      // 13 command_action_swing
    "135.111,"                     // 14 boom_pos_mm
    "160.222,"                     // 15 stick_pos_mm
    "140.333,"                     // 16 bucket_pos_mm
    "-11.444,"                     // 17 boom_vel_mmps
    "22.555,"                      // 18 stick_vel_mmps
    "-33.666,"                     // 19 bucket_vel_mmps
    "41.777,"                      // 20 boom_angle_deg
    "97.888,"                      // 21 arm_angle_deg
    "123.999,"                     // 22 bucket_angle_deg
    "351.125,"                     // 23 swing_angle_deg
    "-4.375,"                      // 24 swing_vel_degps
    "12.500,"                      // 25 boom_v_ref_mmps
    "-23.250,"                     // 26 stick_v_ref_mmps
    "34.125,"                      // 27 bucket_v_ref_mmps
    "-5.875,"                      // 28 swing_v_ref_degps
    "-0.1234,"                     // 29 pid_out_boom
    "0.2345,"                      // 30 pid_out_stick
    "-0.3456,"                     // 31 pid_out_bucket
    "0.4567,"                      // 32 pid_out_swing
    "112.125,"                     // 33 valve_boom_deg
    "74.250,"                      // 34 valve_stick_deg
    "101.375,"                     // 35 valve_bucket_deg
    "17.500,"                      // 36 swing_percent
    "-30.000,"                     // 37 pump_percent
    "331,"                         // 38 pwm_boom
    "287,"                         // 39 pwm_stick
    "322,"                         // 40 pwm_bucket
    "298,"                         // 41 pwm_swing
    "410,"                         // 42 pwm_pump
    "2,"                           // 43 control_mode
    "5,"                           // 44 homing_complete
    "6,"                           // 45 command_valid
    "7,"                           // 46 command_timed_out
    "8,"                           // 47 control_enabled
    "9,"                           // 48 estop
    "10,"                          // 49 limit_mask
    "11,"                          // 50 rs485_ok
    "12,"                          // 51 dwj_ok
    "13,"                          // 52 imu_ok
    "48,"                          // 53 fault_flags
    "14";                          // 54 dropped_command_frames

TEST(TelemetryContract, LiteralRowLandsEveryColumnInItsField) {
  std::string err;
  const auto parsed = ParseTelemetry(kRow, &err);
  ASSERT_TRUE(parsed) << err;
  const TelemetryRow& r = *parsed;
  int checked = 1;  // schema_version: accepted above
  auto u = [&](std::uint32_t got, std::uint32_t want, const char* name) {
    EXPECT_EQ(got, want) << name;
    ++checked;
  };
  // Exact comparisons: each literal parses to the nearest double, as does the same literal here.
  auto f = [&](double got, double want, const char* name) {
    EXPECT_EQ(got, want) << name;
    ++checked;
  };
  u(r.control_seq, 1201, "control_seq");
  u(r.control_stamp_ms, 60050, "control_stamp_ms");
  u(r.sensor_seq, 1199, "sensor_seq");
  u(r.sensor_stamp_ms, 60040, "sensor_stamp_ms");
  u(r.sensor_is_new, 1, "sensor_is_new");
  u(r.command_rx_seq, 877, "command_rx_seq");
  u(r.command_source_stamp_ms, 123456, "command_source_stamp_ms");
  u(r.command_received_stamp_ms, 60031, "command_received_stamp_ms");
  u(r.command_age_ms, 19, "command_age_ms");
  f(r.command_action[0], 0.101, "command_action_boom");
  f(r.command_action[1], -0.202, "command_action_stick");
  f(r.command_action[2], 0.303, "command_action_bucket");
  f(r.command_action[3], -0.404, "command_action_swing");
  f(r.pos_mm[0], 135.111, "boom_pos_mm");
  f(r.pos_mm[1], 160.222, "stick_pos_mm");
  f(r.pos_mm[2], 140.333, "bucket_pos_mm");
  f(r.vel_mmps[0], -11.444, "boom_vel_mmps");
  f(r.vel_mmps[1], 22.555, "stick_vel_mmps");
  f(r.vel_mmps[2], -33.666, "bucket_vel_mmps");
  f(r.boom_angle_deg, 41.777, "boom_angle_deg");
  f(r.arm_angle_deg, 97.888, "arm_angle_deg");
  f(r.bucket_angle_deg, 123.999, "bucket_angle_deg");
  f(r.swing_angle_deg, 351.125, "swing_angle_deg");
  f(r.swing_vel_degps, -4.375, "swing_vel_degps");
  f(r.v_ref[0], 12.5, "boom_v_ref_mmps");
  f(r.v_ref[1], -23.25, "stick_v_ref_mmps");
  f(r.v_ref[2], 34.125, "bucket_v_ref_mmps");
  f(r.v_ref[3], -5.875, "swing_v_ref_degps");
  f(r.pid_out[0], -0.1234, "pid_out_boom");
  f(r.pid_out[1], 0.2345, "pid_out_stick");
  f(r.pid_out[2], -0.3456, "pid_out_bucket");
  f(r.pid_out[3], 0.4567, "pid_out_swing");
  f(r.valve_deg[0], 112.125, "valve_boom_deg");
  f(r.valve_deg[1], 74.25, "valve_stick_deg");
  f(r.valve_deg[2], 101.375, "valve_bucket_deg");
  f(r.swing_percent, 17.5, "swing_percent");
  f(r.pump_percent, -30.0, "pump_percent");
  u(r.pwm[0], 331, "pwm_boom");
  u(r.pwm[1], 287, "pwm_stick");
  u(r.pwm[2], 322, "pwm_bucket");
  u(r.pwm[3], 298, "pwm_swing");
  u(r.pwm[4], 410, "pwm_pump");
  u(r.control_mode, 2, "control_mode");
  u(r.homing_complete, 5, "homing_complete");
  u(r.command_valid, 6, "command_valid");
  u(r.command_timed_out, 7, "command_timed_out");
  u(r.control_enabled, 8, "control_enabled");
  u(r.estop, 9, "estop");
  u(r.limit_mask, 10, "limit_mask");
  u(r.rs485_ok, 11, "rs485_ok");
  u(r.dwj_ok, 12, "dwj_ok");
  u(r.imu_ok, 13, "imu_ok");
  u(r.fault_flags, 48, "fault_flags");
  u(r.dropped_command_frames, 14, "dropped_command_frames");
  EXPECT_EQ(checked, 55);
  EXPECT_EQ(TelemetryColumnCount(), 55u);
  // And back: the encoder writes the same literal (3 decimals, 4 for pid_out_*).
  EXPECT_EQ(EncodeTelemetry(r), kRow);
}

}  // namespace
}  // namespace autodig::deploy
