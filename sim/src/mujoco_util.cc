#include "autodig/sim/mujoco_util.h"

#include <atomic>
#include <cstdio>
#include <mutex>

namespace autodig::sim {
namespace {

std::atomic<long> g_warnings{0};

void ErrorHandler(const char* msg) { throw MujocoError(std::string("MuJoCo error: ") + msg); }

void WarningHandler(const char* msg) {
  if (g_warnings.fetch_add(1) < 5) std::fprintf(stderr, "MuJoCo warning: %s\n", msg);
}

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = ErrorHandler;
    mju_user_warning = WarningHandler;
  });
}

long MujocoWarningCount() { return g_warnings.load(); }

std::string DataWarnings(const mjData* d) {
  static const char* names[mjNWARNING] = {"inertia",
                                          "contact buffer full",
                                          "constraint buffer full",
                                          "VGEOM buffer full",
                                          "bad QPOS",
                                          "bad QVEL",
                                          "bad QACC",
                                          "bad CTRL"};
  for (int i = 0; i < mjNWARNING; ++i)
    if (d->warning[i].number > 0) return std::string("MuJoCo: ") + names[i];
  return {};
}

}  // namespace autodig::sim
