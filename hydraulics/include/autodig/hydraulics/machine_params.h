// Everything that describes one machine's linkage, hydraulics and controller: the contents of
// assets/machines/<name>.yaml (training.yaml: the training machine, the paper's defaults;
// real.yaml: a slightly different "real" machine for the hardware emulator).
#pragma once

#include <string>

#include "autodig/hydraulics/actuator.h"
#include "autodig/hydraulics/controller.h"
#include "autodig/hydraulics/linkage.h"

namespace autodig::hydraulics {

struct MachineParams {
  LinkageParams linkage;
  HydraulicParams hydraulics;
  ControllerParams controller;

  template <class A>
  void Serialize(A* a) {
    a->Visit("linkage", &linkage);
    a->Visit("hydraulics", &hydraulics);
    a->Visit("controller", &controller);
  }
};

// Loads and validates a machine YAML (missing keys keep the defaults). Throws core::ConfigError
// naming the file, the key and the allowed range for an unknown key, an out-of-range value, or a
// cross-field problem (end stops outside the linkage stroke, a linkage that does not close, ...).
MachineParams LoadMachineParams(const std::string& yaml_path);
// Same from YAML text; `name` stands for the file in errors.
MachineParams LoadMachineParamsFromString(const std::string& yaml, const std::string& name);
// Cross-field checks on loaded values; throws core::ConfigError naming `file` and the key.
void ValidateMachineParams(const MachineParams& params, const std::string& file);
// Writes the effective parameters (atomically).
void SaveMachineParams(const MachineParams& params, const std::string& yaml_path);
std::string MachineParamsToYaml(const MachineParams& params);

// The shipped training machine (assets/machines/training.yaml).
MachineParams DefaultMachineParams();

}  // namespace autodig::hydraulics
