// The paper's Fixed Dig baseline and the deterministic Fixed Dump as the machine's runtime runs
// them (MACHINE-FACTS, "Fixed Dig / Fixed Dump as run on the machine"): SetpointRoutines in
// velocity mode over core::Machine, targets in the runtime's normalized cylinder units
// (hydraulics::Linkage::Normalize: +1 at the short end) for boom b, stick s, bucket q.
#pragma once

#include "autodig/mission/setpoint_routine.h"

namespace autodig::mission {

// The servo law both routines share: per named axis, zero within `tolerance`, otherwise
// clamp(gain |e|, min_speed, max_speed) of the direction's speed limit; a zero hold after each
// stage; a stage not complete within timeout_s is a terminal failure.
struct ServoLawConfig {
  double gain = 1.5;
  double min_speed = 0.5;
  double max_speed = 0.5;
  double tolerance = 0.07;  // normalized position tolerance
  double hold_s = 0.15;     // zero hold per stage [s]
  double timeout_s = 10.0;  // per stage [s]

  template <class A>
  void Serialize(A* a) {
    a->Visit("gain", &gain, 0.0, 100.0);
    a->Visit("min_speed", &min_speed, 0.01, 1.0);
    a->Visit("max_speed", &max_speed, 0.01, 1.0);
    a->Visit("tolerance", &tolerance, 0.0, 1.0);
    a->Visit("hold_s", &hold_s, 0.0, 10.0);
    a->Visit("timeout_s", &timeout_s, 0.0, 120.0);
  }
};

// Fixed Dig (paper, digging protocol): entry (b, s, q) = (0.26, 0.07, 0.90), curl/pull
// (s, q) = (-0.20, -0.89), lift b = -0.30. Note: bucket -0.89 is 164 mm, beyond the 160-mm
// stroke; at 160 mm the error is 0.072, just outside the tolerance.
struct FixedDigConfig {
  double entry_boom = 0.26;
  double entry_stick = 0.07;
  double entry_bucket = 0.90;
  double curl_stick = -0.20;
  double curl_bucket = -0.89;
  double lift_boom = -0.30;
  ServoLawConfig servo;

  template <class A>
  void Serialize(A* a) {
    a->Visit("entry_boom", &entry_boom, -1.0, 1.0);
    a->Visit("entry_stick", &entry_stick, -1.0, 1.0);
    a->Visit("entry_bucket", &entry_bucket, -1.0, 1.0);
    a->Visit("curl_stick", &curl_stick, -1.0, 1.0);
    a->Visit("curl_bucket", &curl_bucket, -1.0, 1.0);
    a->Visit("lift_boom", &lift_boom, -1.0, 1.0);
    a->Visit("servo", &servo);
  }
};

// Stages "entry", "curl", "lift"; the swing is inactive (zero) throughout.
SetpointRoutine MakeFixedDig(const FixedDigConfig& config, const hydraulics::Linkage& linkage,
                             const planning::AxisLimits& limits);

// Fixed Dump: one stage, bucket -> 0.90 (open), with the loaded bucket over the truck; only the
// bucket moves.
struct FixedDumpConfig {
  double open_bucket = 0.90;
  ServoLawConfig servo;

  template <class A>
  void Serialize(A* a) {
    a->Visit("open_bucket", &open_bucket, -1.0, 1.0);
    a->Visit("servo", &servo);
  }
};

// Stage "dump".
SetpointRoutine MakeFixedDump(const FixedDumpConfig& config, const hydraulics::Linkage& linkage,
                              const planning::AxisLimits& limits);

}  // namespace autodig::mission
