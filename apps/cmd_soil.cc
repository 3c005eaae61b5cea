// autodig soil demo | bench soil: the soil pile coupled to the simulated machine.
//  - soil demo: on a freshly reset level pile, the scripted reference dig and the paper's Fixed
//    Dig (each on its own reset pile, same pre-dig pose, same carry and Fixed Dump), weighed on
//    the truck's scale; mass balance; before/after height PNGs.
//  - bench soil: cost of the soil update per physics step while digging, beside mj_step's cost
//    on the same model and states, in the same run.
#include <mujoco/mujoco.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "autodig/core/files.h"
#include "autodig/hydraulics/machine_params.h"
#include "autodig/mission/dig_cycle.h"
#include "autodig/planning/config.h"
#include "autodig/planning/dls.h"
#include "autodig/sim/soil_world.h"
#include "autodig/soil/heightmap_image.h"
#include "cli.h"
#include "json.h"
#include "sim_site.h"
#include "site.h"

namespace autodig::apps {
namespace {

soil::SoilParams LoadSoil(const Args& args) {
  soil::SoilParams p = soil::LoadSoilParams(args.Get("soil"));
  if (args.Has("level-height")) {
    p.reset.level_height = args.GetDouble("level-height");
    soil::ValidateSoilParams(p, "--level-height");
  }
  return p;
}

struct Setup {
  hydraulics::MachineParams machine;
  soil::SoilParams soil;
  hydraulics::Linkage linkage;
  planning::PlannerConfig planner;
  planning::IkSolver ik;
  mission::DigCycleConfig cycle;
  Eigen::Vector2d target;

  Setup(const Args& args)
      : machine(hydraulics::LoadMachineParams(args.Get("machine"))),
        soil(LoadSoil(args)),
        linkage(machine.linkage),
        planner(planning::DefaultPlannerConfig()),
        ik(core::Kinematics::Default(), planning::BoundsFromLinkage(linkage, planner.ik),
           planner.ik) {
    const auto t = args.GetAll("target");
    target = {std::stod(t[0]), std::stod(t[1])};
    cycle.carry.dump_pivot_xyz =
        DumpPivotOverTruck(soil, args.GetDouble("dump-offset"), args.GetDouble("dump-height"));
  }
};

// Forwards to the simulated machine and records one row per control period (what the bucket
// did in the soil), for `soil demo --trace`.
class TracingMachine : public CycleHookMachine {
 public:
  TracingMachine(sim::SoilSim* sim, const hydraulics::Linkage& linkage, std::string* csv,
                 const std::string& method)
      : CycleHookMachine(&sim->machine()),
        sim_(sim),
        linkage_(linkage),
        csv_(csv),
        method_(method) {}
  void set_phase(const std::string& p) {
    phase_ = p;
    if (p == "dig") {
      core::MachineState s;
      sim_->machine().Read(&s);
      dig_start_s_ = s.stamp_s;
    }
  }
  // Tooth tip after each control period of the dig phase (machine clock, tip), and the clock
  // when the dig began.
  const std::vector<std::pair<double, Eigen::Vector3d>>& dig_tips() const { return dig_tips_; }
  double dig_start_s() const { return dig_start_s_; }
  bool Write(const core::Command& c) override {
    last_ = c;
    return CycleHookMachine::Write(c);
  }
  void Cycle() override {
    CycleHookMachine::Cycle();
    core::MachineState s;
    sim_->machine().Read(&s);
    if (phase_ == "dig") dig_tips_.push_back({s.stamp_s, s.tip_pos_m});
    if (!csv_) return;
    const soil::SoilStepResult& r = sim_->last_step();
    const core::AxisArray lf = sim_->machine().truth().load_fraction;
    const double f = std::sqrt(r.cut_force[0] * r.cut_force[0] + r.cut_force[1] * r.cut_force[1] +
                               r.cut_force[2] * r.cut_force[2]);
    char row[512];
    std::snprintf(row, sizeof row,
                  "%s,%s,%.3f,%.4f,%.4f,%.4f,%.2f,%.4f,%.4f,%.4f,%.3f,%.3f,%.4f,%.1f,%.3f,%.3f,"
                  "%.3f,%.3f,%.3f,%.3f\n",
                  method_.c_str(), phase_.c_str(), s.stamp_s, s.tip_pos_m.x(), s.tip_pos_m.y(),
                  s.tip_pos_m.z(), s.bucket_pitch_rad * 180.0 / M_PI,
                  linkage_.Normalize(core::kBoom, s.cyl_pos_m[0]),
                  linkage_.Normalize(core::kStick, s.cyl_pos_m[1]),
                  linkage_.Normalize(core::kBucket, s.cyl_pos_m[2]), r.fill_mass, r.capacity_mass,
                  r.cut_depth, f, last_.value[0], last_.value[1], last_.value[2], lf[0], lf[1],
                  lf[2]);
    *csv_ += row;
  }

  static constexpr const char* kHeader =
      "method,phase,t_s,tip_x,tip_y,tip_z,pitch_deg,boom_n,stick_n,bucket_n,fill_kg,"
      "capacity_kg,cut_depth_m,cut_force_n,cmd_boom,cmd_stick,cmd_bucket,load_boom,load_stick,load_"
      "bucket\n";

 private:
  sim::SoilSim* sim_;
  hydraulics::Linkage linkage_;
  std::string* csv_;
  std::string method_, phase_;
  core::Command last_{};
  std::vector<std::pair<double, Eigen::Vector3d>> dig_tips_;
  double dig_start_s_ = 0;
};

struct DigOutcome {
  mission::DigCycleResult cycle;
  double fill_after_dig = 0, fill_before_dump = 0, fill_after_dump = 0;
  double truck = 0, scale = 0, mass_balance_error = 0, surface_drop = 0;
  // Deepest the teeth went below the pile's surface before the dig (at the tip's cell) [m], and
  // for Fixed Dig the teeth's height above that surface when the entry stage ended [m] (what
  // the absolute set-points make of this pile; NaN for the reference dig).
  double max_tooth_depth = 0, entry_tip_above_surface = std::nan("");
  std::vector<float> before, after;
  double wall_s = 0;
};

DigOutcome RunOne(Setup& s, sim::SoilSim& sim, mission::DigMethod method, std::uint64_t seed,
                  std::string* trace = nullptr, bool reset = true,
                  const Eigen::Vector2d* target_override = nullptr) {
  DigOutcome o;
  const Eigen::Vector2d target = target_override ? *target_override : s.target;
  TracingMachine machine(&sim, s.linkage, trace, mission::DigMethodName(method));
  if (reset) sim.ResetLevel(seed);
  sim.soil().EmptyTruck();
  sim.soil().Tare();
  sim.soil().HeightImage(&o.before);
  const double z_surface = sim.soil().HeightAt(target.x(), target.y());
  const mission::PreDigPose pre =
      mission::PlanPreDigPose({target.x(), target.y(), z_surface}, s.ik);
  if (!pre.ok) throw std::runtime_error("pre-dig pose rejected: " + pre.reason);
  sim.machine().ResetJoints(pre.q);
  const double t0 = NowSeconds();
  o.cycle = mission::RunDigCycle(&machine, method, s.cycle, s.machine, s.ik, target, z_surface,
                                 [&](const std::string& phase, bool begin) {
                                   machine.set_phase(begin ? phase : "");
                                   const double fill = sim.soil().FillMass();
                                   if (phase == "dig" && !begin) o.fill_after_dig = fill;
                                   if (phase == "dump")
                                     (begin ? o.fill_before_dump : o.fill_after_dump) = fill;
                                 });
  o.wall_s = NowSeconds() - t0;
  sim.soil().HeightImage(&o.after);
  o.truck = sim.soil().TruckMass();
  o.scale = sim.soil().ScaleReading();
  o.mass_balance_error = sim.soil().MassBalanceError();
  double drop = 0;
  for (std::size_t i = 0; i < o.before.size(); ++i)
    drop = std::max(drop, double(o.before[i] - o.after[i]));
  o.surface_drop = drop;
  const soil::TerrainGrid& grid = sim.soil().terrain();
  auto surface_before = [&](const Eigen::Vector3d& tip) {
    int ix, iy;
    if (!grid.CellOf(tip.x(), tip.y(), &ix, &iy)) return std::nan("");
    return double(o.before[std::size_t(grid.Index(ix, iy))]);
  };
  for (const auto& [t, tip] : machine.dig_tips()) {
    const double d = surface_before(tip) - tip.z();
    if (std::isfinite(d)) o.max_tooth_depth = std::max(o.max_tooth_depth, d);
  }
  if (method == mission::DigMethod::kFixedDig && !o.cycle.dig_stages.empty() &&
      !machine.dig_tips().empty()) {
    const double t_end = machine.dig_start_s() + o.cycle.dig_stages.front().duration_s;
    const auto& tips = machine.dig_tips();
    std::size_t best = 0;
    for (std::size_t i = 0; i < tips.size(); ++i)
      if (std::abs(tips[i].first - t_end) < std::abs(tips[best].first - t_end)) best = i;
    o.entry_tip_above_surface = tips[best].second.z() - surface_before(tips[best].second);
  }
  return o;
}

void AddArgs(Args* args) {
  args->Opt("machine", core::AssetPath("machines/training.yaml"), "machine parameters")
      .Opt("soil", core::AssetPath("soil/default.yaml"), "soil parameters")
      .Opt("target", "1.1 0.25", "catalog dig target X Y [m]", 2)
      .Opt("dump-offset", "0.05", "bucket pivot beyond the truck centre, radially [m]")
      .Opt("dump-height", "0.17", "bucket pivot above the truck rim [m]")
      .Opt("seed", "1", "roughness seed of the reset pile")
      .Opt("level-height", "",
           "reset pile height above the pool floor [m] (empty: the soil file's)");
}

// The payload study's five catalog dig targets (MACHINE-FACTS.md, "Study settings"), in order.
constexpr double kCatalogX = 1.1;
constexpr double kCatalogY[5] = {0.55, 0.25, -0.05, -0.35, -0.60};

// The paper's digging-payload block: one reset pile, no leveling between scoops, the five
// catalog targets in order, each scoop weighed (truck emptied and re-tared before each), per
// method. The pre-dig pose of each target is planned from the current surface.
int Block(Setup& s, sim::SoilSim& sim, std::uint64_t seed, const Args& args) {
  const mission::DigMethod methods[2] = {mission::DigMethod::kReferenceDig,
                                         mission::DigMethod::kFixedDig};
  std::vector<double> scoops[2];
  double total[2] = {0, 0}, mbe = 0;
  std::printf("five-scoop block on a reset %.2f-m pile, seed %llu (scale readings, kg)\n",
              s.soil.reset.level_height, (unsigned long long)seed);
  std::printf("%-14s", "target y [m]");
  for (double y : kCatalogY) std::printf(" %6.2f", y);
  std::printf(" | %6s %6s\n", "total", "mean");
  for (int k = 0; k < 2; ++k) {
    sim.ResetLevel(seed);
    for (double y : kCatalogY) {
      const Eigen::Vector2d t(kCatalogX, y);
      const DigOutcome o = RunOne(s, sim, methods[k], seed, nullptr, /*reset=*/false, &t);
      if (!o.cycle.ok)
        throw std::runtime_error(std::string(mission::DigMethodName(methods[k])) + " at y " +
                                 std::to_string(y) + ": " + o.cycle.error);
      scoops[k].push_back(o.scale);
      total[k] += o.scale;
      mbe = std::max(mbe, o.mass_balance_error);
    }
    std::printf("%-14s", mission::DigMethodName(methods[k]));
    for (double v : scoops[k]) std::printf(" %6.2f", v);
    std::printf(" | %6.2f %6.2f\n", total[k], total[k] / scoops[k].size());
  }
  const long warnings = sim::MujocoWarningCount();
  std::printf("mass balance error %.2e; MuJoCo warnings %ld\n", mbe, warnings);
  if (args.Has("json")) {
    Json j;
    j.Begin()
        .Vec("reference_dig_block_kg", scoops[0])
        .Vec("fixed_dig_block_kg", scoops[1])
        .Num("reference_dig_total_kg", total[0])
        .Num("fixed_dig_total_kg", total[1])
        .Num("mass_balance_error", mbe)
        .Int("seed", (long long)seed)
        .Num("level_height_m", s.soil.reset.level_height)
        .Vec("target_y", std::vector<double>(std::begin(kCatalogY), std::end(kCatalogY)))
        .Int("mujoco_warnings", warnings)
        .End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return warnings == 0 ? 0 : 1;
}

int Demo(const std::vector<std::string>& argv) {
  Args args("soil demo",
            "Resets a level pile (0.30 m, seeded roughness) and runs the scripted reference dig\n"
            "and the paper's Fixed Dig, each on a fresh reset pile from the same pre-dig pose,\n"
            "with the same carry and Fixed Dump; prints the payloads weighed on the truck's\n"
            "scale and the mass-balance error, writes before/after height PNGs. The machine\n"
            "starts each dig at the target's pre-dig pose (the approach is not simulated).");
  AddArgs(&args);
  args.Opt("json", "", "write the results as JSON")
      .Opt("png", "", "folder for the height PNGs")
      .Opt("trace", "",
           "write a CSV row per control period (tip, pitch, normalized cylinders, fill, cut "
           "depth and force, command, cylinder load fractions) of both digs")
      .Bool("block",
            "instead: the payload study's five-scoop block per method (one reset pile, the five "
            "catalog targets at X 1.1, no leveling between scoops), each scoop weighed");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  Setup s(args);
  sim::SoilSim sim(sim::SimWorld::Default(), s.machine, s.soil);
  const std::uint64_t seed = std::uint64_t(args.GetInt("seed"));
  const mission::DigMethod methods[2] = {mission::DigMethod::kReferenceDig,
                                         mission::DigMethod::kFixedDig};
  if (args.Has("block")) return Block(s, sim, seed, args);
  DigOutcome out[2];
  std::string trace = TracingMachine::kHeader;
  for (int k = 0; k < 2; ++k) {
    out[k] = RunOne(s, sim, methods[k], seed, args.Has("trace") ? &trace : nullptr);
    const DigOutcome& o = out[k];
    if (!o.cycle.ok)
      throw std::runtime_error(std::string(mission::DigMethodName(methods[k])) + ": " +
                               o.cycle.error);
    std::printf(
        "%-14s scale %6.2f kg | fill after dig %.3f kg, before dump %.3f kg, left %.3f kg | "
        "truck %.3f kg | dig %.1f s, carry %.1f s, dump %.1f s | teeth down to %.3f m below the "
        "surface, deepest cut %.3f m | mass balance error %.2e | %.2f s wall\n",
        mission::DigMethodName(methods[k]), o.scale, o.fill_after_dig, o.fill_before_dump,
        o.fill_after_dump, o.truck, o.cycle.dig_s, o.cycle.carry_s, o.cycle.dump_s,
        o.max_tooth_depth, o.surface_drop, o.mass_balance_error, o.wall_s);
    if (std::isfinite(o.entry_tip_above_surface))
      std::printf("    entry set-point leaves the teeth %.3f m %s the surface\n",
                  std::abs(o.entry_tip_above_surface),
                  o.entry_tip_above_surface >= 0 ? "above" : "below");
    for (const auto& st : o.cycle.dig_stages)
      std::printf("    stage %-6s %5.2f s%s\n", st.name.c_str(), st.duration_s,
                  st.timed_out ? " (timed out)" : "");
    for (const auto& h : o.cycle.handoffs)
      if (!h.from.empty() && !h.to.empty())
        std::printf("    handoff %s -> %s: %.3f s (terminal-zero ack to first-nonzero ack)\n",
                    h.from.c_str(), h.to.c_str(), h.handoff_s());
  }
  const double mbe = std::max(out[0].mass_balance_error, out[1].mass_balance_error);
  const long warnings = sim::MujocoWarningCount();
  std::printf(
      "reference dig %.2f kg vs Fixed Dig %.2f kg on the scale (heaped capacity %.2f kg); "
      "mass balance error %.2e; MuJoCo warnings %ld\n",
      out[0].scale, out[1].scale, sim.soil().HeapedCapacityMass(), mbe, warnings);

  if (args.Has("png")) {
    const std::string dir = args.Get("png");
    std::filesystem::create_directories(dir);
    const auto& t = sim.soil().terrain();
    const double z0 = t.floor_z() + s.soil.reset.level_height;
    for (int k = 0; k < 2; ++k) {
      const std::string path = dir + "/soil_" + mission::DigMethodName(methods[k]) + ".png";
      soil::WriteHeightPng(path, {out[k].before, out[k].after}, t.nx(), t.ny(), z0 - 0.15,
                           z0 + 0.08);
      std::printf("wrote %s (before | after)\n", path.c_str());
    }
  }
  if (args.Has("trace")) {
    core::WriteFileAtomic(args.Get("trace"), trace);
    std::printf("wrote %s\n", args.Get("trace").c_str());
  }
  if (args.Has("json")) {
    Json j;
    j.Begin()
        .Num("reference_dig_kg", out[0].scale)
        .Num("fixed_dig_kg", out[1].scale)
        .Num("mass_balance_error", mbe)
        .Num("heaped_capacity_kg", sim.soil().HeapedCapacityMass())
        .Int("seed", (long long)seed)
        .Num("level_height_m", s.soil.reset.level_height)
        .Vec("target_xy", {s.target.x(), s.target.y()})
        .Vec("truck_center_xy", {s.soil.truck.center_x, s.soil.truck.center_y})
        .Str("soil", args.Get("soil"))
        .Int("mujoco_warnings", warnings);
    for (int k = 0; k < 2; ++k) {
      const DigOutcome& o = out[k];
      j.BeginObject(mission::DigMethodName(methods[k]))
          .Num("scale_kg", o.scale)
          .Num("truck_kg", o.truck)
          .Num("fill_after_dig_kg", o.fill_after_dig)
          .Num("fill_before_dump_kg", o.fill_before_dump)
          .Num("fill_after_dump_kg", o.fill_after_dump)
          .Num("dig_s", o.cycle.dig_s)
          .Num("carry_s", o.cycle.carry_s)
          .Num("dump_s", o.cycle.dump_s)
          .Num("deepest_cut_m", o.surface_drop)
          .Num("max_tooth_depth_m", o.max_tooth_depth)
          .Num("entry_tip_above_surface_m", o.entry_tip_above_surface)
          .Num("mass_balance_error", o.mass_balance_error)
          .Int("follower_timeouts", o.cycle.follower_timeouts);
      j.BeginArray("stages");
      for (const auto& st : o.cycle.dig_stages)
        j.BeginObject()
            .Str("name", st.name)
            .Num("duration_s", st.duration_s)
            .Bool("timed_out", st.timed_out)
            .End();
      j.EndArray();
      j.BeginArray("handoffs");
      for (const auto& h : o.cycle.handoffs)
        j.BeginObject()
            .Str("from", h.from)
            .Str("to", h.to)
            .Bool("ok", h.ok)
            .Num("handoff_s", h.handoff_s())
            .End();
      j.EndArray().End();
    }
    j.End();
    core::WriteFileAtomic(args.Get("json"), j.str());
    std::printf("wrote %s\n", args.Get("json").c_str());
  }
  return warnings == 0 ? 0 : 1;
}

int BenchSoil(const std::vector<std::string>& argv) {
  Args args("bench soil",
            "Soil update per physics step while digging (soil::SoilModel::Step + the wrench + the\n"
            "heightfield mirror) in microseconds, beside mj_step on the same model and states\n"
            "(a copy of each control period's mjData stepped without the hook), and their ratio.\n"
            "Both digs of `soil demo`, dig phase only, repeated.");
  AddArgs(&args);
  args.Opt("repeats", "3", "dig pairs to run");
  if (!args.Parse(argv)) return 0;
  sim::InstallMujocoHandlers();
  Setup s(args);
  sim::SoilSim sim(sim::SimWorld::Default(), s.machine, s.soil);
  const mjModel* m = sim.model();
  sim::DataPtr scratch(mj_makeData(m));
  std::vector<float> soil_us;
  soil_us.reserve(1 << 20);
  std::vector<double> step_us;
  step_us.reserve(1 << 18);
  const int repeats = int(args.GetInt("repeats"));
  const int sub = sim.machine().physics_steps_per_cycle();
  long contact_steps = 0;
  double contact_us = 0;
  for (int r = 0; r < repeats; ++r) {
    for (auto method : {mission::DigMethod::kReferenceDig, mission::DigMethod::kFixedDig}) {
      sim.ResetLevel(std::uint64_t(args.GetInt("seed")) + r);
      const double zs = sim.soil().HeightAt(s.target.x(), s.target.y());
      const auto pre = mission::PlanPreDigPose({s.target.x(), s.target.y(), zs}, s.ik);
      sim.machine().ResetJoints(pre.q);
      core::MachineState st;
      sim.machine().Read(&st);
      const core::JointArray q0 = planning::JointsOf(st);
      // The dig phase, driven here so that each control period can be mirrored into `scratch`.
      std::unique_ptr<mission::SetpointRoutine> fixed;
      std::unique_ptr<mission::WaypointFollower> follower;
      if (method == mission::DigMethod::kFixedDig) {
        fixed = std::make_unique<mission::SetpointRoutine>(mission::MakeFixedDig(
            s.cycle.fixed_dig, s.linkage, planning::AxisLimitsFromParams(s.machine)));
        sim.machine().Activate(core::CommandMode::kVelocity);
      } else {
        const auto plan =
            mission::PlanReferenceDig(s.cycle.reference_dig, s.ik, s.linkage, s.target, zs, q0);
        if (!plan.ok) throw std::runtime_error("reference dig plan: " + plan.error);
        follower = std::make_unique<mission::WaypointFollower>(
            plan.waypoints, s.cycle.follower, planning::AxisLimitsFromParams(s.machine));
        sim.machine().Activate(core::CommandMode::kVelocity);
      }
      sim.ResetTiming();
      sim.RecordTimings(&soil_us);
      for (int c = 0; c < 20000; ++c) {
        sim.machine().Read(&st);
        const core::Command cmd = fixed ? fixed->Step(st) : follower->Step(st);
        if (fixed ? fixed->done() : follower->done()) break;
        // mj_step alone on this period's state (same model, same applied forces).
        mj_copyData(scratch.get(), m, sim.data());
        const auto t0 = std::chrono::steady_clock::now();
        for (int k = 0; k < sub; ++k) mj_step(m, scratch.get());
        step_us.push_back(
            std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0)
                .count() /
            sub);
        sim.machine().Write(cmd);
        sim.machine().Cycle();
      }
      sim.RecordTimings(nullptr);
      contact_steps += sim.timing().contact_steps;
      contact_us += sim.timing().contact_total_us;
    }
  }
  auto mean = [](const auto& v) {
    double a = 0;
    for (double x : v) a += x;
    return v.empty() ? 0.0 : a / v.size();
  };
  auto p99 = [](auto v) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    return double(v[std::min(v.size() - 1, v.size() * 99 / 100)]);
  };
  const double soil_mean = mean(soil_us), step_mean = mean(step_us);
  const double contact_mean = contact_steps ? contact_us / contact_steps : 0.0;
  std::printf("physics steps while digging: %zu (%ld with the bucket in the soil)\n",
              soil_us.size(), contact_steps);
  std::printf(
      "soil update per physics step: %7.2f us mean, %7.2f us p99, %7.2f us mean in the soil\n",
      soil_mean, p99(soil_us), contact_mean);
  std::printf("mj_step per physics step:     %7.2f us mean, %7.2f us p99\n", step_mean,
              p99(step_us));
  std::printf("soil / mj_step: %.3f (mean), %.3f (in the soil)\n", soil_mean / step_mean,
              contact_mean / step_mean);
  return 0;
}

Register reg_soil_demo("soil demo",
                       "reference dig vs Fixed Dig on a reset pile, weighed on the scale", Demo);
Register reg_bench_soil("bench soil", "soil update cost per physics step vs mj_step", BenchSoil);

}  // namespace
}  // namespace autodig::apps
