// Running the deployment tools as processes in tests: a shell command with its output.
#pragma once

#include <sys/wait.h>

#include <cstdio>
#include <string>

namespace autodig::deploy::testing {

struct ProcResult {
  int status = -1;
  std::string out;
};

// Runs a shell command, capturing stdout and stderr together.
inline ProcResult Shell(const std::string& cmd) {
  ProcResult r;
  FILE* f = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!f) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) r.out.append(buf, n);
  const int st = ::pclose(f);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

}  // namespace autodig::deploy::testing
