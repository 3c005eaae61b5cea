// A small JSON writer for --json outputs (objects, arrays, numbers, strings, booleans).
#pragma once

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace autodig::apps {

class Json {
 public:
  Json& Begin() { return Open('{'); }
  Json& End() { return Close('}'); }
  Json& BeginArray(const std::string& key = "") {
    Key(key);
    return Open('[');
  }
  Json& EndArray() { return Close(']'); }
  Json& BeginObject(const std::string& key = "") {
    Key(key);
    return Open('{');
  }
  Json& Num(const std::string& key, double v) {
    Key(key);
    if (!std::isfinite(v)) {
      out_ << "null";
    } else {
      char b[64];
      std::snprintf(b, sizeof b, "%.10g", v);
      out_ << b;
    }
    return *this;
  }
  Json& Int(const std::string& key, long long v) {
    Key(key);
    out_ << v;
    return *this;
  }
  Json& Bool(const std::string& key, bool v) {
    Key(key);
    out_ << (v ? "true" : "false");
    return *this;
  }
  Json& Str(const std::string& key, const std::string& v) {
    Key(key);
    out_ << '"';
    for (char c : v) {
      if (c == '"' || c == '\\') out_ << '\\';
      if (c == '\n') {
        out_ << "\\n";
        continue;
      }
      out_ << c;
    }
    out_ << '"';
    return *this;
  }
  Json& Vec(const std::string& key, const std::vector<double>& v) {
    BeginArray(key);
    for (double x : v) Num("", x);
    return EndArray();
  }
  std::string str() const { return out_.str() + "\n"; }

 private:
  Json& Open(char c) {
    out_ << c;
    first_.push_back(true);
    return *this;
  }
  Json& Close(char c) {
    out_ << c;
    first_.pop_back();
    return *this;
  }
  void Key(const std::string& key) {
    if (!first_.empty()) {
      if (!first_.back()) out_ << ",";
      first_.back() = false;
    }
    if (!key.empty()) out_ << '"' << key << "\":";
  }
  std::ostringstream out_;
  std::vector<bool> first_;
};

}  // namespace autodig::apps
