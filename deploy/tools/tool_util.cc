#include "tool_util.h"

#include <cmath>
#include <cstdio>

namespace autodig::deploy::tools {

bool Flags::Parse(const std::vector<std::string>& args) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string a = args[i];
    if (a == "--help" || a == "-h") return false;
    std::string inline_value;
    bool has_inline = false;
    if (const auto eq = a.find('='); a.rfind("--", 0) == 0 && eq != std::string::npos) {
      inline_value = a.substr(eq + 1);
      a = a.substr(0, eq);
      has_inline = true;
    }
    const auto it = spec_.find(a);
    if (it == spec_.end()) {
      std::string known;
      for (const auto& [name, n] : spec_) known += (known.empty() ? "" : ", ") + name;
      Fail("unknown argument '" + args[i] + "' (known: " + known + ")");
    }
    if (got_.count(a)) Fail(a + " given twice");
    std::vector<std::string>& vals = got_[a];
    if (has_inline) {
      if (it->second != 1) Fail(a + " takes " + std::to_string(it->second) + " values, not '='");
      vals.push_back(inline_value);
      continue;
    }
    for (int k = 0; k < it->second; ++k) {
      if (i + 1 >= args.size() || args[i + 1].rfind("--", 0) == 0)
        Fail(a + " needs " + std::to_string(it->second) + (it->second == 1 ? " value" : " values"));
      vals.push_back(args[++i]);
    }
  }
  return true;
}

std::string Flags::Get(const std::string& name, const std::string& fallback) const {
  const auto it = got_.find(name);
  return it == got_.end() || it->second.empty() ? fallback : it->second.front();
}

const std::vector<std::string>& Flags::Values(const std::string& name) const {
  static const std::vector<std::string> kNone;
  const auto it = got_.find(name);
  return it == got_.end() ? kNone : it->second;
}

double Flags::ParseNumber(const std::string& what, const std::string& text, double lo,
                          double hi) const {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(v) || v < lo || v > hi) {
    char range[96];
    std::snprintf(range, sizeof range, "a number in [%g, %g]", lo, hi);
    Fail(what + ": expected " + range + ", got '" + text + "'");
  }
  return v;
}

double Flags::Number(const std::string& name, double fallback, double lo, double hi) const {
  return Has(name) ? ParseNumber(name, Get(name), lo, hi) : fallback;
}

void Flags::Require(const std::string& name, const std::string& hint) const {
  if (!Has(name)) Fail(name + " is required (" + hint + ")");
}

void JsonWriter::Key(std::string_view key) {
  if (!first_.back()) out_ += ',';
  first_.back() = false;
  if (!key.empty()) out_ += Quote(key) + ':';
}

std::string JsonWriter::Quote(std::string_view s) {
  std::string o = "\"";
  for (const char c : s) {
    switch (c) {
      case '"':
        o += "\\\"";
        break;
      case '\\':
        o += "\\\\";
        break;
      case '\n':
        o += "\\n";
        break;
      case '\t':
        o += "\\t";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += c;
        }
    }
  }
  return o + "\"";
}

std::string JsonWriter::Number(double v) {
  if (!std::isfinite(v)) return "null";
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

JsonWriter& JsonWriter::BeginObject(std::string_view key) {
  Key(key);
  out_ += '{';
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::EndObject() {
  out_ += '}';
  first_.pop_back();
  return *this;
}
JsonWriter& JsonWriter::BeginArray(std::string_view key) {
  Key(key);
  out_ += '[';
  first_.push_back(true);
  return *this;
}
JsonWriter& JsonWriter::EndArray() {
  out_ += ']';
  first_.pop_back();
  return *this;
}
JsonWriter& JsonWriter::Str(std::string_view key, std::string_view v) {
  Key(key);
  out_ += Quote(v);
  return *this;
}
JsonWriter& JsonWriter::Num(std::string_view key, double v) {
  Key(key);
  out_ += Number(v);
  return *this;
}
JsonWriter& JsonWriter::Int(std::string_view key, long long v) {
  Key(key);
  out_ += std::to_string(v);
  return *this;
}
JsonWriter& JsonWriter::Bool(std::string_view key, bool v) {
  Key(key);
  out_ += v ? "true" : "false";
  return *this;
}
JsonWriter& JsonWriter::Vec(std::string_view key, const std::vector<double>& v) {
  BeginArray(key);
  for (double x : v) Num({}, x);
  return EndArray();
}
JsonWriter& JsonWriter::Vec3(std::string_view key, const Eigen::Vector3d& v) {
  return Vec(key, {v.x(), v.y(), v.z()});
}
JsonWriter& JsonWriter::StrVec(std::string_view key, const std::vector<std::string>& v) {
  BeginArray(key);
  for (const auto& s : v) Str({}, s);
  return EndArray();
}

}  // namespace autodig::deploy::tools
