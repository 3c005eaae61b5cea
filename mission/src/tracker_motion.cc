#include "autodig/mission/tracker_motion.h"

#include "autodig/hydraulics/actuator.h"
#include "autodig/mission/control_loop.h"

namespace autodig::mission {

policy::TrackerObsConfig TrackerObsConfigFor(const hydraulics::MachineParams& p) {
  policy::TrackerObsConfig c;
  for (int a = 0; a < 3; ++a) {
    c.norm_lo[a] = p.linkage.normalized.lo_m[std::size_t(a)];
    c.norm_hi[a] = p.linkage.normalized.hi_m[std::size_t(a)];
  }
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    const auto& ax = p.hydraulics.axis[a];
    // Rate frame: a positive rate is a positive command except for the bucket.
    const bool flip = hydraulics::kCommandToRate[a] < 0;
    c.rate_limit_pos[a] = flip ? ax.negative.speed_limit : ax.positive.speed_limit;
    c.rate_limit_neg[a] = flip ? ax.positive.speed_limit : ax.negative.speed_limit;
  }
  return c;
}

policy::ActionFilterConfig TrackerFilterConfigFor(const hydraulics::MachineParams& p,
                                                  double smoothing) {
  policy::ActionFilterConfig c;
  c.smoothing = smoothing;
  for (std::size_t a = 0; a < core::kNumAxes; ++a) {
    c.speed_limit_pos[a] = p.hydraulics.axis[a].positive.speed_limit;
    c.speed_limit_neg[a] = p.hydraulics.axis[a].negative.speed_limit;
  }
  return c;
}

policy::TrackerRunnerConfig TrackerRunnerConfigFor(const hydraulics::MachineParams& p,
                                                   double smoothing, double episode_time_s,
                                                   double control_period_s, double timeout_s) {
  policy::TrackerRunnerConfig c;
  c.timeout_s = timeout_s;
  c.obs = TrackerObsConfigFor(p);
  c.filter = TrackerFilterConfigFor(p, smoothing);
  c.episode_time_s = episode_time_s;
  c.control_period_s = control_period_s;
  return c;
}

policy::TrackerTask TrackerTaskFrom(const planning::WaypointSet& w) {
  policy::TrackerTask t;
  t.points = w.points;
  t.mode = w.mode == planning::TaskMode::kTransport ? policy::TaskMode::kTransport
                                                    : policy::TaskMode::kApproach;
  t.target_pitch_rad = w.target_pitch;
  t.intermediate_tol_m = w.intermediate_tolerance_m;
  t.endpoint_tol_m = w.endpoint_tolerance_m;
  return t;
}

namespace {
// RunOwnedLoop's controller shape over a TrackerRunner.
struct TrackerStage {
  policy::TrackerRunner* runner;
  const policy::TrackerTask* task;
  MotionInterface* motion;
  void Start() {
    core::MachineState s;
    motion->Read(&s);
    runner->Start(*task, s);
  }
  core::Command Step(const core::MachineState& s) { return runner->Step(s); }
  bool done() const { return runner->done(); }
};
}  // namespace

TrackerMotionResult RunTracker(MotionInterface* motion, policy::TrackerRunner* runner,
                               const policy::TrackerTask& task) {
  TrackerMotionResult out;
  TrackerStage stage{runner, &task, motion};
  const LoopRun r = RunOwnedLoop(motion, kTrackerOwner, core::CommandMode::kVelocity, &stage,
                                 runner->timeout_steps() + 2, "the tracker did not finish");
  core::MachineState s;
  motion->Read(&s);
  out.duration_s = r.duration_s;
  out.steps = runner->steps();
  out.final_distance_m = runner->final_distance();
  out.final_pitch_rad = s.bucket_pitch_rad;
  out.ok = r.ok && runner->success();
  if (!r.ok)
    out.error = r.error;
  else if (runner->observation_refused())
    out.error = "the observation was not finite; the tracker stopped";
  else if (!runner->success()) {
    out.timed_out = true;
    out.error = "time limit: " + std::to_string(out.final_distance_m) +
                " m from the final waypoint after " + std::to_string(out.steps) + " steps";
  }
  return out;
}

}  // namespace autodig::mission
