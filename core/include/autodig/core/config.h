// Config as plain structs (Drake-style): each struct has defaults in member initializers and
// one `template <class Archive> void Serialize(Archive* a)` that names its fields with their
// allowed ranges. The same function loads YAML (rejecting unknown keys and out-of-range values
// with the file, the key and the allowed range) and writes the effective config back.
//
//   struct AxisParams {
//     double dead_zone = 0.15;
//     template <class A> void Serialize(A* a) { a->Visit("dead_zone", &dead_zone, 0.0, 1.0); }
//   };
//   AxisParams p = LoadConfig<AxisParams>("machine.yaml");
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <limits>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "autodig/core/axes.h"
#include "autodig/core/files.h"

namespace autodig::core {

// Thrown for any malformed config: the message names file, key and what was expected.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class YamlReader {
 public:
  YamlReader(YAML::Node node, std::string file, std::string prefix = "")
      : node_(std::move(node)), file_(std::move(file)), prefix_(std::move(prefix)) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
      Fail(prefix_.empty() ? "<root>" : prefix_, "expected a mapping");
  }

  void Visit(const char* key, double* v, double lo = -kInf, double hi = kInf) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    double x = Scalar<double>(n, key, "a number");
    if (!(x >= lo && x <= hi)) Fail(Key(key), Range(x, lo, hi));
    *v = x;
  }
  void Visit(const char* key, int* v, int lo = std::numeric_limits<int>::min(),
             int hi = std::numeric_limits<int>::max()) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    long long x = Scalar<long long>(n, key, "an integer");
    if (x < lo || x > hi) Fail(Key(key), Range(double(x), lo, hi));
    *v = int(x);
  }
  void Visit(const char* key, long long* v, long long lo = 0,
             long long hi = std::numeric_limits<long long>::max()) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    long long x = Scalar<long long>(n, key, "an integer");
    if (x < lo || x > hi) Fail(Key(key), Range(double(x), double(lo), double(hi)));
    *v = x;
  }
  void Visit(const char* key, bool* v) {
    YAML::Node n;
    if (Take(key, &n)) *v = Scalar<bool>(n, key, "true or false");
  }
  void Visit(const char* key, std::string* v) {
    YAML::Node n;
    if (Take(key, &n)) *v = Scalar<std::string>(n, key, "a string");
  }
  // A string restricted to a set of choices.
  void Visit(const char* key, std::string* v, const std::vector<std::string>& choices) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    std::string s = Scalar<std::string>(n, key, "a string");
    for (const auto& c : choices)
      if (c == s) {
        *v = s;
        return;
      }
    std::string list;
    for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
    Fail(Key(key), "'" + s + "' is not one of: " + list);
  }
  template <std::size_t N>
  void Visit(const char* key, std::array<double, N>* v, double lo = -kInf, double hi = kInf) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    if (!n.IsSequence() || n.size() != N)
      Fail(Key(key), "expected a list of " + std::to_string(N) + " numbers");
    for (std::size_t i = 0; i < N; ++i) {
      std::string k = std::string(key) + "[" + std::to_string(i) + "]";
      double x = Scalar<double>(n[i], k.c_str(), "a number");
      if (!(x >= lo && x <= hi)) Fail(Key(k.c_str()), Range(x, lo, hi));
      (*v)[i] = x;
    }
  }
  void Visit(const char* key, std::vector<double>* v, double lo = -kInf, double hi = kInf) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    if (!n.IsSequence()) Fail(Key(key), "expected a list of numbers");
    v->clear();
    for (std::size_t i = 0; i < n.size(); ++i) {
      std::string k = std::string(key) + "[" + std::to_string(i) + "]";
      double x = Scalar<double>(n[i], k.c_str(), "a number");
      if (!(x >= lo && x <= hi)) Fail(Key(k.c_str()), Range(x, lo, hi));
      v->push_back(x);
    }
  }
  // A nested struct with its own Serialize().
  template <class T>
  auto Visit(const char* key, T* v) -> decltype(v->Serialize((YamlReader*)nullptr)) {
    YAML::Node n;
    if (!Take(key, &n)) return;
    YamlReader child(n, file_, Key(key));
    v->Serialize(&child);
    child.Finish();
  }

  // Rejects keys that no Visit() consumed.
  void Finish() const {
    if (!node_.IsDefined() || node_.IsNull()) return;
    for (const auto& kv : node_) {
      // A list or mapping as a key ("? [a, b]: 1") names no field.
      if (!kv.first.IsScalar())
        Fail(prefix_.empty() ? "<root>" : prefix_,
             std::string("expected field names as keys, got a ") +
                 (kv.first.IsMap()        ? "mapping"
                  : kv.first.IsSequence() ? "list"
                                          : "null") +
                 " as a key");
      const std::string& k = kv.first.Scalar();
      if (!seen_.count(k)) {
        std::string known;
        for (const auto& s : seen_all_) known += (known.empty() ? "" : ", ") + s;
        Fail(Key(k.c_str()), "unknown key (known keys here: " + known + ")");
      }
    }
  }

  const std::string& file() const { return file_; }
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const {
    throw ConfigError(file_ + ": key '" + key + "': " + what);
  }

 private:
  // Finds `key`; false if it is absent (the field keeps its default).
  bool Take(const char* key, YAML::Node* out) {
    seen_all_.push_back(key);
    if (!node_.IsDefined() || node_.IsNull()) return false;
    const YAML::Node& cnode = node_;  // const access: a missing key must not be created
    YAML::Node n = cnode[key];
    if (!n.IsDefined()) return false;
    seen_.insert(key);
    *out = n;
    return true;
  }
  template <class T>
  T Scalar(const YAML::Node& n, const char* key, const char* what) const {
    if (!n.IsScalar()) Fail(Key(key), std::string("expected ") + what);
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
      Fail(Key(key), std::string("expected ") + what + ", got '" + n.Scalar() + "'");
    }
  }
  std::string Key(const char* key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  static std::string Range(double x, double lo, double hi) {
    return "value " + Num(x) + " is outside the allowed range [" + Num(lo) + ", " + Num(hi) + "]";
  }
  static std::string Num(double x) {
    if (x == kInf) return "inf";
    if (x == -kInf) return "-inf";
    char buf[64];
    std::snprintf(buf, sizeof buf, "%g", x);
    return buf;
  }

  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  std::set<std::string> seen_;
  std::vector<std::string> seen_all_;
};

// Writes a struct's fields (the effective config) into a YAML node.
class YamlWriter {
 public:
  YAML::Node node{YAML::NodeType::Map};

  template <class T, class... Range>
  auto Visit(const char* key, T* v, Range...) -> std::enable_if_t<std::is_arithmetic_v<T>> {
    node[key] = *v;
  }
  void Visit(const char* key, std::string* v, ...) { node[key] = *v; }
  void Visit(const char* key, std::string* v, const std::vector<std::string>&) { node[key] = *v; }
  template <std::size_t N, class... Range>
  void Visit(const char* key, std::array<double, N>* v, Range...) {
    YAML::Node s(YAML::NodeType::Sequence);
    for (double x : *v) s.push_back(x);
    s.SetStyle(YAML::EmitterStyle::Flow);
    node[key] = s;
  }
  template <class... Range>
  void Visit(const char* key, std::vector<double>* v, Range...) {
    YAML::Node s(YAML::NodeType::Sequence);
    for (double x : *v) s.push_back(x);
    s.SetStyle(YAML::EmitterStyle::Flow);
    node[key] = s;
  }
  template <class T>
  auto Visit(const char* key, T* v) -> decltype(v->Serialize((YamlWriter*)nullptr)) {
    YamlWriter child;
    v->Serialize(&child);
    node[key] = child.node;
  }
};

// Loads from YAML text into T (defaults for missing keys); `name` stands for the file in errors.
// The one parser behind LoadConfig (and what the fuzz targets feed). Throws ConfigError.
template <class T>
T LoadConfigFromString(const std::string& text, const std::string& name = "<string>",
                       T value = T{}) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name + ": malformed YAML at line " + std::to_string(e.mark.line + 1) +
                      ", column " + std::to_string(e.mark.column + 1) + ": " + e.msg);
  }
  YamlReader r(root, name);
  value.Serialize(&r);
  r.Finish();
  return value;
}

// Loads a YAML file into T (defaults for missing keys). Throws ConfigError naming the file.
template <class T>
T LoadConfig(const std::string& path, T value = T{}) {
  std::string text;
  try {
    text = ReadFile(path);
  } catch (const std::runtime_error&) {
    throw ConfigError(path + ": cannot open file");
  }
  return LoadConfigFromString<T>(text, path, std::move(value));
}

template <class T>
std::string ConfigToYaml(const T& value) {
  YamlWriter w;
  T copy = value;
  copy.Serialize(&w);
  YAML::Emitter out;
  out.SetDoublePrecision(10);
  out << w.node;
  return std::string(out.c_str()) + "\n";
}

// Writes the effective config atomically.
template <class T>
void SaveConfig(const T& value, const std::string& path) {
  WriteFileAtomic(path, ConfigToYaml(value));
}

}  // namespace autodig::core
