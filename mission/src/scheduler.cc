#include "autodig/mission/scheduler.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "autodig/mission/control_loop.h"
#include "autodig/planning/dls.h"
#include "autodig/planning/plan.h"

namespace autodig::mission {
namespace {
constexpr int kFollowerCycles = 40000;

}  // namespace

CatalogTargets::CatalogTargets(std::vector<Eigen::Vector2d> targets)
    : targets_(std::move(targets)) {
  if (targets_.empty()) throw std::invalid_argument("catalog targets: the list is empty");
}

void CatalogTargets::Reset() { index_ = (index_ + 1) % int(targets_.size()); }

std::optional<perception::Target> CatalogTargets::Update(const perception::ElevationMap& map) {
  const Eigen::Vector2d xy = targets_[std::size_t(std::max(0, index_))];
  int ix, iy;
  if (!map.grid.CellOf(xy.x(), xy.y(), &ix, &iy)) return std::nullopt;
  double z = -1e9;
  for (int dy = -1; dy <= 1; ++dy)
    for (int dx = -1; dx <= 1; ++dx)
      if (map.grid.Contains(ix + dx, iy + dy) && map.Valid(ix + dx, iy + dy))
        z = std::max(z, map.Surface(ix + dx, iy + dy));
  if (z < -1e8) return std::nullopt;
  perception::Target t;
  t.position = {xy.x(), xy.y(), z};
  t.cell_ix = ix;
  t.cell_iy = iy;
  return t;
}

Scheduler::Scheduler(MotionInterface* motion, const hydraulics::MachineParams& machine,
                     const planning::IkSolver& ik, const planning::PlannerConfig& planner,
                     perception::TargetSelector* selector, policy::TrackerRunner* runner,
                     SchedulerConfig config)
    : motion_(motion),
      machine_(machine),
      ik_(ik),
      planner_(planner),
      selector_(selector),
      runner_(runner),
      cfg_(std::move(config)) {}

double Scheduler::SurfaceAlongDig(const Eigen::Vector2d& xy, double fallback) const {
  // The mean surface under the dig's path: from the entry (a little beyond the pre-dig point)
  // along the drag toward the machine, so that a dig into an earlier hole is planned from its
  // floor, not from its rim.
  const Eigen::Vector2d axis = core::Kinematics::Default().swing_axis().head<2>();
  const Eigen::Vector2d out = xy - axis;
  const double r = out.norm();
  if (r < 1e-6) return fallback;
  const Eigen::Vector2d u = out / r;
  double sum = 0;
  int n = 0;
  for (int k = 0; k <= 8; ++k) {
    const Eigen::Vector2d p = xy + u * (0.05 - 0.05 * k);  // +5 cm .. -35 cm radially
    int ix, iy;
    if (last_map_.grid.CellOf(p.x(), p.y(), &ix, &iy) && last_map_.Valid(ix, iy)) {
      sum += last_map_.Surface(ix, iy);
      ++n;
    }
  }
  return n ? sum / n : fallback;
}

bool Scheduler::Within(const TrackerMotionResult& m, double tolerance_m) {
  // Only a run that merely ran out of time counts (not a fault or a refused observation).
  return m.timed_out && m.final_distance_m <= tolerance_m;
}

double Scheduler::NowMachine() {
  core::MachineState s;
  motion_->Read(&s);
  return s.stamp_s;
}

bool Scheduler::Select(const MissionIo& io, ScoopReport* r) {
  // Renewed terrain observation: the pile changed, so the selector's history starts again.
  selector_->Reset();
  for (double allowed : {cfg_.selection_timeout_s, cfg_.selection_retry_s}) {
    if (!(allowed > 0)) break;
    double t0 = std::nan(""), t = 0;
    perception::ElevationMap map;
    while (true) {
      if (!io.observe(&map, &t)) {
        r->error = "select: no elevation map (sensor)";
        return false;
      }
      if (std::isnan(t0)) t0 = t;
      ++r->maps;
      const std::optional<perception::Target> target = selector_->Update(map);
      last_map_ = map;
      if (target) {
        r->selection_s += t - t0;
        r->target_found = true;
        r->target = target->position;
        return true;
      }
      if (t - t0 >= allowed) {
        r->selection_s += t - t0;
        break;
      }
    }
  }
  r->error = "select: no confirmed target within the selection time";
  return false;
}

PhaseRun Scheduler::RunSkill(DigSkill* skill) {
  // RunOwnedLoop's controller shape; reaching the skill's step cap ends the dig normally.
  struct Adapter {
    DigSkill* skill;
    MotionInterface* motion;
    int steps = 0;
    void Start() {
      core::MachineState s;
      motion->Read(&s);
      skill->Start(s);
      steps = 0;
    }
    core::Command Step(const core::MachineState& s) {
      ++steps;
      return skill->Step(s);
    }
    bool done() const { return skill->done() || steps > skill->max_steps(); }
  } adapter{skill, motion_};
  PhaseRun out;
  const LoopRun r = RunOwnedLoop(motion_, skill->name(), core::CommandMode::kNormalized, &adapter,
                                 skill->max_steps() + 2, "the dig skill did not finish");
  out.duration_s = r.duration_s;
  out.ok = r.ok;
  if (!r.ok) out.error = std::string(skill->name()) + ": " + r.error;
  return out;
}

MissionReport Scheduler::Run(const MissionIo& io) {
  MissionReport out;
  const double t_start = NowMachine();
  const hydraulics::Linkage linkage(machine_.linkage);
  const Eigen::Vector2d axis_xy = core::Kinematics::Default().swing_axis().head<2>();
  std::string current_stage;
  auto stage = [&](int i, const char* name) {
    current_stage = name;
    if (io.on_stage) io.on_stage(i, name);
  };
  for (int i = 1; i <= cfg_.scoops; ++i) {
    ScoopReport r;
    r.index = i;
    const std::size_t first_handoff = motion_->handoffs().size();
    const double t_scoop = NowMachine();
    auto finish = [&](bool ok) {
      r.ok = ok;
      if (!ok) r.failed_stage = current_stage;
      const auto& h = motion_->handoffs();
      r.handoffs.assign(h.begin() + std::ptrdiff_t(first_handoff), h.end());
      r.duration_s = NowMachine() - t_scoop;
      out.scoops.push_back(r);
    };
    if (io.empty_and_tare) io.empty_and_tare();

    stage(i, "select");
    if (!Select(io, &r)) {
      finish(false);
      break;
    }

    stage(i, "approach");
    core::MachineState s;
    motion_->Read(&s);
    const planning::Plan plan =
        planning::PlanFromTarget(r.target, s.tip_pos_m, ik_, planner_, planning::JointsOf(s));
    if (!plan.ok) {
      r.error = "plan: " + plan.goal.reason;
      finish(false);
      break;
    }
    r.pre_dig = plan.goal.executed_target;
    if (runner_) {
      policy::TrackerTask task = TrackerTaskFrom(plan.waypoints);
      if (cfg_.approach_tolerance_m > 0) task.endpoint_tol_m = cfg_.approach_tolerance_m;
      const TrackerMotionResult m = RunTracker(motion_, runner_, task);
      r.approach_s = m.duration_s;
      r.approach_final_m = m.final_distance_m;
      r.approach_timed_out = m.timed_out;
      // A tighter tolerance is what the tracker aims for; the plan's own is what it must meet.
      if (!m.ok && !Within(m, plan.waypoints.endpoint_tolerance_m)) {
        r.error = "approach (RL Tracker): " + m.error;
        finish(false);
        break;
      }
    } else {
      WaypointFollower f({WaypointFromJoints(linkage, plan.goal.ik.q, 1.0, "pre_dig")},
                         cfg_.cycle.follower, planning::AxisLimitsFromParams(machine_));
      const LoopRun m = RunOwnedLoop(motion_, "positioner", core::CommandMode::kVelocity, &f,
                                     kFollowerCycles, "cycle cap reached before the pre-dig pose");
      r.approach_s = m.duration_s;
      if (!m.ok) {
        r.error = "approach (scripted): " + m.error;
        finish(false);
        break;
      }
    }

    stage(i, "dig");
    // The skill digs where the approach brought the bucket: below the executed pre-dig goal
    // (the selected target after the pool margin, X >= min_x and reach), from the surface the
    // last map shows along its path.
    r.dig_xy = r.pre_dig.head<2>();
    r.dig_surface_z = SurfaceAlongDig(r.dig_xy, r.target.z());
    const PhaseRun dig = skill_ ? RunSkill(skill_)
                                : RunDigPhase(motion_, cfg_.dig, cfg_.cycle, machine_, ik_,
                                              r.dig_xy, r.dig_surface_z);
    r.dig_s = dig.duration_s;
    r.dig_stages = dig.stages;
    if (!dig.ok) {
      r.error = dig.error;
      finish(false);
      break;
    }

    if (io.bucket_fill) r.fill_after_dig_kg = io.bucket_fill();
    stage(i, "transport");
    if (runner_) {
      motion_->Read(&s);
      const planning::Plan tp =
          planning::PlanTransport(s.tip_pos_m, ik_, planner_, planning::JointsOf(s));
      if (!tp.ok) {
        r.error = "transport plan: " + tp.goal.reason;
        finish(false);
        break;
      }
      policy::TrackerTask task = TrackerTaskFrom(tp.waypoints);
      if (cfg_.transport_tolerance_m > 0) task.endpoint_tol_m = cfg_.transport_tolerance_m;
      const TrackerMotionResult m = RunTracker(motion_, runner_, task);
      r.transport_s = m.duration_s;
      r.transport_final_m = m.final_distance_m;
      r.transport_timed_out = m.timed_out;
      if (!m.ok && !Within(m, tp.waypoints.endpoint_tolerance_m)) {
        r.error = "transport (RL Tracker): " + m.error;
        finish(false);
        break;
      }
    } else {
      const PhaseRun carry = RunCarryPhase(motion_, cfg_.cycle, machine_, ik_);
      r.transport_s = carry.duration_s;
      if (!carry.ok) {
        r.error = carry.error;
        finish(false);
        break;
      }
    }

    if (io.bucket_fill) r.fill_before_dump_kg = io.bucket_fill();
    if (io.weigh) r.scale_before_dump_kg = io.weigh();
    stage(i, "dump");
    const PhaseRun dump = RunDumpPhase(motion_, cfg_.cycle, machine_);
    r.dump_s = dump.duration_s;
    if (!dump.ok) {
      r.error = dump.error;
      finish(false);
      break;
    }
    r.payload_kg = io.weigh ? io.weigh() : 0.0;
    out.total_kg += r.payload_kg;
    finish(true);
  }
  out.duration_s = NowMachine() - t_start;
  out.ok = int(out.scoops.size()) == cfg_.scoops;
  for (const ScoopReport& r : out.scoops)
    if (!r.ok) {
      out.ok = false;
      out.error = "scoop " + std::to_string(r.index) + ": " + r.error;
    }
  return out;
}

}  // namespace autodig::mission
