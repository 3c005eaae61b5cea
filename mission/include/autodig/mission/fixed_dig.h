// The paper's Fixed Dig baseline and the deterministic Fixed Dump, as SetpointRoutines over
// core::Machine in manual mode. Targets are normalized cylinder positions
// (hydraulics::Linkage::Normalize: stroke minimum -1, maximum +1) for boom b, stick s, bucket q.
#pragma once

#include "autodig/mission/setpoint_routine.h"

namespace autodig::mission {

// Fixed Dig (paper, digging protocol): entry (b, s, q) = (0.26, 0.07, 0.90), curl/pull
// (s, q) = (-0.20, -0.89), lift b = -0.30; signed 0.5 actions on active axes until within 0.07,
// completed and inactive axes zero, 0.15-s zero hold and 10-s timeout per stage.
struct FixedDigConfig {
  double entry_boom = 0.26;
  double entry_stick = 0.07;
  double entry_bucket = 0.90;
  double curl_stick = -0.20;
  double curl_bucket = -0.89;
  double lift_boom = -0.30;
  double action = 0.5;      // normalized action magnitude
  double tolerance = 0.07;  // normalized position tolerance
  double hold_s = 0.15;     // zero hold per stage [s]
  double timeout_s = 10.0;  // per stage [s]

  template <class A>
  void Serialize(A* a) {
    a->Visit("entry_boom", &entry_boom, -1.0, 1.0);
    a->Visit("entry_stick", &entry_stick, -1.0, 1.0);
    a->Visit("entry_bucket", &entry_bucket, -1.0, 1.0);
    a->Visit("curl_stick", &curl_stick, -1.0, 1.0);
    a->Visit("curl_bucket", &curl_bucket, -1.0, 1.0);
    a->Visit("lift_boom", &lift_boom, -1.0, 1.0);
    a->Visit("action", &action, 0.01, 1.0);
    a->Visit("tolerance", &tolerance, 0.0, 1.0);
    a->Visit("hold_s", &hold_s, 0.0, 10.0);
    a->Visit("timeout_s", &timeout_s, 0.0, 120.0);
  }
};

// Stages "entry", "curl", "lift"; the swing is inactive (zero) throughout.
SetpointRoutine MakeFixedDig(const FixedDigConfig& config, const hydraulics::Linkage& linkage);

// Fixed Dump: with the loaded bucket over the truck, curl out (open the bucket) to
// `open_bucket`, dwell while the load pours out, curl back to `return_bucket`. Only the bucket
// moves; the paper gives no numbers, these are this project's choices.
struct FixedDumpConfig {
  double open_bucket = 0.95;    // normalized bucket target of the curl-out
  double open_action = 0.6;     // action magnitude of the curl-out
  double dwell_s = 1.5;         // zero hold with the bucket open [s]
  double return_bucket = -0.6;  // normalized bucket target of the curl-back
  double return_action = 0.6;
  double tolerance = 0.05;
  double hold_s = 0.15;
  double timeout_s = 10.0;

  template <class A>
  void Serialize(A* a) {
    a->Visit("open_bucket", &open_bucket, -1.0, 1.0);
    a->Visit("open_action", &open_action, 0.01, 1.0);
    a->Visit("dwell_s", &dwell_s, 0.0, 30.0);
    a->Visit("return_bucket", &return_bucket, -1.0, 1.0);
    a->Visit("return_action", &return_action, 0.01, 1.0);
    a->Visit("tolerance", &tolerance, 0.0, 1.0);
    a->Visit("hold_s", &hold_s, 0.0, 10.0);
    a->Visit("timeout_s", &timeout_s, 0.0, 120.0);
  }
};

// Stages "curl_out" (its hold is the dwell), "curl_back".
SetpointRoutine MakeFixedDump(const FixedDumpConfig& config, const hydraulics::Linkage& linkage);

}  // namespace autodig::mission
