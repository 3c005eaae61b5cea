#include "autodig/mission/fixed_dig.h"

namespace autodig::mission {
namespace {
SetpointStage Stage(const char* name, const ServoLawConfig& c) {
  SetpointStage s;
  s.name = name;
  s.gain = c.gain;
  s.min_speed = c.min_speed;
  s.max_speed = c.max_speed;
  s.tolerance = c.tolerance;
  s.hold_s = c.hold_s;
  s.timeout_s = c.timeout_s;
  return s;
}
}  // namespace

SetpointRoutine MakeFixedDig(const FixedDigConfig& c, const hydraulics::Linkage& linkage,
                             const planning::AxisLimits& limits) {
  SetpointStage entry = Stage("entry", c.servo);
  entry.target[core::kBoom] = c.entry_boom;
  entry.target[core::kStick] = c.entry_stick;
  entry.target[core::kBucket] = c.entry_bucket;
  SetpointStage curl = Stage("curl", c.servo);
  curl.target[core::kStick] = c.curl_stick;
  curl.target[core::kBucket] = c.curl_bucket;
  SetpointStage lift = Stage("lift", c.servo);
  lift.target[core::kBoom] = c.lift_boom;
  return SetpointRoutine({entry, curl, lift}, linkage, limits);
}

SetpointRoutine MakeFixedDump(const FixedDumpConfig& c, const hydraulics::Linkage& linkage,
                              const planning::AxisLimits& limits) {
  SetpointStage dump = Stage("dump", c.servo);
  dump.target[core::kBucket] = c.open_bucket;
  return SetpointRoutine({dump}, linkage, limits);
}

}  // namespace autodig::mission
