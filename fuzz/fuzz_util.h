// Shared by the fuzz targets: invariant checks and the name given to every input.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace autodig::fuzz {

// Stands for the file in the parsers' error messages; every error must name it.
inline constexpr const char* kInputName = "fuzz-input";

inline std::string_view AsText(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

// A violated invariant is a finding: say which and trap (libFuzzer keeps the input).
[[noreturn]] inline void Violation(const char* cond, const char* file, int line,
                                   const std::string& detail) {
  std::fprintf(stderr, "fuzz invariant violated at %s:%d: %s\n  %s\n", file, line, cond,
               detail.c_str());
  __builtin_trap();
}

// The project's errors name their file: `what` must begin with kInputName.
inline bool NamesInput(const char* what) {
  return std::string_view(what).substr(0, std::string_view(kInputName).size()) == kInputName;
}

}  // namespace autodig::fuzz

// FUZZ_CHECK(cond, detail): detail (a std::string expression) is evaluated only on failure.
#define FUZZ_CHECK(cond, detail)                                                  \
  do {                                                                            \
    if (!(cond)) ::autodig::fuzz::Violation(#cond, __FILE__, __LINE__, (detail)); \
  } while (0)
