#include "autodig/hydraulics/machine_log.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "autodig/core/files.h"
#include "csv_fields.h"

namespace autodig::hydraulics {
namespace {

constexpr int kSweepColumns = 19;
constexpr const char* kTelemetrySchema = "stm32_control_telemetry.v2";

// STM32-LINK.md "Telemetry", in order.
const std::vector<std::string>& TelemetryColumns() {
  static const std::vector<std::string> cols = {"schema_version",
                                                "control_seq",
                                                "control_stamp_ms",
                                                "sensor_seq",
                                                "sensor_stamp_ms",
                                                "sensor_is_new",
                                                "command_rx_seq",
                                                "command_source_stamp_ms",
                                                "command_received_stamp_ms",
                                                "command_age_ms",
                                                "command_action_boom",
                                                "command_action_stick",
                                                "command_action_bucket",
                                                "command_action_swing",
                                                "boom_pos_mm",
                                                "stick_pos_mm",
                                                "bucket_pos_mm",
                                                "boom_vel_mmps",
                                                "stick_vel_mmps",
                                                "bucket_vel_mmps",
                                                "boom_angle_deg",
                                                "arm_angle_deg",
                                                "bucket_angle_deg",
                                                "swing_angle_deg",
                                                "swing_vel_degps",
                                                "boom_v_ref_mmps",
                                                "stick_v_ref_mmps",
                                                "bucket_v_ref_mmps",
                                                "swing_v_ref_degps",
                                                "pid_out_boom",
                                                "pid_out_stick",
                                                "pid_out_bucket",
                                                "pid_out_swing",
                                                "valve_boom_deg",
                                                "valve_stick_deg",
                                                "valve_bucket_deg",
                                                "swing_percent",
                                                "pump_percent",
                                                "pwm_boom",
                                                "pwm_stick",
                                                "pwm_bucket",
                                                "pwm_swing",
                                                "pwm_pump",
                                                "control_mode",
                                                "homing_complete",
                                                "command_valid",
                                                "command_timed_out",
                                                "control_enabled",
                                                "estop",
                                                "limit_mask",
                                                "rs485_ok",
                                                "dwj_ok",
                                                "imu_ok",
                                                "fault_flags",
                                                "dropped_command_frames"};
  return cols;
}

// data/real-machine/README.md, by position (used in errors when the header is field_N).
const char* kSweepMeaning[kSweepColumns] = {
    "time since boot [ms]", "joystick X1 (swing)", "joystick X2 (bucket)", "joystick Y1 (stick)",
    "joystick Y2 (boom)",   "boom encoder [mm]",   "stick encoder [mm]",   "bucket encoder [mm]",
    "boom speed [mm/s]",    "stick speed [mm/s]",  "bucket speed [mm/s]",  "boom angle [deg]",
    "stick angle [deg]",    "bucket angle [deg]",  "swing yaw [deg]",      "swing rate [deg/s]",
    "RS485 ok [0/1]",       "ADC ok [0/1]",        "IMU ok [0/1]"};

using csv::Fail;
using csv::Trim;

bool IsNumber(const std::string& s) {
  if (s.empty()) return false;
  char* end = nullptr;
  std::strtod(s.c_str(), &end);
  return end == s.c_str() + s.size();
}

using csv::Number;

double Action(const std::string& s, const std::string& name, int line, const std::string& col) {
  const double x = Number(s, name, line, col);
  if (x < -1.0 || x > 1.0) Fail(name, line, col, "expected an action in [-1, 1], got '" + s + "'");
  return x;
}

bool Flag(const std::string& s, const std::string& name, int line, const std::string& col) {
  const double x = Number(s, name, line, col);
  if (x != 0.0 && x != 1.0) Fail(name, line, col, "expected a flag 0 or 1, got '" + s + "'");
  return x == 1.0;
}

// Unwraps the controller's [0, 360) yaw into a continuous angle [deg].
class YawUnwrapper {
 public:
  double Next(double wrapped_deg, bool valid) {
    double ref = have_ ? last_ : 0.0;
    double x = wrapped_deg + 360.0 * std::round((ref - wrapped_deg) / 360.0);
    if (!have_ && x > 180.0) x -= 360.0;  // first sample: into (-180, 180]
    if (valid) {
      last_ = x;
      have_ = true;
    }
    return x;
  }

 private:
  bool have_ = false;
  double last_ = 0.0;
};

bool IsHostCaptureHeader(const std::vector<std::string>& f) {
  return f.size() == 2 && f[0] == "host_time" && f[1] == "raw_line";
}

class SweepParser {
 public:
  SweepParser(std::string name, std::vector<std::string> header)
      : name_(std::move(name)), header_(std::move(header)) {}

  void Row(const std::vector<std::string>& f, int line, std::vector<MachineLogRow>* rows) {
    if (int(f.size()) != kSweepColumns)
      Fail(name_, line, "*",
           "expected " + std::to_string(kSweepColumns) + " fields of the sweep layout, got " +
               std::to_string(f.size()));
    auto num = [&](int i) { return Number(f[i], name_, line, Label(i)); };
    MachineLogRow r;
    r.time_s = 1e-3 * num(0);
    // [boom, stick, bucket, swing] = [Y2, Y1, X2, X1] = fields 5, 4, 3, 2.
    const int action_field[4] = {4, 3, 2, 1};
    for (int a = 0; a < 4; ++a)
      r.action[a] = Action(f[action_field[a]], name_, line, Label(action_field[a]));
    for (int a = 0; a < 3; ++a) {
      r.position[a] = 1e-3 * num(5 + a);
      r.velocity[a] = 1e-3 * num(8 + a);
      r.reported_angle_rad[a] = core::DegToRad(num(11 + a));
    }
    r.encoders_ok = Flag(f[16], name_, line, Label(16));
    r.adc_ok = Flag(f[17], name_, line, Label(17));
    r.imu_ok = Flag(f[18], name_, line, Label(18));
    r.position[core::kSwing] = core::DegToRad(yaw_.Next(num(14), r.imu_ok));
    r.velocity[core::kSwing] = core::DegToRad(num(15));
    if (!rows->empty() && r.time_s < rows->back().time_s)
      Fail(name_, line, Label(0), "time goes backwards");
    rows->push_back(r);
  }

 private:
  std::string Label(int i) const {
    return header_[i] == kSweepMeaning[i] ? header_[i] : header_[i] + " = " + kSweepMeaning[i];
  }
  std::string name_;
  std::vector<std::string> header_;
  YawUnwrapper yaw_;
};

class TelemetryParser {
 public:
  TelemetryParser(std::string name, std::vector<std::string> header, int line)
      : name_(std::move(name)), header_(std::move(header)) {
    auto find = [&](const std::string& c) {
      const auto it = std::find(header_.begin(), header_.end(), c);
      return it == header_.end() ? -1 : int(it - header_.begin());
    };
    const char* required[] = {
        "schema_version",       "control_stamp_ms",      "command_action_boom",
        "command_action_stick", "command_action_bucket", "command_action_swing",
        "boom_pos_mm",          "stick_pos_mm",          "bucket_pos_mm",
        "boom_vel_mmps",        "stick_vel_mmps",        "bucket_vel_mmps",
        "boom_angle_deg",       "arm_angle_deg",         "bucket_angle_deg",
        "swing_angle_deg",      "swing_vel_degps"};
    for (const char* c : required) {
      const int i = find(c);
      if (i < 0) Fail(name_, line, c, "missing from the telemetry header (STM32-LINK.md names it)");
      idx_[c] = i;
    }
    rs485_ = find("rs485_ok");
    adc_ = find("adc_ok");
    if (adc_ < 0) adc_ = find("dwj_ok");  // dwj: the potentiometers (ADC)
    imu_ = find("imu_ok");
  }

  const std::vector<std::string>& header() const { return header_; }

  void Row(const std::vector<std::string>& f, int line, std::vector<MachineLogRow>* rows) {
    if (f.size() != header_.size())
      Fail(name_, line, "*",
           "expected " + std::to_string(header_.size()) + " telemetry fields, got " +
               std::to_string(f.size()));
    if (f[I("schema_version")] != kTelemetrySchema)
      Fail(
          name_, line, "schema_version",
          std::string("expected '") + kTelemetrySchema + "', got '" + f[I("schema_version")] + "'");
    auto num = [&](const char* c) { return Number(f[I(c)], name_, line, c); };
    MachineLogRow r;
    r.time_s = 1e-3 * num("control_stamp_ms");
    const char* action[4] = {"command_action_boom", "command_action_stick", "command_action_bucket",
                             "command_action_swing"};
    const char* pos[3] = {"boom_pos_mm", "stick_pos_mm", "bucket_pos_mm"};
    const char* vel[3] = {"boom_vel_mmps", "stick_vel_mmps", "bucket_vel_mmps"};
    const char* ang[3] = {"boom_angle_deg", "arm_angle_deg", "bucket_angle_deg"};
    for (int a = 0; a < 4; ++a) r.action[a] = Action(f[I(action[a])], name_, line, action[a]);
    for (int a = 0; a < 3; ++a) {
      r.position[a] = 1e-3 * num(pos[a]);
      r.velocity[a] = 1e-3 * num(vel[a]);
      r.reported_angle_rad[a] = core::DegToRad(num(ang[a]));
    }
    auto flag = [&](int i) { return i < 0 ? true : Flag(f[i], name_, line, header_[i]); };
    r.encoders_ok = flag(rs485_);
    r.adc_ok = flag(adc_);
    r.imu_ok = flag(imu_);
    r.position[core::kSwing] = core::DegToRad(yaw_.Next(num("swing_angle_deg"), r.imu_ok));
    r.velocity[core::kSwing] = core::DegToRad(num("swing_vel_degps"));
    rows->push_back(r);
  }

 private:
  int I(const char* c) const { return idx_.at(c); }
  std::string name_;
  std::vector<std::string> header_;
  std::map<std::string, int> idx_;
  int rs485_ = -1, adc_ = -1, imu_ = -1;
  YawUnwrapper yaw_;
};

std::string DetectFromFields(const std::vector<std::string>& f) {
  if (!f.empty() && (f[0] == "schema_version" || f[0] == kTelemetrySchema)) return "telemetry_v2";
  if (int(f.size()) == kSweepColumns) return "sweep19";
  return "";
}

}  // namespace

std::string DetectMachineLogFormat(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const std::string t = Trim(line);
    if (t.empty()) continue;
    return DetectFromFields(csv::Split(t));
  }
  return "";
}

MachineLog ParseMachineLog(const std::string& text, const std::string& name) {
  MachineLog log;
  log.path = name;
  std::istringstream in(text);
  std::string line;
  int lineno = 0;
  std::unique_ptr<SweepParser> sweep;
  std::unique_ptr<TelemetryParser> telemetry;
  bool host_capture = false;
  while (std::getline(in, line)) {
    ++lineno;
    const std::string t = Trim(line);
    if (t.empty()) continue;
    std::vector<std::string> f = csv::Split(t);
    if (log.format.empty()) {
      log.format = DetectFromFields(f);
      if (log.format.empty())
        Fail(name, lineno, f[0],
             "expected a machine log: the 19-column sweep header (field_1..field_19, see "
             "data/real-machine/README.md) or the STM32 telemetry header / rows beginning with " +
                 std::string(kTelemetrySchema) + ", got " + std::to_string(f.size()) + " columns");
      if (log.format == "sweep19") {
        const bool headerless = std::all_of(f.begin(), f.end(), IsNumber);
        std::vector<std::string> header(kSweepColumns);
        for (int i = 0; i < kSweepColumns; ++i)
          header[i] = headerless ? "field_" + std::to_string(i + 1) : f[i];
        sweep = std::make_unique<SweepParser>(name, header);
        if (!headerless) continue;
      } else {
        const bool has_header = f[0] == "schema_version";
        telemetry =
            std::make_unique<TelemetryParser>(name, has_header ? f : TelemetryColumns(), lineno);
        if (has_header) continue;
      }
    }
    if (IsHostCaptureHeader(f)) {
      host_capture = true;
      continue;
    }
    if (host_capture) {
      // host_time,raw_line: the controller's line after the first comma (empty: nothing read).
      const std::size_t comma = t.find(',');
      const std::string raw = comma == std::string::npos ? "" : Trim(t.substr(comma + 1));
      if (raw.empty()) continue;
      f = csv::Split(raw);
    }
    if (telemetry && f[0] == "schema_version") {
      if (f != telemetry->header())
        Fail(name, lineno, "schema_version",
             "a repeated telemetry header must name the same columns as the first one");
      continue;
    }
    if (sweep)
      sweep->Row(f, lineno, &log.rows);
    else
      telemetry->Row(f, lineno, &log.rows);
  }
  if (log.format.empty()) Fail(name, lineno, "*", "empty file, expected a machine log");
  return log;
}

MachineLog ReadMachineLog(const std::string& path) {
  return ParseMachineLog(core::ReadFile(path), path);
}

std::vector<MachineLog> ReadMachineLogDir(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  std::vector<std::string> files;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec))
    if (it->path().extension() == ".csv" && it->is_regular_file()) files.push_back(it->path());
  if (ec) throw std::runtime_error(dir + ": cannot read the folder: " + ec.message());
  if (files.empty()) throw std::runtime_error(dir + ": no *.csv machine logs in the folder");
  std::sort(files.begin(), files.end());
  std::vector<MachineLog> logs;
  for (const std::string& f : files) logs.push_back(ReadMachineLog(f));
  return logs;
}

}  // namespace autodig::hydraulics
