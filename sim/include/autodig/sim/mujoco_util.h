// MuJoCo plumbing shared by the simulator: error handlers that throw instead of waiting on
// stdin, and RAII holders for mjModel/mjData.
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <stdexcept>
#include <string>

namespace autodig::sim {

class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Installs mju_user_error (throws MujocoError) and mju_user_warning (counts and logs once per
// kind to stderr). Idempotent; called by every entry point that creates a model.
void InstallMujocoHandlers();
// Number of MuJoCo warnings seen in this process (tests fail on any).
long MujocoWarningCount();

struct ModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct DataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

// Checks mjData's warning counters after a step: returns a message for the first nonzero
// warning (e.g. "Nan, Inf or huge value in QACC"), empty if none.
std::string DataWarnings(const mjData* d);

}  // namespace autodig::sim
