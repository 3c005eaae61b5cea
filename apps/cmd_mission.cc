// autodig mission run: the continuous excavation cycle of the paper in simulation. The mission
// scheduler (mission::Scheduler) drives the simulated machine digging the soil pile through the
// shared MotionInterface; the terrain comes from the simulated LiDAR (scans -> body filter ->
// elevation maps), the payload from the truck's scale. Prints each stage, then a per-scoop
// table and the run totals (the paper's five-scoop runs: payload, duration).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>

#include "autodig/core/files.h"
#include "autodig/mission/scheduler.h"
#include "autodig/perception/machine_bodies.h"
#include "autodig/planning/config.h"
#include "autodig/sim/lidar.h"
#include "autodig/sim/soil_world.h"
#include "autodig/soil/heightmap_image.h"
#include "cli.h"
#include "json.h"
#include "site.h"
#include "tracker_setup.h"

namespace autodig::apps {
namespace {

std::unique_ptr<perception::TargetSelector> MakeSelector(const std::string& name,
                                                         const perception::SelectorConfig& c) {
  if (name == "temporal") return std::make_unique<perception::TemporalTargetSelector>(c);
  if (name == "spatial") return std::make_unique<perception::SpatialOnlySelector>(c.candidates);
  if (name == "highest") return std::make_unique<perception::HighestSelector>();
  throw std::invalid_argument("--selector: expected temporal, spatial or highest, got '" + name +
                              "'");
}

int MissionRun(const std::vector<std::string>& argv) {
  Args args("mission run",
            "The repeated excavation cycle in simulation: observe (LiDAR elevation maps), select\n"
            "a target, plan, approach, dig, transport, Fixed Dump, weigh; for --scoops scoops on\n"
            "one reset pile without leveling. Approach and transport are the RL Tracker with\n"
            "--policy, else the scripted joint-space motions.");
  args.Opt("scoops", "5", "scoops in the run")
      .Opt("policy", "", "RL Tracker policy (e.g. runs/main/policy.bin); empty: scripted motion")
      .Opt("dig", "reference", "dig skill: reference (scripted operator dig) | fixed (Fixed Dig)")
      .Opt("selector", "temporal", "target selector: temporal | spatial | highest")
      .Opt("reset", "level", "pile reset: level | depression (the central depression)")
      .Opt("seed", "1", "roughness seed of the reset pile and the LiDAR noise")
      .Opt("machine", core::AssetPath("machines/training.yaml"), "machine parameters")
      .Opt("soil", core::AssetPath("soil/default.yaml"), "soil parameters")
      .Opt("selector-config", core::AssetPath("perception/selector.yaml"), "selector config")
      .Opt("map-config", core::AssetPath("perception/elevation_map.yaml"), "elevation-map config")
      .Opt("tracker-config", core::AssetPath("training/tracker.yaml"),
           "tracker config (episode length and action smoothing the policy was trained with)")
      .Opt("window-scans", "3", "LiDAR scans per elevation map")
      .Opt("approach-tolerance", "0", "RL approach endpoint tolerance [m] (0: the planner's)")
      .Opt("transport-tolerance", "0.1",
           "RL transport endpoint tolerance [m] (0: the planner's 0.25 m, a circle larger than "
           "the truck bed: measured, 2.7 of 5.6-7.0 kg land in the truck)")
      .Opt("json", "", "write the run report as JSON")
      .Opt("png", "", "write the pile's height before | after the run as this PNG");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();

  const hydraulics::MachineParams machine = hydraulics::LoadMachineParams(args.Get("machine"));
  const soil::SoilParams soil_params = soil::LoadSoilParams(args.Get("soil"));
  const hydraulics::Linkage linkage(machine.linkage);
  planning::PlannerConfig planner = planning::DefaultPlannerConfig();
  const planning::IkSolver ik(core::Kinematics::Default(),
                              planning::BoundsFromLinkage(linkage, planner.ik), planner.ik);
  const std::uint64_t seed = std::uint64_t(args.GetInt("seed"));

  mission::SchedulerConfig sc;
  sc.scoops = int(args.GetInt("scoops"));
  if (sc.scoops < 1) throw std::invalid_argument("--scoops: expected at least 1");
  const std::string dig = args.Get("dig");
  if (dig != "reference" && dig != "fixed")
    throw std::invalid_argument("--dig: expected reference or fixed, got '" + dig + "'");
  sc.dig = dig == "fixed" ? mission::DigMethod::kFixedDig : mission::DigMethod::kReferenceDig;
  sc.cycle.carry.dump_pivot_xyz = DumpPivotOverTruck(soil_params);
  sc.approach_tolerance_m = args.GetDouble("approach-tolerance");
  sc.transport_tolerance_m = args.GetDouble("transport-tolerance");

  sim::SoilSim sim(sim::SimWorld::Default(), machine, soil_params);
  if (args.Get("reset") == "level")
    sim.ResetLevel(seed);
  else if (args.Get("reset") == "depression")
    sim.ResetCentralDepression(seed);
  else
    throw std::invalid_argument("--reset: expected level or depression, got '" + args.Get("reset") +
                                "'");
  std::vector<float> before, after;
  sim.soil().HeightImage(&before);

  // Start where an unloading ends: the dump pose over the truck. Its tooth tip is the
  // unloading location of the tracker's transport (the truck of this site, not the paper's).
  {
    const mission::PlannedPath carry =
        mission::PlanCarry(sc.cycle.carry, ik, linkage, {0.9, 1.6, 3.0, 0.0});
    if (!carry.ok) throw std::runtime_error("dump pose: " + carry.error);
    sim.machine().ResetJoints(carry.poses.back().q);
    const Eigen::Vector3d tip = carry.poses.back().tip;
    planner.waypoints.unload_xyz_m = {tip.x(), tip.y(), tip.z()};
  }

  // The RL Tracker, if given.
  std::optional<policy::Mlp> mlp;
  std::unique_ptr<policy::TrackerRunner> runner;
  if (!args.Get("policy").empty()) {
    mlp = LoadTrackerPolicy(args.Get("policy"));
    const TrackerTrainConfig tc = LoadTrackerTrainConfig(args.Get("tracker-config"));
    runner = std::make_unique<policy::TrackerRunner>(
        *mlp,
        mission::TrackerRunnerConfigFor(machine, tc.env.action_smoothing, tc.env.episode_time_s,
                                        sim.machine().control_period_s()));
  }

  // Terrain observation: LiDAR scans of the live pile, the machine's own points filtered out,
  // the last window-scans scans per map.
  sim::LidarConfig lc;
  lc.seed = (long long)(seed * 7919 + 17);
  sim::Lidar lidar(sim.model(), sim.machine().index().site_lidar, lc);
  const perception::ElevationMapConfig mc =
      perception::LoadElevationMapConfig(args.Get("map-config"));
  const perception::ElevationMapBuilder builder(mc);
  const int window = std::max(1, int(args.GetInt("window-scans")));
  const int cycles_per_scan =
      std::max(1, int(std::lround(lidar.period_s() / sim.machine().control_period_s())));
  std::deque<perception::PointCloud> recent;
  std::uint64_t scan_index = 0;
  auto observe = [&](perception::ElevationMap* map, double* stamp) {
    for (int k = 0; k < cycles_per_scan; ++k) sim.machine().Cycle();
    core::MachineState s;
    sim.machine().Read(&s);
    sim::LidarScan scan;
    lidar.Scan(sim.data(), scan_index++, &scan);
    const core::JointArray q{s.joint_rad[0], s.joint_rad[1], s.joint_rad[2], s.swing_rad};
    recent.push_back(perception::FilterMachinePoints(scan.points, core::Kinematics::Default(), q));
    if (int(recent.size()) > window) recent.pop_front();
    perception::PointCloud cloud;
    for (const auto& c : recent) cloud.insert(cloud.end(), c.begin(), c.end());
    *stamp = s.stamp_s;
    *map = builder.Build(cloud, s.stamp_s);
    return true;
  };

  const perception::SelectorConfig selc =
      perception::LoadSelectorConfig(args.Get("selector-config"));
  std::unique_ptr<perception::TargetSelector> selector = MakeSelector(args.Get("selector"), selc);
  mission::MotionInterface motion(&sim.machine(), machine, sc.cycle.motion);
  mission::Scheduler scheduler(&motion, machine, ik, planner, selector.get(), runner.get(), sc);

  mission::MissionIo io;
  io.observe = observe;
  io.weigh = [&] { return sim.soil().ScaleReading(); };
  io.bucket_fill = [&] { return sim.soil().FillMass(); };
  io.empty_and_tare = [&] {
    sim.soil().EmptyTruck();
    sim.soil().Tare();
  };
  const double wall0 = NowSeconds();
  io.on_stage = [&](int scoop, const std::string& stage) {
    core::MachineState s;
    sim.machine().Read(&s);
    std::printf("  scoop %d  %-9s  t = %6.1f s  (%.1f s wall)\n", scoop, stage.c_str(), s.stamp_s,
                NowSeconds() - wall0);
    std::fflush(stdout);
  };
  std::printf("mission: %d scoops, dig %s, selector %s, motion %s, pile %s (seed %llu)\n",
              sc.scoops, dig.c_str(), std::string(selector->name()).c_str(),
              runner ? "RL Tracker" : "scripted", args.Get("reset").c_str(),
              (unsigned long long)seed);
  const mission::MissionReport rep = scheduler.Run(io);
  sim.soil().HeightImage(&after);

  std::printf(
      "\nscoop  target (x, y, z) [m]        select  approach   dig  transport  dump  total   "
      "payload\n");
  for (const auto& r : rep.scoops) {
    std::printf(
        "%5d  (%5.2f, %5.2f, %5.2f)  %6.1f s %6.1f s %5.1f s %6.1f s %5.1f s %6.1f s %6.2f kg%s\n",
        r.index, r.target.x(), r.target.y(), r.target.z(), r.selection_s, r.approach_s, r.dig_s,
        r.transport_s, r.dump_s, r.duration_s, r.payload_kg, r.ok ? "" : "  FAILED");
    if (!r.ok) std::printf("       %s\n", r.error.c_str());
  }
  const int done =
      int(std::count_if(rep.scoops.begin(), rep.scoops.end(), [](const auto& r) { return r.ok; }));
  std::printf(
      "run: %d/%d scoops, %.2f kg in %.1f s (%.2f kg per completed scoop); mass balance "
      "error %.2e; %.1f s wall\n",
      done, sc.scoops, rep.total_kg, rep.duration_s, done ? rep.total_kg / done : 0.0,
      sim.soil().MassBalanceError(), NowSeconds() - wall0);
  if (!rep.ok) std::printf("stopped: %s\n", rep.error.c_str());

  if (args.Has("png")) {
    const auto& t = sim.soil().terrain();
    const double z0 = t.floor_z() + soil_params.reset.level_height;
    soil::WriteHeightPng(args.Get("png"), {before, after}, t.nx(), t.ny(), z0 - 0.15, z0 + 0.08);
    std::printf("wrote %s (before | after)\n", args.Get("png").c_str());
  }
  if (args.Has("json")) {
    Json j;
    j.Begin()
        .Bool("ok", rep.ok)
        .Str("error", rep.error)
        .Int("scoops_completed", done)
        .Num("total_kg", rep.total_kg)
        .Num("duration_s", rep.duration_s)
        .Num("mass_balance_error", sim.soil().MassBalanceError())
        .Str("dig", dig)
        .Str("selector", std::string(selector->name()))
        .Bool("rl_tracker", bool(runner));
    j.BeginArray("scoop");
    for (const auto& r : rep.scoops) {
      j.BeginObject()
          .Int("index", r.index)
          .Bool("ok", r.ok)
          .Str("error", r.error)
          .Vec("target", {r.target.x(), r.target.y(), r.target.z()})
          .Vec("pre_dig", {r.pre_dig.x(), r.pre_dig.y(), r.pre_dig.z()})
          .Int("maps", r.maps)
          .Num("selection_s", r.selection_s)
          .Num("approach_s", r.approach_s)
          .Num("dig_s", r.dig_s)
          .Num("transport_s", r.transport_s)
          .Num("dump_s", r.dump_s)
          .Num("duration_s", r.duration_s)
          .Num("approach_final_m", r.approach_final_m)
          .Num("transport_final_m", r.transport_final_m)
          .Num("payload_kg", r.payload_kg)
          .Num("fill_after_dig_kg", r.fill_after_dig_kg)
          .Num("fill_before_dump_kg", r.fill_before_dump_kg)
          .Vec("dig_xy", {r.dig_xy.x(), r.dig_xy.y()})
          .Num("dig_surface_z", r.dig_surface_z);
      j.BeginArray("handoffs");
      for (const auto& h : r.handoffs)
        j.BeginObject()
            .Str("from", h.from)
            .Str("to", h.to)
            .Bool("ok", h.ok)
            .Num("handoff_s", h.handoff_s())
            .End();
      j.EndArray().End();
    }
    j.EndArray().End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return rep.ok ? 0 : 1;
}

Register reg_mission("mission run",
                     "the continuous excavation cycle in simulation (select, approach, dig, "
                     "transport, dump, weigh)",
                     MissionRun);

}  // namespace
}  // namespace autodig::apps
