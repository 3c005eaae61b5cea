// The RL Tracker's runtime pieces shared by training (envs/) and deployment (deploy/): waypoint
// progress along a task, the 38-D observation, and the action filter that turns policy outputs
// into velocity references. Nothing here knows about MuJoCo.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <vector>

#include "autodig/core/axes.h"
#include "autodig/core/state.h"

namespace autodig::policy {

inline constexpr int kTrackerObsDim = 38;
inline constexpr int kTrackerActDim = 4;
// Names the observation layout below; checkpoints carry it and loaders check it.
// v2: cylinder positions and velocities in the machine runtime's normalized units (+1 at the
// short end), as MACHINE-FACTS "The tracker's 38-D observation" describes; v1 (+1 at the long
// end, over the firmware strokes) is refused.
inline constexpr const char* kTrackerObsContract = "tracker_obs.v2";

enum class TaskMode : std::uint8_t { kApproach = 0, kTransport = 1 };

// A waypoint task: points[0] is where the tip starts, the tracker heads for points[1..].
struct TrackerTask {
  std::vector<Eigen::Vector3d> points;  // machine frame [m]
  TaskMode mode = TaskMode::kApproach;
  double target_pitch_rad = 1.2217304763960306;  // 70 deg approach; 180 deg transport
  double intermediate_tol_m = 0.40;
  double endpoint_tol_m = 0.25;
};

// Progress along a task: the waypoint being tracked, arrivals, distance to the reference path.
//
// The reference path is the tube toward the tracked waypoint: the straight segment from where
// the tip was when that waypoint became the target (the start for the first one) to the
// waypoint. The paper leaves "reference path" undefined; measured against the whole polyline,
// a tracker that arrives at the 40-cm intermediate tolerance is up to 40 cm off the next leg at
// once and the 4-cm tube (Eq. 2) then rewards standing still over any real tracking.
class TrackerProgress {
 public:
  void Reset(const TrackerTask& task, const Eigen::Vector3d& tip);
  // Advances with the latest tip; returns how many waypoints were reached in this update.
  int Update(const TrackerTask& task, const Eigen::Vector3d& tip);

  int target_index() const { return target_; }  // index into task.points (>= 1)
  bool done() const { return done_; }           // final waypoint reached
  // Normalized waypoint-index progress rho in [0, 1] (updated on arrival).
  double progress(const TrackerTask& task) const;
  double path_distance() const { return d_path_; }  // tip to the active tube's axis [m]
  double target_distance() const { return d_target_; }

 private:
  int target_ = 1;
  bool done_ = false;
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();  // tip when the target became active
  double d_path_ = 0.0, d_target_ = 0.0;
};

// Distance from p to the segment a-b [m]. Does not allocate.
double DistanceToSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& p);

// Normalization of the observation (MACHINE-FACTS "The tracker's 38-D observation").
struct TrackerObsConfig {
  // The runtime's normalized-unit ends [m] (boom, stick, bucket): n = 1 - 2 (L - lo)/(hi - lo),
  // +1 at lo, the short end (hydraulics::NormalizedUnitsParams).
  core::CylArray norm_lo{0.070, 0.060, 0.060};
  core::CylArray norm_hi{0.190, 0.210, 0.170};
  // Speed limits per axis in the RATE frame (encoder m/s, yaw rad/s) for positive and
  // negative rates: velocities are divided by the limit of their direction.
  core::AxisArray rate_limit_pos{0.0185, 0.0357, 0.0342, 0.34};
  core::AxisArray rate_limit_neg{0.0351, 0.0444, 0.0419, 0.34};
  double position_norm_m = 1.5;     // tip position and waypoint errors
  double velocity_scale_mps = 0.3;  // tip velocity
  double pitch_norm_rad = 3.141592653589793;
  double pitch_rate_norm_radps = 3.141592653589793;  // 180 deg/s
  double tube_norm_m = 0.04;                         // tube deviation d_path / 0.04
  // The error to the tracked waypoint, compressed: e / |e| * tanh(|e| / scale), so the last
  // centimetres of a 2-cm stop are as visible as the first metre is (2 cm: 0.20, 5 cm: 0.46,
  // 30 cm: 0.995); its direction is kept at any distance, and the final waypoint's error stays
  // linear (e / position_norm). 0: linear like the other two.
  double tracked_error_scale_m = 0.10;
};

// Control periods of an episode and of its time limit: the episode's (at least 1) from
// episode_s, the limit's from timeout_s, or the episode's when timeout_s is 0.
struct TrackerSteps {
  int episode = 1, timeout = 1;
};
TrackerSteps TrackerStepsFor(double episode_s, double timeout_s, double period_s);

// Builds the 38-D observation into out[0..37]. Returns false (and leaves out untouched) if any
// value would not be finite: the runtime refuses such an observation. Does not allocate.
//  [0..5]  cylinder positions n in [-1, 1] (+1 at the short end), cylinder velocities over
//          the limit of their direction with the sign of n (+ shortening), clamped
//  [6..8]  sin(yaw), cos(yaw), yaw rate / limit
//  [9..14] tip / position_norm, tip velocity / velocity_scale
//  [15..23] errors (w - tip) to the tracked (compressed, tracked_error_scale_m), the next and
//          the final waypoint (over position_norm)
//  [24..26] path progress rho, tube deviation d_path/tube_norm (clamped to 10), terminal flag
//  [27..28] task one-hot (approach, transport)
//  [29]    episode progress in [0, 1]
//  [30..33] previous action in [-1, 1]
//  [34..37] pitch, target pitch, pitch error (shortest angle) over pitch_norm; pitch rate
bool BuildTrackerObservation(const TrackerObsConfig& cfg, const core::MachineState& state,
                             const TrackerTask& task, const TrackerProgress& progress,
                             double episode_progress, const core::AxisArray& prev_action,
                             float* out);

// Policy action -> velocity command: clamp to [-1, 1] (NaN -> 0), first-order smoothing, then
// scale by the command-direction speed limits (the same limits the STM32's loop uses).
struct ActionFilterConfig {
  // New-action weight of the smoothing (1 = no smoothing).
  double smoothing = 0.6;
  // Command-direction speed limits: cylinder m/s (positive: boom/stick lengthen, bucket
  // shortens), swing rad/s.
  core::AxisArray speed_limit_pos{0.0185, 0.0357, 0.0419, 0.34};
  core::AxisArray speed_limit_neg{0.0351, 0.0444, 0.0342, 0.34};
};

class ActionFilter {
 public:
  explicit ActionFilter(const ActionFilterConfig& cfg = {}) : cfg_(cfg) {}
  void Reset() { filtered_ = {0, 0, 0, 0}; }
  // Returns the velocity command for a raw policy action. Does not allocate.
  core::Command Apply(const float* action);
  const core::AxisArray& filtered() const { return filtered_; }  // in [-1, 1]
  const ActionFilterConfig& config() const { return cfg_; }

 private:
  ActionFilterConfig cfg_;
  core::AxisArray filtered_{0, 0, 0, 0};
};

}  // namespace autodig::policy
