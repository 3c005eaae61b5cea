// The mission scheduler: the paper's repeated excavation cycle (Fig. "Repeated excavation
// workflow") over one MotionInterface, for a number of scoops:
//   observe the terrain (elevation maps) -> select a target (the Temporal Target Selector, or a
//   baseline) -> plan the pre-dig goal and the approach waypoints -> approach (RL Tracker) ->
//   dig and lift (the dig skill) -> loaded transport (RL Tracker) to the unloading location ->
//   Fixed Dump -> weigh -> observe again.
// Nothing here knows whether the machine, the maps and the scale are simulated: the site comes
// in as a core::Machine (through the interface) and the callbacks of MissionIo.
//
// Without a tracker policy, approach and transport are the scripted joint-space motions (the
// follower to the pre-dig pose, the carry to the dump pose), as in `soil demo`.
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "autodig/mission/dig_cycle.h"
#include "autodig/mission/dig_skill.h"
#include "autodig/mission/motion_interface.h"
#include "autodig/mission/tracker_motion.h"
#include "autodig/perception/elevation_map.h"
#include "autodig/perception/target_selector.h"
#include "autodig/planning/config.h"
#include "autodig/planning/ik.h"

namespace autodig::mission {

struct SchedulerConfig {
  int scoops = 5;
  // Time allowed for a confirmed target per scoop, on the maps' clock [s] (paper: 8 s), and
  // one retry of this length when the first finds none (paper, runs S2/S3: 12 s; 0 = none).
  double selection_timeout_s = 8.0;
  double selection_retry_s = 12.0;
  DigMethod dig = DigMethod::kReferenceDig;
  // Endpoint tolerances the tracker's approach and transport aim for [m] (0: the planner's,
  // 0.25 m). The policy is trained on 2-cm precise moves as well, so it can place the bucket
  // closer than the tolerance of the paper's motion protocols where the site needs it (the dump
  // over a truck bed smaller than that circle; ACT's start). A run that times out within the
  // planner's tolerance still completes the stage.
  double approach_tolerance_m = 0.0;
  double transport_tolerance_m = 0.0;
  DigCycleConfig cycle;

  template <class A>
  void Serialize(A* a) {
    a->Visit("scoops", &scoops, 1, 1000);
    a->Visit("selection_timeout_s", &selection_timeout_s, 0.1, 600.0);
    a->Visit("selection_retry_s", &selection_retry_s, 0.0, 600.0);
    a->Visit("approach_tolerance_m", &approach_tolerance_m, 0.0, 1.0);
    a->Visit("transport_tolerance_m", &transport_tolerance_m, 0.0, 1.0);
    a->Visit("cycle", &cycle);
  }
};

// What the scheduler needs from the site.
struct MissionIo {
  // The next elevation map, with its time [s]; the call advances the site's clock by the
  // sensor's period (the simulator steps the machine meanwhile). False: no map (sensor fault).
  std::function<bool(perception::ElevationMap* map, double* stamp_s)> observe;
  // The scale's reading [kg], and emptying the truck and re-taring it (before each scoop, as the
  // paper weighs each scoop).
  std::function<double()> weigh;
  std::function<void()> empty_and_tare;
  // Optional (simulator truth, for reports): soil in the bucket now [kg].
  std::function<double()> bucket_fill;
  // Progress: a stage of scoop `scoop` (1-based) begins: "select", "approach", "dig",
  // "transport", "dump".
  std::function<void(int scoop, const std::string& stage)> on_stage;
};

struct ScoopReport {
  int index = 0;  // 1-based
  bool ok = false;
  std::string error;  // the stage that failed and why
  // The stage that failed, as MissionIo::on_stage names it ("select", "approach", "dig",
  // "transport", "dump"; a plan counts as its motion's stage); empty when the scoop completed.
  std::string failed_stage;
  // Selection.
  bool target_found = false;
  Eigen::Vector3d target = Eigen::Vector3d::Zero();   // raw selected surface point [m]
  Eigen::Vector3d pre_dig = Eigen::Vector3d::Zero();  // executed pre-dig goal [m]
  Eigen::Vector2d dig_xy = Eigen::Vector2d::Zero();   // where the skill digs [m]
  double dig_surface_z = 0;  // mean surface along the dig path, from the last map [m]
  int maps = 0;              // maps fed to the selector
  double selection_s = 0;    // maps' clock [s]
  // Motion (machine clock [s]); final distances of the tracker stages [m] (NaN if scripted).
  double approach_s = 0, dig_s = 0, transport_s = 0, dump_s = 0;
  double approach_final_m = std::numeric_limits<double>::quiet_NaN();
  double transport_final_m = std::numeric_limits<double>::quiet_NaN();
  // The tracker stage ran to its time limit (and went on only because it ended within the
  // plan's tolerance); the "no stage timeout" is both false.
  bool approach_timed_out = false, transport_timed_out = false;
  double duration_s = 0;  // the whole scoop, selection included
  double payload_kg = 0;  // scale reading after the dump
  // Soil in the bucket after the dig and before the dump [kg] (NaN without io.bucket_fill).
  double fill_after_dig_kg = std::numeric_limits<double>::quiet_NaN();
  double fill_before_dump_kg = std::numeric_limits<double>::quiet_NaN();
  // The scale before the dump [kg]: what fell from the bucket into the truck on the way.
  double scale_before_dump_kg = 0;
  // Soil that left the bucket during transport and missed the truck [kg] (NaN without
  // io.bucket_fill): fill after the dig - fill before the dump - scale before the dump.
  double TransportLossKg() const {
    return fill_after_dig_kg - fill_before_dump_kg - scale_before_dump_kg;
  }
  std::vector<HandoffReport> handoffs;
  std::vector<StageReport> dig_stages;  // Fixed Dig's stages (timeouts show here)
};

struct MissionReport {
  bool ok = false;  // every scoop completed
  std::string error;
  std::vector<ScoopReport> scoops;
  double total_kg = 0;
  double duration_s = 0;
};

// A fixed sequence of dig targets as a selector (the payload study's shared catalog): each
// Reset() (the scheduler resets before every scoop) moves to the next target, the first Reset()
// to the first; Update() returns it with Z from the map's surface there (the highest valid cell
// within one cell), or nothing while the map has no valid cell near it. After the last target
// the sequence starts again.
class CatalogTargets final : public perception::TargetSelector {
 public:
  explicit CatalogTargets(std::vector<Eigen::Vector2d> targets);
  std::optional<perception::Target> Update(const perception::ElevationMap& map) override;
  void Reset() override;
  std::string_view name() const override { return "Catalog"; }
  int index() const { return index_; }  // current target, 0-based (-1 before the first Reset)

 private:
  std::vector<Eigen::Vector2d> targets_;
  int index_ = -1;
};

class Scheduler {
 public:
  // `runner` may be null (scripted approach and transport). The unloading location of the
  // transport is planner.waypoints.unload_xyz_m; the scripted carry goes to
  // config.cycle.carry.dump_pivot_xyz. All referenced objects must outlive the scheduler.
  Scheduler(MotionInterface* motion, const hydraulics::MachineParams& machine,
            const planning::IkSolver& ik, const planning::PlannerConfig& planner,
            perception::TargetSelector* selector, policy::TrackerRunner* runner,
            SchedulerConfig config);

  // Runs config.scoops cycles; stops at the first failed stage (the machine is then in safe
  // zero or released with a confirmed zero).
  MissionReport Run(const MissionIo& io);

  // Digs with `skill` (not owned; null: config.dig) from the next scoop on.
  void set_dig_skill(DigSkill* skill) { skill_ = skill; }

 private:
  bool Select(const MissionIo& io, ScoopReport* r);
  // Mean surface height of the last map along the dig's radial path at `xy` [m]; `fallback`
  // where it has no valid cell.
  double SurfaceAlongDig(const Eigen::Vector2d& xy, double fallback) const;
  double NowMachine();
  // The tracker stopped at its time limit within `tolerance_m` of the final waypoint.
  static bool Within(const TrackerMotionResult& m, double tolerance_m);
  PhaseRun RunSkill(DigSkill* skill);

  MotionInterface* motion_;
  hydraulics::MachineParams machine_;
  const planning::IkSolver& ik_;
  planning::PlannerConfig planner_;
  perception::TargetSelector* selector_;
  policy::TrackerRunner* runner_;
  SchedulerConfig cfg_;
  perception::ElevationMap last_map_;
  DigSkill* skill_ = nullptr;
};

}  // namespace autodig::mission
