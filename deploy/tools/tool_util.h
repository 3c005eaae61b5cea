// Small pieces the autodig-deploy subcommands share: flag parsing with clear usage errors, and
// a JSON writer for --json reports (no dependency on apps/).
#pragma once

#include <Eigen/Core>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace autodig::deploy::tools {

// A usage error: main() prints it with the usage text and exits 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// "--name v1 .. vN" flags (N fixed per flag, 0 for a switch); "--name=v" for one-value flags.
class Flags {
 public:
  explicit Flags(std::string command) : cmd_(std::move(command)) {}
  Flags& Value(const std::string& name, int count = 1) {
    spec_[name] = count;
    return *this;
  }
  Flags& Switch(const std::string& name) { return Value(name, 0); }

  // False if --help / -h was given. Throws UsageError naming the flag for an unknown flag, a
  // missing value or a flag given twice.
  bool Parse(const std::vector<std::string>& args);

  bool Has(const std::string& name) const { return got_.count(name) > 0; }
  std::string Get(const std::string& name, const std::string& fallback = "") const;
  const std::vector<std::string>& Values(const std::string& name) const;
  // The flag's value as a number in [lo, hi] (fallback if absent); UsageError otherwise.
  double Number(const std::string& name, double fallback, double lo, double hi) const;
  // `text` as a number in [lo, hi]; UsageError naming `what` otherwise.
  double ParseNumber(const std::string& what, const std::string& text, double lo, double hi) const;
  // UsageError "<command>: --name is required (hint)" if absent.
  void Require(const std::string& name, const std::string& hint) const;
  [[noreturn]] void Fail(const std::string& why) const { throw UsageError(cmd_ + ": " + why); }

 private:
  std::string cmd_;
  std::map<std::string, int> spec_;
  std::map<std::string, std::vector<std::string>> got_;
};

// Builds one JSON document. Keys are given for object members, omitted for array elements.
// Non-finite numbers are written as null.
class JsonWriter {
 public:
  JsonWriter& BeginObject(std::string_view key = {});
  JsonWriter& EndObject();
  JsonWriter& BeginArray(std::string_view key = {});
  JsonWriter& EndArray();
  JsonWriter& Str(std::string_view key, std::string_view v);
  JsonWriter& Num(std::string_view key, double v);
  JsonWriter& Int(std::string_view key, long long v);
  JsonWriter& Bool(std::string_view key, bool v);
  JsonWriter& Vec(std::string_view key, const std::vector<double>& v);
  JsonWriter& Vec3(std::string_view key, const Eigen::Vector3d& v);
  JsonWriter& StrVec(std::string_view key, const std::vector<std::string>& v);
  // The document with a trailing newline.
  std::string str() const { return out_ + "\n"; }

 private:
  void Key(std::string_view key);
  static std::string Quote(std::string_view s);
  static std::string Number(double v);
  std::string out_;
  std::vector<bool> first_{true};
};

}  // namespace autodig::deploy::tools
