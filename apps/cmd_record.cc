// autodig record terrain: one static sequence of the paper's offline target study (Sec. IV,
// "Offline target stability"): a soil reset (level pile or central depression), optionally a
// manual depression on top, the machine parked with its arm raised (in the LiDAR's view, so
// body filtering matters), a pre-motion observation of the empty pool floor for the ground
// model, then LiDAR scans at the sensor rate for the duration, one elevation map per scan.
#include <cmath>
#include <cstdio>
#include <deque>
#include <random>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "autodig/core/kinematics.h"
#include "autodig/perception/elevation_map.h"
#include "autodig/perception/machine_bodies.h"
#include "autodig/perception/sequence.h"
#include "autodig/sim/lidar.h"
#include "autodig/sim/world.h"
#include "autodig/soil/soil_model.h"
#include "cli.h"

namespace autodig::apps {
namespace {

// Subtracts a cosine-profile depression (as a shovel would leave it) and lets the slopes
// relax to the angle of repose. The removed soil leaves the pool (static scene).
void ApplyDepression(soil::SoilModel* soil, double x, double y, double radius, double depth) {
  soil::TerrainGrid& t = soil->mutable_terrain();
  for (int iy = 0; iy < t.ny(); ++iy)
    for (int ix = 0; ix < t.nx(); ++ix) {
      const double r = std::hypot(t.CellX(ix) - x, t.CellY(iy) - y);
      if (r >= radius) continue;
      const double dz = depth * 0.5 * (1.0 + std::cos(core::kPi * r / radius));
      const int i = t.Index(ix, iy);
      t.Set(i, std::max<std::int32_t>(0, t.At(i) - std::int32_t(std::lround(dz / t.quantum()))));
    }
  t.ActivateAll();
  t.RelaxToRest(5000);
}

void Mirror(const soil::SoilModel& soil, mjModel* m, int hfield) {
  const soil::TerrainGrid& t = soil.terrain();
  t.WriteNormalized(m->hfield_data + m->hfield_adr[hfield], soil::CellRect{0, 0, t.nx(), t.ny()},
                    m->hfield_size[4 * hfield + 2]);
}

int RecordTerrain(const std::vector<std::string>& argv) {
  Args args("record terrain",
            "Records one static LiDAR sequence (elevation maps + machine pose) for the offline\n"
            "target study: soil reset, optional manual depression, floor observation for the\n"
            "ground model, then scans at the LiDAR rate with the machine parked.");
  args.Opt("reset", "level", "soil reset: level | depression")
      .Opt("surface", "initial", "initial | depressed (a manual depression on the reset)")
      .Opt("seconds", "26.4", "sequence duration [s] (paper: 26.2-26.6 s)")
      .Opt("seed", "1", "seed of the soil reset, the depression's place and the LiDAR noise")
      .Opt("out", "", "sequence file to write (required)")
      .Opt("name", "", "sequence name (default: from the settings)")
      .Opt("soil", core::AssetPath("soil/default.yaml"), "soil parameters")
      .Opt("map", core::AssetPath("perception/elevation_map.yaml"), "elevation map config")
      .Opt("lidar", "", "LiDAR config YAML (default: built-in Mid-360-like sensor)")
      .Opt("relief-rms", "0.02",
           "RMS of the hand-levelled surface relief [m] (a raked pile is not flat; the soil "
           "YAML's 3-mm roughness would leave no slope for the selectors)")
      .Opt("relief-cells", "4", "box-blur radius of the relief [2.5-cm soil cells]")
      .Opt("depression", "0.25 0.10", "manual depression radius and depth [m]", 2)
      .Opt("window-scans", "3",
           "scans integrated per map (the pool fills ~6% of the sensor's view; 3 scans = 0.45 s)")
      .Opt("floor-scans", "10", "scans of the empty pool floor for the ground model")
      .Opt("pose", "1.0 1.2 2.0 0.0", "parked joints boom stick bucket [rad] and yaw [rad]", 4)
      .Opt("threads", "2", "LiDAR ray-casting threads");
  if (!args.Parse(argv)) return 0;
  const std::string out = args.Get("out");
  if (out.empty()) throw std::invalid_argument("--out FILE is required");
  const std::string reset = args.Get("reset"), surface = args.Get("surface");
  if (reset != "level" && reset != "depression")
    throw std::invalid_argument("--reset must be level or depression, not '" + reset + "'");
  if (surface != "initial" && surface != "depressed")
    throw std::invalid_argument("--surface must be initial or depressed, not '" + surface + "'");
  const std::uint64_t seed = std::uint64_t(args.GetInt("seed"));

  sim::InstallMujocoHandlers();
  auto world = sim::SimWorld::Default();
  sim::ModelPtr model = world->CopyModel();
  const sim::SceneIndex& ix = world->index();
  sim::DataPtr data(mj_makeData(model.get()));
  const auto pose = args.GetAll("pose");
  const core::JointArray q{std::stod(pose[0]), std::stod(pose[1]), std::stod(pose[2]),
                           std::stod(pose[3])};
  for (int a = 0; a < 3; ++a) data->qpos[ix.qpos[a]] = q[a];
  data->qpos[ix.qpos[core::kSwing]] = -q[core::kSwing];
  mj_kinematics(model.get(), data.get());
  const core::Kinematics& kin = core::Kinematics::Default();

  soil::SoilParams sp = soil::LoadSoilParams(args.Get("soil"));
  sp.reset.roughness_rms = args.GetDouble("relief-rms");
  sp.reset.roughness_smoothing_cells = int(args.GetInt("relief-cells"));
  soil::ValidateSoilParams(sp, "--relief-rms/--relief-cells");
  soil::SoilModel soil(sp);

  sim::LidarConfig lc;
  if (!args.Get("lidar").empty()) lc = sim::LoadLidarConfig(args.Get("lidar"));
  // Separate recordings: the initial and the depressed surface get their own noise streams.
  lc.seed = (long long)(seed * 7919 + (surface == "depressed" ? 104729 : 0) + 17);
  lc.threads = int(args.GetInt("threads"));
  sim::Lidar lidar(model.get(), ix.site_lidar, lc);
  const perception::ElevationMapConfig mc = perception::LoadElevationMapConfig(args.Get("map"));
  const int window = std::max(1, int(args.GetInt("window-scans")));

  auto scan_cloud = [&](std::uint64_t index) {
    sim::LidarScan s;
    lidar.Scan(data.get(), index, &s);
    return perception::FilterMachinePoints(s.points, kin, q);
  };

  // Pre-motion observation of the empty pool floor.
  soil.mutable_terrain().Assign(std::vector<std::int32_t>(soil.terrain().size(), 0));
  Mirror(soil, model.get(), ix.hfield_soil);
  perception::PointCloud floor;
  for (int k = 0; k < std::max(1, int(args.GetInt("floor-scans"))); ++k) {
    perception::PointCloud c = scan_cloud(1000000 + k);
    floor.insert(floor.end(), c.begin(), c.end());
  }
  const perception::GroundModel ground = perception::GroundModel::FromCloud(mc, floor);

  // The terrain of this sequence.
  if (reset == "level")
    soil.ResetLevel(seed);
  else
    soil.ResetCentralDepression(seed);
  char depression_note[160] = "";
  if (surface == "depressed") {
    const auto dep = args.GetAll("depression");
    std::mt19937_64 rng(seed ^ 0x5DEECE66DULL);
    // A seeded place on the pile, inside the region the selectors consider.
    const double x = std::uniform_real_distribution<double>(0.8, 1.3)(rng);
    const double y = std::uniform_real_distribution<double>(-0.3, 0.8)(rng);
    ApplyDepression(&soil, x, y, std::stod(dep[0]), std::stod(dep[1]));
    std::snprintf(depression_note, sizeof depression_note, " depression=(%.2f,%.2f) r=%.2f d=%.2f",
                  x, y, std::stod(dep[0]), std::stod(dep[1]));
  }
  Mirror(soil, model.get(), ix.hfield_soil);

  std::string name = args.Get("name");
  char info[512];
  std::snprintf(info, sizeof info, "reset=%s surface=%s seed=%llu%s", reset.c_str(),
                surface.c_str(), (unsigned long long)seed, depression_note);
  // A given name stays short (tables and plot titles); the settings are printed below.
  if (name.empty()) name = info;
  perception::Sequence seq = perception::Sequence::For(mc, ground, name);
  const perception::ElevationMapBuilder builder(mc, ground);

  const int frames = std::max(1, int(std::lround(args.GetDouble("seconds") * lc.rate_hz)));
  const core::FkResult fk = kin.Fk(q);
  std::deque<perception::PointCloud> recent;
  Progress progress("record " + reset + "/" + surface, frames);
  for (int k = 0; k < frames; ++k) {
    recent.push_back(scan_cloud(std::uint64_t(k)));
    if (int(recent.size()) > window) recent.pop_front();
    perception::PointCloud cloud;
    for (const auto& c : recent) cloud.insert(cloud.end(), c.begin(), c.end());
    perception::SequenceFrame f;
    f.stamp_s = k * lidar.period_s();
    f.joints = q;
    f.tip = fk.tip;
    f.map = builder.Build(cloud, f.stamp_s);
    seq.frames.push_back(std::move(f));
    progress.Update(k + 1);
  }
  progress.Finish();
  perception::WriteSequence(seq, out);
  double valid = 0;
  for (const auto& f : seq.frames) valid += f.map.NumValid();
  std::printf(
      "%s (%s): %d maps over %.1f s (%.2f Hz), %.0f valid cells per map of %d, ground observed "
      "in %d cells -> %s\n",
      name.c_str(), info, frames, frames * lidar.period_s(), lc.rate_hz, valid / frames,
      mc.Grid().size(), ground.NumObserved(), out.c_str());
  return 0;
}

Register reg_record("record terrain",
                    "record a static LiDAR elevation-map sequence for the target study",
                    RecordTerrain);

}  // namespace
}  // namespace autodig::apps
