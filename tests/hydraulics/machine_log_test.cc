// Tests hydraulics/machine_log.h: the real sweeps of data/real-machine and the STM32's
// 55-column telemetry, read into internal signs and SI units.
#include "autodig/hydraulics/machine_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace autodig::hydraulics {
namespace {

const std::string kData = AUTODIG_REAL_MACHINE_DATA;

bool HaveData() { return std::filesystem::exists(kData + "/boom.csv"); }

double Deg(double deg) { return deg * M_PI / 180.0; }

std::string ErrorOf(const std::string& text) {
  try {
    ParseMachineLog(text, "x.csv");
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(MachineLogTest, BoomSweep) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  const MachineLog log = ReadMachineLog(kData + "/boom.csv");
  EXPECT_EQ(log.format, "sweep19");
  // 1418 lines after the header, the last two a host-capture trailer (`host_time,raw_line` and a
  // row whose raw_line is NUL bytes): 1416 controller rows.
  ASSERT_EQ(log.rows.size(), 1416u);
  const MachineLogRow& r = log.rows.front();
  // 19307,0,0,0,-0.6,195.85,121.05,123.78,7.71,0.12,0,81,121.81,158.1,359.483,-0.805,1,1,1
  EXPECT_DOUBLE_EQ(r.time_s, 19.307);
  EXPECT_DOUBLE_EQ(r.action[core::kBoom], -0.6);  // Y2
  EXPECT_DOUBLE_EQ(r.action[core::kStick], 0.0);
  EXPECT_DOUBLE_EQ(r.action[core::kBucket], 0.0);
  EXPECT_DOUBLE_EQ(r.action[core::kSwing], 0.0);
  EXPECT_NEAR(r.position[core::kBoom], 0.19585, 1e-12);
  EXPECT_NEAR(r.position[core::kStick], 0.12105, 1e-12);
  EXPECT_NEAR(r.position[core::kBucket], 0.12378, 1e-12);
  EXPECT_NEAR(r.velocity[core::kBoom], 0.00771, 1e-12);
  EXPECT_NEAR(r.velocity[core::kStick], 0.00012, 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[0], Deg(81.0), 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[1], Deg(121.81), 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[2], Deg(158.1), 1e-12);
  // 359.483 deg of [0, 360) is -0.517 deg.
  EXPECT_NEAR(r.position[core::kSwing], Deg(-0.517), 1e-9);
  EXPECT_NEAR(r.velocity[core::kSwing], Deg(-0.805), 1e-12);
  EXPECT_TRUE(r.encoders_ok && r.adc_ok && r.imu_ok);
  // The yaw stays continuous although the log's swing column crosses 0/360 deg.
  for (std::size_t i = 1; i < log.rows.size(); ++i)
    ASSERT_LT(std::abs(log.rows[i].position[core::kSwing] - log.rows[i - 1].position[core::kSwing]),
              Deg(10.0))
        << i;
  EXPECT_DOUBLE_EQ(log.rows.back().time_s, 196.107);
}

TEST(MachineLogTest, ArmSweep) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  const MachineLog log = ReadMachineLog(kData + "/arm.csv");
  EXPECT_EQ(log.format, "sweep19");
  ASSERT_EQ(log.rows.size(), 1070u);
  const MachineLogRow& r = log.rows.front();
  // 35904,0,0,-0.6,0,143.15,225.4,118.8,0,36.25,0,47.4,69.56,157.8,0.626,0.014,1,1,1
  EXPECT_DOUBLE_EQ(r.time_s, 35.904);
  EXPECT_DOUBLE_EQ(r.action[core::kStick], -0.6);  // Y1
  EXPECT_DOUBLE_EQ(r.action[core::kBoom], 0.0);
  EXPECT_NEAR(r.position[core::kStick], 0.2254, 1e-12);
  EXPECT_NEAR(r.velocity[core::kStick], 0.03625, 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[1], Deg(69.56), 1e-12);
  EXPECT_NEAR(r.position[core::kSwing], Deg(0.626), 1e-12);
}

TEST(MachineLogTest, BucketSweepNamedHeaderAndFlags) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  const MachineLog log = ReadMachineLog(kData + "/bucket.csv");
  EXPECT_EQ(log.format, "sweep19");
  ASSERT_EQ(log.rows.size(), 900u);
  // 288,0,...,0,0,0,0: before the sensors came up.
  const MachineLogRow& r0 = log.rows[0];
  EXPECT_DOUBLE_EQ(r0.time_s, 0.288);
  EXPECT_DOUBLE_EQ(r0.position[core::kBucket], 0.0);
  EXPECT_FALSE(r0.encoders_ok || r0.adc_ok || r0.imu_ok);
  // 388: ADC up first (boom 44.8 deg, bucket 99.3 deg); 491: encoders too (bucket 170.2 mm).
  EXPECT_TRUE(log.rows[1].adc_ok);
  EXPECT_FALSE(log.rows[1].encoders_ok);
  EXPECT_NEAR(log.rows[1].reported_angle_rad[2], Deg(99.3), 1e-12);
  EXPECT_TRUE(log.rows[2].encoders_ok);
  EXPECT_NEAR(log.rows[2].position[core::kBucket], 0.1702, 1e-12);
  // The bucket axis is X2 (positive shortens the bucket cylinder), taken into `bucket`.
  bool saw_bucket = false;
  for (const MachineLogRow& r : log.rows) saw_bucket = saw_bucket || r.action[core::kBucket] != 0;
  EXPECT_TRUE(saw_bucket);
}

TEST(MachineLogTest, ReadsAFolderSorted) {
  if (!HaveData()) GTEST_SKIP() << "no " << kData;
  const std::vector<MachineLog> logs = ReadMachineLogDir(kData);
  ASSERT_EQ(logs.size(), 3u);
  EXPECT_NE(logs[0].path.find("arm.csv"), std::string::npos);
  EXPECT_NE(logs[1].path.find("boom.csv"), std::string::npos);
  EXPECT_NE(logs[2].path.find("bucket.csv"), std::string::npos);
}

const char* kTelemetryHeader =
    "schema_version,control_seq,control_stamp_ms,sensor_seq,sensor_stamp_ms,sensor_is_new,"
    "command_rx_seq,command_source_stamp_ms,command_received_stamp_ms,command_age_ms,"
    "command_action_boom,command_action_stick,command_action_bucket,command_action_swing,"
    "boom_pos_mm,stick_pos_mm,bucket_pos_mm,boom_vel_mmps,stick_vel_mmps,bucket_vel_mmps,"
    "boom_angle_deg,arm_angle_deg,bucket_angle_deg,swing_angle_deg,swing_vel_degps,"
    "boom_v_ref_mmps,stick_v_ref_mmps,bucket_v_ref_mmps,swing_v_ref_degps,"
    "pid_out_boom,pid_out_stick,pid_out_bucket,pid_out_swing,"
    "valve_boom_deg,valve_stick_deg,valve_bucket_deg,swing_percent,pump_percent,"
    "pwm_boom,pwm_stick,pwm_bucket,pwm_swing,pwm_pump,"
    "control_mode,homing_complete,command_valid,command_timed_out,control_enabled,estop,"
    "limit_mask,rs485_ok,dwj_ok,imu_ok,fault_flags,dropped_command_frames\n";

// 55 columns: manual mode, boom +0.8, bucket -0.5, swing at 350 deg (= -10 deg).
const char* kTelemetryRow =
    "stm32_control_telemetry.v2,120,6000,60,5950,1,118,5990,5995,5,"
    "0.800,0.000,-0.500,0.000,"
    "120.500,140.250,110.125,20.400,0.000,-30.200,"
    "55.100,120.300,150.200,350.000,-1.500,"
    "0.000,0.000,0.000,0.000,"
    "0.0000,0.0000,0.0000,0.0000,"
    "112.000,90.000,80.000,0.000,-30.000,"
    "380,306,270,306,250,"
    "1,1,1,0,0,0,"
    "0,1,1,1,0,0\n";

TEST(MachineLogTest, TelemetryRowWithAll55Columns) {
  const MachineLog log = ParseMachineLog(std::string(kTelemetryHeader) + kTelemetryRow, "t.csv");
  EXPECT_EQ(log.format, "telemetry_v2");
  ASSERT_EQ(log.rows.size(), 1u);
  const MachineLogRow& r = log.rows[0];
  EXPECT_DOUBLE_EQ(r.time_s, 6.0);
  EXPECT_DOUBLE_EQ(r.action[core::kBoom], 0.8);
  EXPECT_DOUBLE_EQ(r.action[core::kBucket], -0.5);
  EXPECT_NEAR(r.position[core::kBoom], 0.1205, 1e-12);
  EXPECT_NEAR(r.position[core::kStick], 0.14025, 1e-12);
  EXPECT_NEAR(r.position[core::kBucket], 0.110125, 1e-12);
  EXPECT_NEAR(r.velocity[core::kBoom], 0.0204, 1e-12);
  EXPECT_NEAR(r.velocity[core::kBucket], -0.0302, 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[0], Deg(55.1), 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[1], Deg(120.3), 1e-12);
  EXPECT_NEAR(r.reported_angle_rad[2], Deg(150.2), 1e-12);
  EXPECT_NEAR(r.position[core::kSwing], Deg(-10.0), 1e-9);
  EXPECT_NEAR(r.velocity[core::kSwing], Deg(-1.5), 1e-12);
  EXPECT_TRUE(r.encoders_ok && r.adc_ok && r.imu_ok);

  // Without the header (it is sent once, at boot) the columns are STM32-LINK.md's order.
  const MachineLog bare = ParseMachineLog(kTelemetryRow, "bare.csv");
  ASSERT_EQ(bare.rows.size(), 1u);
  EXPECT_EQ(bare.format, "telemetry_v2");
  EXPECT_DOUBLE_EQ(bare.rows[0].position[core::kBoom], r.position[core::kBoom]);
}

TEST(MachineLogTest, TelemetryUnwrapsTheSwingAndReadsASubset) {
  // A subset header (as `autodig sim` writes): flags absent -> ok.
  const std::string text =
      "schema_version,control_stamp_ms,command_action_boom,command_action_stick,"
      "command_action_bucket,command_action_swing,boom_pos_mm,stick_pos_mm,bucket_pos_mm,"
      "boom_vel_mmps,stick_vel_mmps,bucket_vel_mmps,boom_angle_deg,arm_angle_deg,"
      "bucket_angle_deg,swing_angle_deg,swing_vel_degps\n"
      "stm32_control_telemetry.v2,0,0,0,0,0.3,100,100,100,0,0,0,50,120,150,358.0,20\n"
      "\n"
      "stm32_control_telemetry.v2,50,0,0,0,0.3,100,100,100,0,0,0,50,120,150,359.5,20\n"
      "stm32_control_telemetry.v2,100,0,0,0,0.3,100,100,100,0,0,0,50,120,150,1.0,20\n";
  const MachineLog log = ParseMachineLog(text, "s.csv");
  ASSERT_EQ(log.rows.size(), 3u);
  EXPECT_NEAR(log.rows[0].position[core::kSwing], Deg(-2.0), 1e-9);
  EXPECT_NEAR(log.rows[1].position[core::kSwing], Deg(-0.5), 1e-9);
  EXPECT_NEAR(log.rows[2].position[core::kSwing], Deg(1.0), 1e-9);
  EXPECT_TRUE(log.rows[2].encoders_ok && log.rows[2].adc_ok && log.rows[2].imu_ok);
}

TEST(MachineLogTest, MalformedInputNamesFileLineAndColumn) {
  std::string row = kTelemetryRow;
  row.replace(row.find("120.500"), 7, "12x.500");
  std::string e = ErrorOf(std::string(kTelemetryHeader) + row);
  EXPECT_NE(e.find("x.csv:2: column 'boom_pos_mm': expected a finite number"), std::string::npos)
      << e;
  e = ErrorOf(std::string(kTelemetryHeader) + "stm32_control_telemetry.v2,1,2\n");
  EXPECT_NE(e.find("x.csv:2: column '*': expected 55 telemetry fields, got 3"), std::string::npos)
      << e;
  const std::string sweep_header =
      "field_1,field_2,field_3,field_4,field_5,field_6,field_7,field_8,field_9,field_10,field_11,"
      "field_12,field_13,field_14,field_15,field_16,field_17,field_18,field_19\n";
  e = ErrorOf(sweep_header + "100,0,0,0,1.5,100,100,100,0,0,0,50,120,150,0,0,1,1,1\n");
  EXPECT_NE(e.find("x.csv:2: column 'field_5 = joystick Y2 (boom)': expected an action in [-1, 1]"),
            std::string::npos)
      << e;
  e = ErrorOf(sweep_header + "100,0,0,0,0,100,100,100,0,0,0,50,120,150,0,0,1,2,1\n");
  EXPECT_NE(e.find("column 'field_18 = ADC ok [0/1]': expected a flag 0 or 1"), std::string::npos)
      << e;
  e = ErrorOf("time_s,axis,action,position\n0,boom,0,0.1\n");
  EXPECT_NE(e.find("x.csv:1: column 'time_s': expected a machine log"), std::string::npos) << e;
  e = ErrorOf("\n\n");
  EXPECT_NE(e.find("x.csv:2: column '*': empty file"), std::string::npos) << e;
  EXPECT_EQ(DetectMachineLogFormat("time_s,axis,action,position\n"), "");
  EXPECT_EQ(DetectMachineLogFormat(sweep_header), "sweep19");
  EXPECT_EQ(DetectMachineLogFormat(kTelemetryRow), "telemetry_v2");
}

TEST(MachineLogTest, HostCaptureTrailer) {
  using namespace std::string_literals;  // the NUL bytes stay in the text
  const std::string text =
      "t,x1,x2,y1,y2,s_boom,s_stick,s_bucket,v_boom,v_stick,v_bucket,a_boom,a_stick,a_bucket,"
      "yaw,yaw_rate,rs485_ok,adc_ok,imu_ok\r\n"
      "100,0,0,0,0.9,100,100,100,20,0,0,50,120,150,0,0,1,1,1\r\n"
      "host_time,raw_line\r\n"
      "1785826239.004646,\0\0\r\n"
      "1785826239.104646,200,0,0,0,0.9,102,100,100,20,0,0,50,120,150,0,0,1,1,1\r\n"s;
  const MachineLog log = ParseMachineLog(text, "h.csv");
  ASSERT_EQ(log.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(log.rows[1].time_s, 0.2);
  EXPECT_NEAR(log.rows[1].position[core::kBoom], 0.102, 1e-12);
}

}  // namespace
}  // namespace autodig::hydraulics
