#include "autodig/hydraulics/machine_params.h"

#include <cmath>
#include <string>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::hydraulics {
namespace {

[[noreturn]] void Fail(const std::string& file, const std::string& key, const std::string& what) {
  throw core::ConfigError(file + ": key '" + key + "': " + what);
}

std::string Num(double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%g", x);
  return buf;
}

}  // namespace

void ValidateMachineParams(const MachineParams& p, const std::string& file) {
  // The linkage first: its key is part of the message it returns ("linkage.<axis>...: why").
  if (std::string why = Linkage::Check(p.linkage); !why.empty()) {
    const auto colon = why.find(':');
    Fail(file, why.substr(0, colon), why.substr(colon == std::string::npos ? 0 : colon + 2));
  }
  const Linkage linkage(p.linkage);
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    const auto axis = static_cast<core::Axis>(i);
    const std::string k = "hydraulics." + std::string(core::kAxisNames[i]);
    const AxisHydraulicParams& a = p.hydraulics.axis[i];
    if (!(a.end_stop_min < a.end_stop_max))
      Fail(file, k + ".end_stop_min", "must be below end_stop_max (" + Num(a.end_stop_max) + ")");
    // The stops must lie within the range where the linkage is defined and monotonic.
    const double lo = linkage.StrokeMin(axis), hi = linkage.StrokeMax(axis), tol = 1e-12;
    if (a.end_stop_min < lo - tol || a.end_stop_min > hi + tol)
      Fail(file, k + ".end_stop_min",
           "value " + Num(a.end_stop_min) + " is outside the linkage stroke [" + Num(lo) + ", " +
               Num(hi) + "]");
    if (a.end_stop_max < lo - tol || a.end_stop_max > hi + tol)
      Fail(file, k + ".end_stop_max",
           "value " + Num(a.end_stop_max) + " is outside the linkage stroke [" + Num(lo) + ", " +
               Num(hi) + "]");
  }
}

MachineParams LoadMachineParams(const std::string& yaml_path) {
  MachineParams p = core::LoadConfig<MachineParams>(yaml_path);
  ValidateMachineParams(p, yaml_path);
  return p;
}

MachineParams LoadMachineParamsFromString(const std::string& yaml, const std::string& name) {
  MachineParams p = core::LoadConfigFromString<MachineParams>(yaml, name);
  ValidateMachineParams(p, name);
  return p;
}

std::string MachineParamsToYaml(const MachineParams& p) { return core::ConfigToYaml(p); }

void SaveMachineParams(const MachineParams& p, const std::string& yaml_path) {
  core::SaveConfig(p, yaml_path);
}

MachineParams DefaultMachineParams() {
  return LoadMachineParams(core::AssetPath("machines/training.yaml"));
}

}  // namespace autodig::hydraulics
