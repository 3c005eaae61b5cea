// CSV field helpers shared by the log readers of this library (identification logs, the
// machine's own logs). Private to hydraulics/src.
#pragma once

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <vector>

namespace autodig::hydraulics::csv {

// Without leading and trailing blanks (space, tab, CR, NUL: a logger pads with NUL bytes).
inline std::string Trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  auto blank = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\0'; };
  while (b < e && blank(s[b])) ++b;
  while (e > b && blank(s[e - 1])) --e;
  return s.substr(b, e - b);
}

// The comma-separated fields of one line, each trimmed.
inline std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string::npos ? comma : comma - start)));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

// Throws std::runtime_error "<name>:<line>: column '<col>': <what>".
[[noreturn]] inline void Fail(const std::string& name, int line, const std::string& col,
                              const std::string& what) {
  throw std::runtime_error(name + ":" + std::to_string(line) + ": column '" + col + "': " + what);
}

// The whole field as a finite number, or Fail.
inline double Number(const std::string& s, const std::string& name, int line,
                     const std::string& col) {
  if (s.empty()) Fail(name, line, col, "empty field, expected a number");
  errno = 0;
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(x))
    Fail(name, line, col, "expected a finite number, got '" + s + "'");
  return x;
}

}  // namespace autodig::hydraulics::csv
