// Kinematic bucket paths for checking the soil physics without MuJoCo (tests, demos, bench):
// keyframes of the teeth-tip position and the bucket angle, played back at a given time step.
#pragma once

#include <cstdint>
#include <vector>

#include "autodig/soil/soil_model.h"

namespace autodig::soil {

// The bucket with its y axis horizontal (all pitch joints are about it) at swing yaw `yaw`:
// `angle` is the angle of the bucket_link x axis (pivot -> teeth) below the horizontal radial
// direction (cos yaw, sin yaw, 0): 90 deg = teeth straight down (cavity away from the machine,
// mouth facing it), 180 deg = teeth pointing back at the machine (mouth up, carrying), 0 = teeth
// forward (mouth down, dumped). Rad, m, machine frame.
BucketPose PoseFromTip(const BucketParams& bucket, double tip_x, double tip_y, double tip_z,
                       double angle, double yaw);

struct DigKeyframe {
  double x = 0, y = 0, z = 0;  // teeth tip, machine frame, m
  double angle = 0;            // bucket angle (see PoseFromTip), rad
  double yaw = 0;              // swing yaw of the bucket plane, rad
  double speed = 0.045;        // m/s of the tip/pivot on the segment that ends here
  double angular_speed = 0.6;  // rad/s of the bucket angle on that segment
  double hold = 0.0;           // s to stay here after arriving
};

// Between keyframes the bucket pivot moves on a straight line and the angle and yaw change
// linearly (a curl with the pivot held is a rotation about the pivot, as the bucket cylinder
// makes it); the segment lasts long enough for both speed limits.
class ScriptedPath {
 public:
  ScriptedPath(const BucketParams& bucket, std::vector<DigKeyframe> keys);
  double duration() const { return times_.empty() ? 0 : times_.back(); }
  BucketPose At(double t) const;  // pose and exact velocities at time t (clamped)
  const std::vector<DigKeyframe>& keys() const { return keys_; }

 private:
  BucketParams bucket_;
  std::vector<DigKeyframe> keys_;
  std::vector<std::array<double, 3>> pivots_;
  std::vector<double> times_;  // arrival time at key i; hold ends at times_[i] + hold
};

// Reference dig at (x, y) on the current surface: start above it with the teeth down,
// penetrate to `depth`, drag `drag` m toward the machine while curling, curl about the pivot
// to the carrying angle, lift 0.3 m. depth ~0.10 m: a full bucket; ~0.02 m: a shallow scrape.
std::vector<DigKeyframe> PenetrateDragCurl(const SoilModel& model, double x, double y, double depth,
                                           double drag = 0.30);
// From the last keyframe: carry to above the truck centre, curl out and hold until empty.
std::vector<DigKeyframe> CarryAndDump(const SoilModel& model, const DigKeyframe& from);

struct DigRun {
  double fill_mass = 0;      // kg in the bucket at the end
  double max_fill_mass = 0;  // kg
  double spilled_mass = 0;   // kg released over the run (all destinations)
  double truck_mass = 0;     // kg in the truck at the end
  double scale_reading = 0;  // kg shown by the scale at the end
  double max_cut_force = 0;  // N, filtered
  int steps = 0;
  double mean_step_us = 0;  // mean wall time of Step(), microseconds
  double p99_step_us = 0;
};
// Plays `path` through `model` at step dt (s).
DigRun RunPath(SoilModel* model, const ScriptedPath& path, double dt);

// Micro-benchmark: `repeats` reference digs on a freshly reset level pile; returns the mean
// time per Step() in microseconds over the steps where the bucket touched soil (and its p99 in
// *p99_us if given).
double MeasureSoilStepMicros(const SoilParams& params, int repeats = 3, std::uint64_t seed = 1,
                             double* p99_us = nullptr);

}  // namespace autodig::soil
