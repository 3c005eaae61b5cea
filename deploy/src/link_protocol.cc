#include "autodig/deploy/link_protocol.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <vector>

namespace autodig::deploy {
namespace {

// ---- Commands ------------------------------------------------------------------------------

// Wire keys of each schema's numeric fields, in wire order, and where each one goes.
struct KeyDef {
  const char* name;
  enum { kAxis, kAux, kSeq, kStamp } kind;
  int index;  // axis index (kAxis) or aux index (kAux)
};
// Manual: [boom, stick, bucket, swing] = [Y2, Y1, X2, X1]; Z1, Z2 auxiliary.
constexpr KeyDef kManualKeys[] = {
    {"X1", KeyDef::kAxis, core::kSwing},
    {"Y1", KeyDef::kAxis, core::kStick},
    {"Z1", KeyDef::kAux, 0},
    {"X2", KeyDef::kAxis, core::kBucket},
    {"Y2", KeyDef::kAxis, core::kBoom},
    {"Z2", KeyDef::kAux, 1},
    {"command_seq", KeyDef::kSeq, 0},
    {"command_source_stamp_ms", KeyDef::kStamp, 0},
};
constexpr KeyDef kVelocityKeys[] = {
    {"boom_mps", KeyDef::kAxis, core::kBoom},
    {"stick_mps", KeyDef::kAxis, core::kStick},
    {"bucket_mps", KeyDef::kAxis, core::kBucket},
    {"swing_radps", KeyDef::kAxis, core::kSwing},
    {"command_seq", KeyDef::kSeq, 0},
    {"command_source_stamp_ms", KeyDef::kStamp, 0},
};

void AppendFixed(std::string* out, double v) {
  // Fixed notation of any finite double: up to 309 digits before the point (DBL_MAX).
  char buf[400];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", kCommandDecimals, WireRound(v));
  std::string s(buf, std::size_t(n));
  // Trim trailing zeros, keep one decimal ("0.0", "0.25", "-0.0123").
  while (s.size() > 2 && s.back() == '0' && s[s.size() - 2] != '.') s.pop_back();
  *out += s;
}

// A tiny strict reader for one flat JSON object of string and number values.
struct JsonField {
  std::string key;
  bool is_string = false;
  std::string text;  // string contents, or the number's literal text
};

bool IsWs(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\n'; }

class FlatJsonReader {
 public:
  explicit FlatJsonReader(std::string_view s) : s_(s) {}

  bool Read(std::vector<JsonField>* fields, std::string* error) {
    SkipWs();
    if (!Eat('{')) return Fail("expected '{' at the start of the line", error);
    SkipWs();
    if (Eat('}')) return Finish(error);
    for (;;) {
      JsonField f;
      SkipWs();
      if (!ReadString(&f.key)) return Fail("expected a quoted key", error);
      SkipWs();
      if (!Eat(':')) return Fail("expected ':' after key \"" + f.key + "\"", error);
      SkipWs();
      if (Peek() == '"') {
        f.is_string = true;
        if (!ReadString(&f.text)) return Fail("unterminated string for \"" + f.key + "\"", error);
      } else if (!ReadNumber(&f.text)) {
        return Fail("key \"" + f.key + "\": expected a number", error);
      }
      fields->push_back(std::move(f));
      SkipWs();
      if (Eat(',')) continue;
      if (Eat('}')) return Finish(error);
      return Fail("expected ',' or '}' after key \"" + fields->back().key + "\"", error);
    }
  }

 private:
  char Peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  bool Eat(char c) {
    if (Peek() != c || i_ >= s_.size()) return false;
    ++i_;
    return true;
  }
  void SkipWs() {
    while (i_ < s_.size() && IsWs(s_[i_])) ++i_;
  }
  bool Finish(std::string* error) {
    SkipWs();
    if (i_ != s_.size()) return Fail("unexpected text after the closing '}'", error);
    return true;
  }
  static bool Fail(const std::string& why, std::string* error) {
    if (error) *error = why;
    return false;
  }
  // Strings without escapes (the contract has none); a backslash or control char is refused.
  bool ReadString(std::string* out) {
    if (!Eat('"')) return false;
    const std::size_t start = i_;
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\' || static_cast<unsigned char>(s_[i_]) < 0x20) return false;
      ++i_;
    }
    if (i_ >= s_.size()) return false;
    *out = std::string(s_.substr(start, i_ - start));
    ++i_;
    return true;
  }
  // JSON number grammar: -?(0|[1-9][0-9]*)(\.[0-9]+)?([eE][+-]?[0-9]+)?
  bool ReadNumber(std::string* out) {
    const std::size_t start = i_;
    auto digit = [&] { return i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9'; };
    Eat('-');
    if (Peek() == '0') {
      ++i_;
    } else if (digit()) {
      while (digit()) ++i_;
    } else {
      return false;
    }
    if (Eat('.')) {
      if (!digit()) return false;
      while (digit()) ++i_;
    }
    if (Peek() == 'e' || Peek() == 'E') {
      ++i_;
      if (Peek() == '+' || Peek() == '-') ++i_;
      if (!digit()) return false;
      while (digit()) ++i_;
    }
    *out = std::string(s_.substr(start, i_ - start));
    return true;
  }

  std::string_view s_;
  std::size_t i_ = 0;
};

bool ParseU32(std::string_view text, std::uint32_t* out) {
  if (text.empty()) return false;
  std::uint32_t v = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size()) return false;
  *out = v;
  return true;
}

bool ParseFiniteDouble(std::string_view text, double* out) {
  if (text.empty()) return false;
  double v = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || p != text.data() + text.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

// ---- Telemetry -----------------------------------------------------------------------------

enum class ColKind { kSchema, kUint, kFloat3, kFloat4 };
struct ColumnDef {
  const char* name;
  ColKind kind;
  std::uint32_t* (*u)(TelemetryRow&);
  double* (*f)(TelemetryRow&);
};

#define AD_U(field) [](TelemetryRow& r) -> std::uint32_t* { return &r.field; }, nullptr
#define AD_F(field) nullptr, [](TelemetryRow& r) -> double* { return &r.field; }

const ColumnDef kColumns[] = {
    {"schema_version", ColKind::kSchema, nullptr, nullptr},
    {"control_seq", ColKind::kUint, AD_U(control_seq)},
    {"control_stamp_ms", ColKind::kUint, AD_U(control_stamp_ms)},
    {"sensor_seq", ColKind::kUint, AD_U(sensor_seq)},
    {"sensor_stamp_ms", ColKind::kUint, AD_U(sensor_stamp_ms)},
    {"sensor_is_new", ColKind::kUint, AD_U(sensor_is_new)},
    {"command_rx_seq", ColKind::kUint, AD_U(command_rx_seq)},
    {"command_source_stamp_ms", ColKind::kUint, AD_U(command_source_stamp_ms)},
    {"command_received_stamp_ms", ColKind::kUint, AD_U(command_received_stamp_ms)},
    {"command_age_ms", ColKind::kUint, AD_U(command_age_ms)},
    {"command_action_boom", ColKind::kFloat3, AD_F(command_action[0])},
    {"command_action_stick", ColKind::kFloat3, AD_F(command_action[1])},
    {"command_action_bucket", ColKind::kFloat3, AD_F(command_action[2])},
    {"command_action_swing", ColKind::kFloat3, AD_F(command_action[3])},
    {"boom_pos_mm", ColKind::kFloat3, AD_F(pos_mm[0])},
    {"stick_pos_mm", ColKind::kFloat3, AD_F(pos_mm[1])},
    {"bucket_pos_mm", ColKind::kFloat3, AD_F(pos_mm[2])},
    {"boom_vel_mmps", ColKind::kFloat3, AD_F(vel_mmps[0])},
    {"stick_vel_mmps", ColKind::kFloat3, AD_F(vel_mmps[1])},
    {"bucket_vel_mmps", ColKind::kFloat3, AD_F(vel_mmps[2])},
    {"boom_angle_deg", ColKind::kFloat3, AD_F(boom_angle_deg)},
    {"arm_angle_deg", ColKind::kFloat3, AD_F(arm_angle_deg)},
    {"bucket_angle_deg", ColKind::kFloat3, AD_F(bucket_angle_deg)},
    {"swing_angle_deg", ColKind::kFloat3, AD_F(swing_angle_deg)},
    {"swing_vel_degps", ColKind::kFloat3, AD_F(swing_vel_degps)},
    {"boom_v_ref_mmps", ColKind::kFloat3, AD_F(v_ref[0])},
    {"stick_v_ref_mmps", ColKind::kFloat3, AD_F(v_ref[1])},
    {"bucket_v_ref_mmps", ColKind::kFloat3, AD_F(v_ref[2])},
    {"swing_v_ref_degps", ColKind::kFloat3, AD_F(v_ref[3])},
    {"pid_out_boom", ColKind::kFloat4, AD_F(pid_out[0])},
    {"pid_out_stick", ColKind::kFloat4, AD_F(pid_out[1])},
    {"pid_out_bucket", ColKind::kFloat4, AD_F(pid_out[2])},
    {"pid_out_swing", ColKind::kFloat4, AD_F(pid_out[3])},
    {"valve_boom_deg", ColKind::kFloat3, AD_F(valve_deg[0])},
    {"valve_stick_deg", ColKind::kFloat3, AD_F(valve_deg[1])},
    {"valve_bucket_deg", ColKind::kFloat3, AD_F(valve_deg[2])},
    {"swing_percent", ColKind::kFloat3, AD_F(swing_percent)},
    {"pump_percent", ColKind::kFloat3, AD_F(pump_percent)},
    {"pwm_boom", ColKind::kUint, AD_U(pwm[0])},
    {"pwm_stick", ColKind::kUint, AD_U(pwm[1])},
    {"pwm_bucket", ColKind::kUint, AD_U(pwm[2])},
    {"pwm_swing", ColKind::kUint, AD_U(pwm[3])},
    {"pwm_pump", ColKind::kUint, AD_U(pwm[4])},
    {"control_mode", ColKind::kUint, AD_U(control_mode)},
    {"homing_complete", ColKind::kUint, AD_U(homing_complete)},
    {"command_valid", ColKind::kUint, AD_U(command_valid)},
    {"command_timed_out", ColKind::kUint, AD_U(command_timed_out)},
    {"control_enabled", ColKind::kUint, AD_U(control_enabled)},
    {"estop", ColKind::kUint, AD_U(estop)},
    {"limit_mask", ColKind::kUint, AD_U(limit_mask)},
    {"rs485_ok", ColKind::kUint, AD_U(rs485_ok)},
    {"dwj_ok", ColKind::kUint, AD_U(dwj_ok)},
    {"imu_ok", ColKind::kUint, AD_U(imu_ok)},
    {"fault_flags", ColKind::kUint, AD_U(fault_flags)},
    {"dropped_command_frames", ColKind::kUint, AD_U(dropped_command_frames)},
};
#undef AD_U
#undef AD_F

constexpr std::size_t kNumColumns = sizeof(kColumns) / sizeof(kColumns[0]);

}  // namespace

bool WireCommand::IsZero() const {
  for (double v : value)
    if (v != 0.0) return false;
  return aux[0] == 0.0 && aux[1] == 0.0;
}

namespace {
// Firmware frame -> internal: the controller's swing angle is the URDF joint, -yaw.
constexpr core::AxisArray kFirmwareToInternal{1.0, 1.0, 1.0, -1.0};
// Wire -> firmware frame per schema: the velocity loop's boom and stick targets are
// -1000 x the reference.
core::AxisArray WireToFirmwareSigns(core::CommandMode mode) {
  if (mode == core::CommandMode::kNormalized) return {1.0, 1.0, 1.0, 1.0};
  return {-1.0, -1.0, 1.0, 1.0};
}
core::AxisArray Times(const core::AxisArray& s, const core::AxisArray& v) {
  core::AxisArray out;
  for (std::size_t a = 0; a < core::kNumAxes; ++a) out[a] = s[a] * v[a] + 0.0;  // no -0
  return out;
}
}  // namespace

core::AxisArray WireSigns(core::CommandMode mode) {
  return Times(WireToFirmwareSigns(mode), kFirmwareToInternal);
}

core::AxisArray InternalToWire(core::CommandMode mode, const core::AxisArray& internal) {
  return Times(WireSigns(mode), internal);
}

core::AxisArray WireToInternal(core::CommandMode mode, const core::AxisArray& wire) {
  return InternalToWire(mode, wire);  // each factor is its own inverse
}

core::AxisArray WireToFirmware(core::CommandMode mode, const core::AxisArray& wire) {
  return Times(WireToFirmwareSigns(mode), wire);
}

core::AxisArray FirmwareToWire(core::CommandMode mode, const core::AxisArray& firmware) {
  return WireToFirmware(mode, firmware);
}

core::AxisArray FirmwareToInternal(const core::AxisArray& firmware) {
  return Times(kFirmwareToInternal, firmware);
}

double YawFromReportedSwingDeg(double reported_deg) {
  return kFirmwareToInternal[core::kSwing] * core::DegToRad(reported_deg) + 0.0;
}

double ReportedSwingDegFromYaw(double yaw_rad) {
  return kFirmwareToInternal[core::kSwing] * core::RadToDeg(yaw_rad) + 0.0;
}

core::AxisArray TelemetryVRefToInternal(const std::array<double, 4>& v_ref) {
  return WireToInternal(core::CommandMode::kVelocity, {v_ref[0], v_ref[1], v_ref[2], v_ref[3]});
}

core::AxisArray TelemetryPidOutToInternal(const std::array<double, 4>& pid_out) {
  return FirmwareToInternal({pid_out[0], pid_out[1], pid_out[2], pid_out[3]});
}

double UnwrapSwingDeg(double reported_deg, std::optional<double> previous_deg) {
  const double ref = previous_deg.value_or(0.0);
  double d = std::fmod(reported_deg - ref, 360.0);  // (-360, 360)
  if (d > 180.0) d -= 360.0;
  if (d <= -180.0) d += 360.0;
  return ref + d;
}

double WireRound(double v) {
  if (!std::isfinite(v)) return v;
  const double scale = std::pow(10.0, kCommandDecimals);
  // From 2^53 / scale on, v * scale has no fraction left to round (and for huge v it would
  // overflow to inf): v is already what the wire carries.
  if (std::fabs(v) >= 0x1p53 / scale) return v;
  const double r = std::round(v * scale) / scale;
  return r == 0.0 ? 0.0 : r;  // no "-0.0" on the wire
}

std::string EncodeCommand(const WireCommand& cmd) {
  const bool manual = cmd.mode == core::CommandMode::kNormalized;
  std::string out = "{\"schema_version\":\"";
  out += manual ? kManualSchema : kVelocitySchema;
  out += '"';
  for (const KeyDef& k :
       manual ? std::span<const KeyDef>(kManualKeys) : std::span<const KeyDef>(kVelocityKeys)) {
    out += ",\"";
    out += k.name;
    out += "\":";
    switch (k.kind) {
      case KeyDef::kAxis:
      case KeyDef::kAux: {
        const double v = k.kind == KeyDef::kAxis ? cmd.value[k.index] : cmd.aux[k.index];
        if (!std::isfinite(v))
          throw std::invalid_argument(std::string("EncodeCommand: ") + k.name +
                                      " is not finite; a command must be finite numbers");
        AppendFixed(&out, v);
        break;
      }
      case KeyDef::kSeq:
        out += std::to_string(cmd.seq);
        break;
      case KeyDef::kStamp:
        out += std::to_string(cmd.source_stamp_ms);
        break;
    }
  }
  out += '}';
  return out;
}

std::optional<WireCommand> ParseCommand(std::string_view line, std::string* error) {
  std::string why;
  auto fail = [&](std::string s) -> std::optional<WireCommand> {
    if (error) *error = std::move(s);
    return std::nullopt;
  };
  std::vector<JsonField> fields;
  if (!FlatJsonReader(line).Read(&fields, &why)) return fail("command: " + why);
  const JsonField* schema = nullptr;
  for (const JsonField& f : fields)
    if (f.key == "schema_version") {
      if (schema) return fail("command: duplicate key \"schema_version\"");
      schema = &f;
    }
  if (!schema) return fail("command: missing key \"schema_version\"");
  if (!schema->is_string) return fail("command: schema_version: expected a string");
  WireCommand cmd;
  std::span<const KeyDef> keys;
  if (schema->text == kManualSchema) {
    cmd.mode = core::CommandMode::kNormalized;
    keys = kManualKeys;
  } else if (schema->text == kVelocitySchema) {
    cmd.mode = core::CommandMode::kVelocity;
    keys = kVelocityKeys;
  } else {
    return fail("command: unknown schema_version \"" + schema->text + "\" (expected \"" +
                std::string(kManualSchema) + "\" or \"" + std::string(kVelocitySchema) + "\")");
  }
  std::vector<bool> seen(keys.size(), false);
  for (const JsonField& f : fields) {
    if (&f == schema) continue;
    std::size_t k = 0;
    while (k < keys.size() && f.key != keys[k].name) ++k;
    if (k == keys.size())
      return fail("command: unexpected key \"" + f.key + "\" for " + schema->text);
    if (seen[k]) return fail("command: duplicate key \"" + f.key + "\"");
    seen[k] = true;
    const KeyDef& d = keys[k];
    if (f.is_string) return fail("command: " + f.key + ": expected a number, got a string");
    if (d.kind == KeyDef::kSeq || d.kind == KeyDef::kStamp) {
      std::uint32_t u = 0;
      if (!ParseU32(f.text, &u))
        return fail("command: " + f.key + ": expected an unsigned 32-bit integer, got " + f.text);
      (d.kind == KeyDef::kSeq ? cmd.seq : cmd.source_stamp_ms) = u;
    } else {
      double v = 0;
      if (!ParseFiniteDouble(f.text, &v))
        return fail("command: " + f.key + ": expected a finite number, got " + f.text);
      (d.kind == KeyDef::kAxis ? cmd.value[d.index] : cmd.aux[d.index]) = v;
    }
  }
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (!seen[k]) return fail("command: missing key \"" + std::string(keys[k].name) + "\"");
  return cmd;
}

std::size_t TelemetryColumnCount() { return kNumColumns; }

std::string_view TelemetryColumnName(std::size_t i) {
  return i < kNumColumns ? kColumns[i].name : std::string_view();
}

std::string TelemetryHeader() {
  std::string out;
  for (std::size_t i = 0; i < kNumColumns; ++i) {
    if (i) out += ',';
    out += kColumns[i].name;
  }
  return out;
}

std::string CheckTelemetryHeader(std::string_view line) {
  std::size_t i = 0, pos = 0;
  for (;; ++i) {
    const std::size_t comma = line.find(',', pos);
    const std::string_view name =
        line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    if (i >= kNumColumns)
      return "telemetry header: " + std::to_string(kNumColumns) +
             " columns expected, got more (extra \"" + std::string(name) + "\")";
    if (name != kColumns[i].name)
      return "telemetry header: column " + std::to_string(i + 1) + " should be \"" +
             kColumns[i].name + "\", got \"" + std::string(name) + "\"";
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  if (i + 1 != kNumColumns)
    return "telemetry header: " + std::to_string(kNumColumns) + " columns expected, got " +
           std::to_string(i + 1) + " (missing \"" + kColumns[i + 1].name + "\")";
  return {};
}

bool IsTelemetryHeader(std::string_view line) { return CheckTelemetryHeader(line).empty(); }

std::string EncodeTelemetry(const TelemetryRow& row_in) {
  TelemetryRow row = row_in;  // the accessors take a mutable row
  std::string out(kTelemetrySchema);
  out.reserve(512);
  // One column: ',' and any finite double in fixed notation (up to 309 digits before the point).
  char buf[400];
  for (std::size_t i = 1; i < kNumColumns; ++i) {
    const ColumnDef& c = kColumns[i];
    switch (c.kind) {
      case ColKind::kUint:
        std::snprintf(buf, sizeof buf, ",%u", static_cast<unsigned>(*c.u(row)));
        break;
      case ColKind::kFloat3:
      case ColKind::kFloat4: {
        double v = *c.f(row);
        if (!std::isfinite(v)) v = 0.0;  // the STM32 never prints nan/inf
        std::snprintf(buf, sizeof buf, c.kind == ColKind::kFloat3 ? ",%.3f" : ",%.4f", v);
        break;
      }
      case ColKind::kSchema:
        buf[0] = '\0';
        break;
    }
    out += buf;
  }
  return out;
}

std::optional<TelemetryRow> ParseTelemetry(std::string_view line, std::string* error) {
  auto fail = [&](std::string s) -> std::optional<TelemetryRow> {
    if (error) *error = std::move(s);
    return std::nullopt;
  };
  TelemetryRow row;
  std::size_t i = 0, pos = 0;
  for (;; ++i) {
    const std::size_t comma = line.find(',', pos);
    const std::string_view field =
        line.substr(pos, comma == std::string_view::npos ? std::string_view::npos : comma - pos);
    if (i >= kNumColumns)
      return fail("telemetry: more than " + std::to_string(kNumColumns) + " columns");
    const ColumnDef& c = kColumns[i];
    switch (c.kind) {
      case ColKind::kSchema:
        if (field != kTelemetrySchema)
          return fail("telemetry: schema_version: expected \"" + std::string(kTelemetrySchema) +
                      "\", got \"" + std::string(field.substr(0, 40)) + "\"");
        break;
      case ColKind::kUint:
        if (!ParseU32(field, c.u(row)))
          return fail(std::string("telemetry: ") + c.name +
                      ": expected an unsigned 32-bit integer, got \"" +
                      std::string(field.substr(0, 40)) + "\"");
        break;
      case ColKind::kFloat3:
      case ColKind::kFloat4:
        if (!ParseFiniteDouble(field, c.f(row)))
          return fail(std::string("telemetry: ") + c.name + ": expected a finite number, got \"" +
                      std::string(field.substr(0, 40)) + "\"");
        break;
    }
    if (comma == std::string_view::npos) break;
    pos = comma + 1;
  }
  if (i + 1 != kNumColumns)
    return fail("telemetry: " + std::to_string(kNumColumns) + " columns expected, got " +
                std::to_string(i + 1) + " (missing " + kColumns[i + 1].name + ")");
  return row;
}

}  // namespace autodig::deploy
