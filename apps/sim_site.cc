#include "sim_site.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "autodig/core/files.h"
#include "autodig/perception/machine_bodies.h"
#include "autodig/planning/dls.h"
#include "site.h"
#ifdef AUTODIG_HAS_ACT
#include "act_skill.h"
#endif
#include "tracker_setup.h"

namespace autodig::apps {

void AddSimSiteOptions(Args* args) {
  args->Opt("policy", "", "RL Tracker policy (e.g. runs/main/policy.bin); empty: scripted motion")
      .Opt("machine", core::AssetPath("machines/training.yaml"), "machine parameters")
      .Opt("soil", core::AssetPath("soil/default.yaml"), "soil parameters")
      .Opt("selector-config", core::AssetPath("perception/selector.yaml"), "selector config")
      .Opt("map-config", core::AssetPath("perception/elevation_map.yaml"), "elevation-map config")
      .Opt("tracker-config", core::AssetPath("training/tracker.yaml"),
           "tracker config (episode length and action smoothing the policy was trained with)")
      .Opt("act-policy", "", "ACT policy checkpoint for --dig act (runs/act/act_policy.ckpt)")
      .Opt("window-scans", "3", "LiDAR scans per elevation map")
      .Opt("relief-rms", "0.02",
           "RMS of the reset pile's hand-levelled relief [m] (as `record terrain`; a raked pile "
           "is not flat, and the selectors need its slopes)")
      .Opt("relief-cells", "4", "box-blur radius of the relief [2.5-cm soil cells]")
      .Opt("approach-tolerance", "0.05",
           "RL approach endpoint tolerance [m] (0: the planner's 0.25 m). The tracker is trained "
           "on 2-cm moves too; placing the bucket at the pre-dig pose, where ACT's demonstrations "
           "start, took ACT from 4.59 to 6.04 kg per cycle")
      .Opt("transport-tolerance", "0.1",
           "RL transport endpoint tolerance [m] (0: the planner's 0.25 m, a circle larger than "
           "the truck bed: measured, 2.7 of 5.6-7.0 kg land in the truck)")
      .Opt("tracking-timeout", "0",
           "time limit of an RL approach or transport [s]; 0: the trained episode (20 s). A "
           "stage that ends there within the plan's 0.25 m goes on. The P01-P10 catalogs allow "
           "60 s; measured with 60 here, seed 1's first approach stalled 5.6 cm short of the "
           "5-cm tolerance for the whole 60 s");
}

SimSiteOptions SimSiteOptionsFrom(const Args& args) {
  SimSiteOptions o;
  o.machine = args.Get("machine");
  o.soil = args.Get("soil");
  o.selector_config = args.Get("selector-config");
  o.map_config = args.Get("map-config");
  o.tracker_config = args.Get("tracker-config");
  o.policy = args.Get("policy");
  o.act_policy = args.Get("act-policy");
  o.window_scans = std::max(1, int(args.GetInt("window-scans")));
  o.relief_rms_m = args.GetDouble("relief-rms");
  o.relief_cells = int(args.GetInt("relief-cells"));
  o.approach_tolerance_m = args.GetDouble("approach-tolerance");
  o.transport_tolerance_m = args.GetDouble("transport-tolerance");
  o.tracking_timeout_s = args.GetDouble("tracking-timeout");
  if (!(o.tracking_timeout_s >= 0))
    throw std::invalid_argument("--tracking-timeout: expected a time >= 0 [s]");
  return o;
}

DigChoice ParseDigChoice(const std::string& name, const std::string& flag) {
  if (name == "reference") return {mission::DigMethod::kReferenceDig, false};
  if (name == "fixed") return {mission::DigMethod::kFixedDig, false};
  if (name == "act") return {mission::DigMethod::kReferenceDig, true};
  throw std::invalid_argument(flag + ": expected reference, fixed or act, got '" + name + "'");
}

std::unique_ptr<perception::TargetSelector> MakeSelector(const std::string& name,
                                                         const perception::SelectorConfig& c) {
  if (name == "temporal") return std::make_unique<perception::TemporalTargetSelector>(c);
  if (name == "spatial") return std::make_unique<perception::SpatialOnlySelector>(c.candidates);
  if (name == "highest") return std::make_unique<perception::HighestSelector>();
  throw std::invalid_argument("--selector: expected temporal, spatial or highest, got '" + name +
                              "'");
}

SimSite::SimSite(const SimSiteOptions& o)
    : opt_(o),
      machine_(hydraulics::LoadMachineParams(o.machine)),
      soil_params_([&] {
        soil::SoilParams p = soil::LoadSoilParams(o.soil);
        p.reset.roughness_rms = o.relief_rms_m;
        p.reset.roughness_smoothing_cells = o.relief_cells;
        soil::ValidateSoilParams(p, "--relief-rms/--relief-cells");
        return p;
      }()),
      linkage_(machine_.linkage),
      planner_(planning::DefaultPlannerConfig()),
      ik_(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage_, planner_.ik),
          planner_.ik),
      selector_config_(perception::LoadSelectorConfig(o.selector_config)),
      map_config_(perception::LoadElevationMapConfig(o.map_config)),
      sim_(sim::SimWorld::Default(), machine_, soil_params_),
      machine_hook_(&sim_.machine()) {
  // The dump pose over the truck; its tooth tip is the unloading location of the tracker's
  // transport (this site's truck, not the paper's unloading location).
  // A selected target beyond reach is approached at the nearest reachable point, however far
  // (the paper's runs: "executed and raw targets can differ"); the planner's 0.3-m limit is for
  // single plans, where a far target is more likely a mistake.
  planner_.pre_dig.max_clip_distance_m = 3.0;
  dump_pivot_ = DumpPivotOverTruck(soil_params_);
  mission::CarryConfig carry;
  carry.dump_pivot_xyz = dump_pivot_;
  const mission::PlannedPath path = mission::PlanCarry(carry, ik_, linkage_, {0.9, 1.6, 3.0, 0.0});
  if (!path.ok) throw std::runtime_error("dump pose over the truck: " + path.error);
  dump_q_ = path.poses.back().q;
  const Eigen::Vector3d tip = path.poses.back().tip;
  planner_.waypoints.unload_xyz_m = {tip.x(), tip.y(), tip.z()};
  builder_ = std::make_unique<perception::ElevationMapBuilder>(map_config_);
  if (!o.act_policy.empty()) {
#ifdef AUTODIG_HAS_ACT
    auto policy = std::make_shared<act::ActPolicy>(act::ActPolicy::Load(o.act_policy));
    act_skill_ = std::make_unique<SimActSkill>(policy.get(), &sim_);
    act_policy_ = policy;
#else
    throw std::invalid_argument("--act-policy: this build has no ACT (configure with libtorch)");
#endif
  }
  if (!o.policy.empty()) {
    mlp_ = LoadTrackerPolicy(o.policy);
    const TrackerTrainConfig tc = LoadTrackerTrainConfig(o.tracker_config);
    runner_ = std::make_unique<policy::TrackerRunner>(
        *mlp_,
        mission::TrackerRunnerConfigFor(machine_, tc.env.action_smoothing, tc.env.episode_time_s,
                                        sim_.machine().control_period_s(), o.tracking_timeout_s));
  }
}

void SimSite::Reset(const std::string& reset, std::uint64_t seed) {
  if (reset == "level")
    sim_.ResetLevel(seed);
  else if (reset == "depression")
    sim_.ResetCentralDepression(seed);
  else
    throw std::invalid_argument("--reset: expected level or depression, got '" + reset + "'");
  sim_.machine().ResetJoints(dump_q_);
  sim_.soil().HeightImage(&before_);
  sim::LidarConfig lc;
  lc.seed = (long long)(seed * 7919 + 17);
  lidar_ = std::make_unique<sim::Lidar>(sim_.model(), sim_.machine().index().site_lidar, lc);
  recent_.clear();
  scan_index_ = 0;
}

bool SimSite::Observe(perception::ElevationMap* map, double* stamp) {
  // The machine keeps its control period while the LiDAR turns (nobody commands it now).
  const int cycles =
      std::max(1, int(std::lround(lidar_->period_s() / sim_.machine().control_period_s())));
  for (int k = 0; k < cycles; ++k) machine_hook_.Cycle();
  core::MachineState s;
  sim_.machine().Read(&s);
  sim::LidarScan scan;
  lidar_->Scan(sim_.data(), scan_index_++, &scan);
  recent_.push_back(perception::FilterMachinePoints(scan.points, core::Kinematics::Default(),
                                                    planning::JointsOf(s)));
  if (int(recent_.size()) > opt_.window_scans) recent_.pop_front();
  perception::PointCloud cloud;
  for (const auto& c : recent_) cloud.insert(cloud.end(), c.begin(), c.end());
  *stamp = s.stamp_s;
  *map = builder_->Build(cloud, s.stamp_s);
  return true;
}

mission::MissionReport SimSite::Run(mission::SchedulerConfig sc,
                                    perception::TargetSelector* selector, bool print_stages,
                                    bool use_act) {
  if (use_act && !act_skill_)
    throw std::invalid_argument("the act dig skill needs --act-policy CKPT");
  if (!lidar_) throw std::logic_error("SimSite::Run before Reset");
  sc.cycle.carry.dump_pivot_xyz = dump_pivot_;
  sc.approach_tolerance_m = opt_.approach_tolerance_m;
  sc.transport_tolerance_m = opt_.transport_tolerance_m;
  mission::MotionInterface motion(&machine_hook_, machine_, sc.cycle.motion);
  mission::Scheduler scheduler(&motion, machine_, ik_, planner_, selector, runner_.get(), sc);
  if (use_act) scheduler.set_dig_skill(act_skill_.get());
  mission::MissionIo io;
  io.observe = [this](perception::ElevationMap* m, double* t) { return Observe(m, t); };
  io.weigh = [this] { return sim_.soil().ScaleReading(); };
  io.bucket_fill = [this] { return sim_.soil().FillMass(); };
  io.empty_and_tare = [this] {
    sim_.soil().EmptyTruck();
    sim_.soil().Tare();
  };
  const double wall0 = NowSeconds();
  if (print_stages)
    io.on_stage = [&](int scoop, const std::string& stage) {
      core::MachineState s;
      sim_.machine().Read(&s);
      std::printf("  scoop %d  %-9s  t = %6.1f s  (%.1f s wall)\n", scoop, stage.c_str(), s.stamp_s,
                  NowSeconds() - wall0);
      std::fflush(stdout);
    };
  return scheduler.Run(io);
}

void PrintMissionReport(const mission::MissionReport& rep, int scoops) {
  std::printf(
      "scoop  target (x, y, z) [m]        select  approach    dig  transport   dump   total  "
      "payload  dug  lost in transport\n");
  std::vector<double> lost;
  for (const auto& r : rep.scoops) {
    std::printf(
        "%5d  (%5.2f, %5.2f, %5.2f)  %6.1f s %7.1f s %5.1f s %8.1f s %5.1f s %6.1f s %6.2f kg "
        "%5.2f %6.2f kg%s\n",
        r.index, r.target.x(), r.target.y(), r.target.z(), r.selection_s, r.approach_s, r.dig_s,
        r.transport_s, r.dump_s, r.duration_s, r.payload_kg, r.fill_after_dig_kg,
        r.TransportLossKg(),
        !r.ok                   ? "  FAILED"
        : r.approach_timed_out  ? "  (approach timed out, within the plan's tolerance)"
        : r.transport_timed_out ? "  (transport timed out, within the plan's tolerance)"
                                : "");
    if (r.ok && std::isfinite(r.TransportLossKg())) lost.push_back(r.TransportLossKg());
    if (!r.ok) std::printf("       %s\n", r.error.c_str());
  }
  const int done =
      int(std::count_if(rep.scoops.begin(), rep.scoops.end(), [](const auto& r) { return r.ok; }));
  std::printf("run: %d/%d scoops, %.2f kg in %.1f s (%.2f kg per completed scoop)\n", done, scoops,
              rep.total_kg, rep.duration_s, done ? rep.total_kg / done : 0.0);
  if (!lost.empty())
    std::printf("lost in transport (left the bucket, missed the truck): %.2f kg per scoop\n",
                std::accumulate(lost.begin(), lost.end(), 0.0) / double(lost.size()));
  if (!rep.ok) std::printf("stopped: %s\n", rep.error.c_str());
  // Handoff times (terminal-zero ack to first-nonzero ack), by the modes they switch between.
  std::vector<double> t[2][2];  // [from velocity?][to velocity?]
  for (const auto& r : rep.scoops)
    for (const auto& h : r.handoffs)
      if (h.complete() && !h.from.empty() && !h.to.empty())
        t[h.from_mode == core::CommandMode::kVelocity][h.to_mode == core::CommandMode::kVelocity]
            .push_back(h.handoff_s());
  auto median = [](std::vector<double> v) {
    if (v.empty()) return std::nan("");
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  };
  const char* name[2] = {"manual", "velocity"};
  std::printf("handoffs (terminal-zero ack to first-nonzero ack, machine clock):");
  for (int f = 0; f < 2; ++f)
    for (int k = 0; k < 2; ++k)
      if (!t[f][k].empty())
        std::printf("  %s->%s %zu, median %.0f ms;", name[f], name[k], t[f][k].size(),
                    1e3 * median(t[f][k]));
  std::printf("\n");
}

}  // namespace autodig::apps
