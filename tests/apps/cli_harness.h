// End-to-end test harness for the `autodig` binary: runs it in a private temporary folder,
// captures exit status, stdout and stderr; small readers for what it writes (JSON, CSV).
// AUTODIG_CLI (compile definition) is the path of the binary under test.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#ifndef AUTODIG_CLI
#error "AUTODIG_CLI must name the autodig binary"
#endif

namespace autodig::apps::testing {

namespace fs = std::filesystem;

// A fresh folder under the system temp dir, removed at the end (kept when the environment sets
// AUTODIG_KEEP_TEST_DIRS, for debugging a failure).
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "autodig_cli_XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    if (!std::getenv("AUTODIG_KEEP_TEST_DIRS")) {
      std::error_code ec;
      fs::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }
  std::string operator/(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
};

inline double NowSecondsForTest() {
  using namespace std::chrono;
  return duration<double>(steady_clock::now().time_since_epoch()).count();
}

struct RunResult {
  int rc = -1;  // exit status (-1: did not exit normally)
  std::string out, err;
  std::string all() const { return out + err; }
};

inline std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + path);
}

// Runs `autodig <args>` with `dir` as the working directory (args are passed to /bin/sh as
// written: quote paths with spaces). stdin is /dev/null, so nothing can wait on a keypress.
inline RunResult RunCli(const std::string& args, const TempDir& dir) {
  static int counter = 0;
  const std::string tag = std::to_string(::getpid()) + "_" + std::to_string(counter++);
  const std::string out = dir / ("run_" + tag + ".out"), err = dir / ("run_" + tag + ".err");
  const std::string cmd = "cd '" + dir.path().string() + "' && '" AUTODIG_CLI "' " + args +
                          " < /dev/null > '" + out + "' 2> '" + err + "'";
  const int status = std::system(cmd.c_str());
  RunResult r;
  r.rc = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.out = Slurp(out);
  r.err = Slurp(err);
  return r;
}

// A CSV with a header line: column name -> index, rows as strings.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Col(const std::string& name) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == name) return int(i);
    return -1;
  }
  double Num(std::size_t row, const std::string& name) const {
    const int c = Col(name);
    if (c < 0) throw std::runtime_error("no column " + name);
    return std::stod(rows.at(row).at(std::size_t(c)));
  }
};

inline Csv ParseCsv(const std::string& text) {
  Csv csv;
  std::istringstream in(text);
  std::string line;
  bool first = true;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    for (std::string tok; std::getline(ss, tok, ',');) {
      while (!tok.empty() && tok.front() == ' ') tok.erase(tok.begin());
      f.push_back(tok);
    }
    if (first)
      csv.header = f;
    else
      csv.rows.push_back(f);
    first = false;
  }
  return csv;
}

// Minimal JSON reader (objects, arrays, numbers, strings, true/false/null); throws on any
// syntax error, so "parseable" in a test means this accepted the whole text.
struct JsonValue {
  enum Type { kNull, kBool, kNumber, kString, kArray, kObject } type = kNull;
  bool b = false;
  double num = 0.0;
  std::string str;
  std::vector<JsonValue> arr;
  std::map<std::string, JsonValue> obj;

  bool Has(const std::string& k) const { return type == kObject && obj.count(k) > 0; }
  const JsonValue& operator[](const std::string& k) const {
    auto it = obj.find(k);
    if (type != kObject || it == obj.end()) throw std::runtime_error("JSON: no key '" + k + "'");
    return it->second;
  }
  const JsonValue& operator[](std::size_t i) const { return arr.at(i); }
};

class JsonParser {
 public:
  explicit JsonParser(const std::string& text) : s_(text) {}
  JsonValue Parse() {
    JsonValue v = Value();
    Ws();
    if (i_ != s_.size()) Fail("trailing characters");
    return v;
  }

 private:
  [[noreturn]] void Fail(const std::string& what) const {
    throw std::runtime_error("JSON: " + what + " at offset " + std::to_string(i_));
  }
  void Ws() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  bool Eat(char c) {
    Ws();
    if (i_ < s_.size() && s_[i_] == c) {
      ++i_;
      return true;
    }
    return false;
  }
  void Expect(char c) {
    if (!Eat(c)) Fail(std::string("expected '") + c + "'");
  }
  bool Word(const char* w) {
    const std::string word(w);
    if (s_.compare(i_, word.size(), word) == 0) {
      i_ += word.size();
      return true;
    }
    return false;
  }
  std::string String() {
    Expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      char c = s_[i_++];
      if (c == '\\') {
        if (i_ >= s_.size()) Fail("bad escape");
        const char e = s_[i_++];
        if (e == 'u') {
          if (i_ + 4 > s_.size()) Fail("bad \\u escape");
          out += char(std::stoi(s_.substr(i_, 4), nullptr, 16));
          i_ += 4;
          continue;
        }
        c = e == 'n'   ? '\n'
            : e == 't' ? '\t'
            : e == 'r' ? '\r'
            : e == 'b' ? '\b'
            : e == 'f' ? '\f'
                       : e;
      }
      out += c;
    }
    if (i_ >= s_.size()) Fail("unterminated string");
    ++i_;
    return out;
  }
  JsonValue Value() {
    Ws();
    if (i_ >= s_.size()) Fail("unexpected end");
    JsonValue v;
    const char c = s_[i_];
    if (c == '{') {
      ++i_;
      v.type = JsonValue::kObject;
      if (Eat('}')) return v;
      do {
        Ws();
        std::string k = String();
        Expect(':');
        v.obj[k] = Value();
      } while (Eat(','));
      Expect('}');
    } else if (c == '[') {
      ++i_;
      v.type = JsonValue::kArray;
      if (Eat(']')) return v;
      do v.arr.push_back(Value());
      while (Eat(','));
      Expect(']');
    } else if (c == '"') {
      v.type = JsonValue::kString;
      v.str = String();
    } else if (Word("true")) {
      v.type = JsonValue::kBool;
      v.b = true;
    } else if (Word("false")) {
      v.type = JsonValue::kBool;
    } else if (Word("null")) {
      v.type = JsonValue::kNull;
    } else {
      std::size_t used = 0;
      try {
        v.num = std::stod(s_.substr(i_, 64), &used);
      } catch (const std::exception&) {
        Fail("bad value");
      }
      v.type = JsonValue::kNumber;
      i_ += used;
    }
    return v;
  }
  const std::string& s_;
  std::size_t i_ = 0;
};

inline JsonValue ParseJson(const std::string& text) { return JsonParser(text).Parse(); }

}  // namespace autodig::apps::testing
