#include "autodig/mission/fixed_dig.h"

namespace autodig::mission {

SetpointRoutine MakeFixedDig(const FixedDigConfig& c, const hydraulics::Linkage& linkage) {
  auto stage = [&](const char* name) {
    SetpointStage s;
    s.name = name;
    s.action = c.action;
    s.tolerance = c.tolerance;
    s.hold_s = c.hold_s;
    s.timeout_s = c.timeout_s;
    return s;
  };
  SetpointStage entry = stage("entry");
  entry.target[core::kBoom] = c.entry_boom;
  entry.target[core::kStick] = c.entry_stick;
  entry.target[core::kBucket] = c.entry_bucket;
  SetpointStage curl = stage("curl");
  curl.target[core::kStick] = c.curl_stick;
  curl.target[core::kBucket] = c.curl_bucket;
  SetpointStage lift = stage("lift");
  lift.target[core::kBoom] = c.lift_boom;
  return SetpointRoutine({entry, curl, lift}, linkage);
}

SetpointRoutine MakeFixedDump(const FixedDumpConfig& c, const hydraulics::Linkage& linkage) {
  SetpointStage out;
  out.name = "curl_out";
  out.target[core::kBucket] = c.open_bucket;
  out.action = c.open_action;
  out.tolerance = c.tolerance;
  out.hold_s = c.dwell_s;
  out.timeout_s = c.timeout_s;
  SetpointStage back = out;
  back.name = "curl_back";
  back.target[core::kBucket] = c.return_bucket;
  back.action = c.return_action;
  back.hold_s = c.hold_s;
  return SetpointRoutine({out, back}, linkage);
}

}  // namespace autodig::mission
