// sim::Lidar: deterministic for any thread count, hits the soil where the soil is, carries the
// configured noise; the machine's own returns are removed by the kinematic body filter; and
// elevation maps built from its clouds match the soil model's heights.
#include "autodig/sim/lidar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "autodig/core/kinematics.h"
#include "autodig/perception/elevation_map.h"
#include "autodig/perception/machine_bodies.h"
#include "autodig/sim/world.h"
#include "autodig/soil/soil_model.h"

namespace autodig::sim {
namespace {

// A private copy of the site with the soil model's heights in its heightfield and the machine
// posed at `q` (kinematics only: the sensors need positions, not dynamics).
class StaticSite {
 public:
  StaticSite()
      : world_(SimWorld::Default()), model_(world_->CopyModel()), soil_(soil::DefaultSoilParams()) {
    data_.reset(mj_makeData(model_.get()));
  }
  void Mirror() {
    const int id = world_->index().hfield_soil;
    soil_.terrain().WriteNormalized(
        model_->hfield_data + model_->hfield_adr[id],
        soil::CellRect{0, 0, soil_.terrain().nx(), soil_.terrain().ny()},
        model_->hfield_size[4 * id + 2]);
  }
  void Pose(const core::JointArray& q) {
    const SceneIndex& ix = world_->index();
    for (int a = 0; a < 3; ++a) data_->qpos[ix.qpos[a]] = q[a];
    data_->qpos[ix.qpos[core::kSwing]] = -q[core::kSwing];
    mj_kinematics(model_.get(), data_.get());
  }
  bool IsMachineGeom(int g) const {
    const int b = model_->geom_bodyid[g];
    return b >= world_->index().machine_body_begin && b < world_->index().machine_body_end;
  }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }
  const SceneIndex& index() const { return world_->index(); }
  soil::SoilModel& soil() { return soil_; }

 private:
  std::shared_ptr<const SimWorld> world_;
  ModelPtr model_;
  DataPtr data_;
  soil::SoilModel soil_;
};

// Arm raised over the front of the pool, and the bucket in the pile.
constexpr core::JointArray kParked{1.0, 1.2, 2.0, 0.0};
constexpr core::JointArray kMidDig{0.3, 2.0, 3.5, 0.0};

LidarConfig Quiet(int threads) {
  LidarConfig c;
  c.range_noise_m = 0.0;
  c.dropout_probability = 0.0;
  c.threads = threads;
  return c;
}

TEST(LidarTest, ScanIsIdenticalForAnyThreadCount) {
  StaticSite site;
  site.soil().ResetLevel(3);
  site.Mirror();
  site.Pose(kParked);
  LidarConfig c;  // with noise and dropouts
  c.rays_per_scan = 20000;
  LidarScan a, b;
  c.threads = 1;
  Lidar(site.model(), site.index().site_lidar, c).Scan(site.data(), 5, &a);
  c.threads = 3;
  Lidar(site.model(), site.index().site_lidar, c).Scan(site.data(), 5, &b);
  ASSERT_GT(a.points.size(), 10000u);
  ASSERT_EQ(a.points.size(), b.points.size());
  for (std::size_t i = 0; i < a.points.size(); ++i) {
    ASSERT_EQ(a.points[i], b.points[i]) << i;
    ASSERT_EQ(a.truth_geom[i], b.truth_geom[i]);
  }
  // The pattern moves on between scans.
  Lidar l(site.model(), site.index().site_lidar, c);
  EXPECT_GT((l.RayDirection(5, 0) - l.RayDirection(6, 0)).norm(), 1e-3);
}

TEST(LidarTest, NoiselessReturnsLieOnTheSoilSurface) {
  StaticSite site;
  site.soil().ResetCentralDepression(4);
  site.Mirror();
  site.Pose(kParked);
  Lidar lidar(site.model(), site.index().site_lidar, Quiet(2));
  LidarScan s;
  lidar.Scan(site.data(), 0, &s);
  int soil_hits = 0;
  double worst = 0, above = 0;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    if (s.truth_geom[i] != site.index().geom_soil) continue;
    const Eigen::Vector3f& p = s.points[i];
    // Nothing floats above the soil (MuJoCo 2.2.2 reports the heightfield's bounding-box side
    // faces; the LiDAR continues those rays).
    above = std::max(above, double(p.z() - site.soil().HeightAt(p.x(), p.y())));
    // The heightfield's vertical border faces below the surface (the soil's edge, between the
    // outer vertex row and the pool walls) are real hits; the surface check is for the top.
    const soil::TerrainGrid& t = site.soil().terrain();
    if (p.x() < t.CellX(0) + 1e-3 || p.x() > t.CellX(t.nx() - 1) - 1e-3 ||
        p.y() < t.CellY(0) + 1e-3 || p.y() > t.CellY(t.ny() - 1) - 1e-3)
      continue;
    ++soil_hits;
    worst = std::max(worst, std::abs(p.z() - site.soil().HeightAt(p.x(), p.y())));
  }
  // The pool fills ~6% of a 360 x 59 deg field of view, part of it behind the arm and the
  // pool's right wall (measured ~1100 of 30000 rays).
  EXPECT_GT(soil_hits, 800);
  // MuJoCo triangulates the heightfield, the soil model interpolates bilinearly: they differ by
  // a fraction of the relief inside one 2.5-cm cell (measured 1.5 mm).
  EXPECT_LT(worst, 0.004);
  EXPECT_LT(above, 0.0055);  // the side-face test tolerance, 5 mm
  EXPECT_NEAR(s.origin.y(), -1.82, 1e-9);
}

TEST(LidarTest, RangeNoiseAndDropoutsFollowTheConfig) {
  StaticSite site;
  site.soil().ResetLevel(5);
  site.Mirror();
  site.Pose(kParked);
  LidarConfig noisy = Quiet(2);
  noisy.range_noise_m = 0.01;
  noisy.dropout_probability = 0.05;
  Lidar clean(site.model(), site.index().site_lidar, Quiet(2));
  Lidar lidar(site.model(), site.index().site_lidar, noisy);
  LidarScan a, b;
  clean.Scan(site.data(), 9, &a);
  lidar.Scan(site.data(), 9, &b);
  // Match returns by ray: both scans list them in ray order, b skips the dropped ones.
  const Eigen::Vector3d o = a.origin;
  double sum = 0, sum2 = 0;
  int n = 0;
  std::size_t j = 0;
  for (std::size_t i = 0; i < a.points.size() && j < b.points.size(); ++i) {
    const Eigen::Vector3d pa = a.points[i].cast<double>() - o;
    const Eigen::Vector3d pb = b.points[j].cast<double>() - o;
    if ((pa.normalized() - pb.normalized()).norm() > 1e-5) continue;  // dropped in b
    const double dr = pb.norm() - pa.norm();
    sum += dr;
    sum2 += dr * dr;
    ++n;
    ++j;
  }
  ASSERT_EQ(j, b.points.size());
  const double mean = sum / n, sd = std::sqrt(sum2 / n - mean * mean);
  const double dropped = 1.0 - double(n) / a.points.size();
  EXPECT_NEAR(mean, 0.0, 5 * 0.01 / std::sqrt(n));
  EXPECT_NEAR(sd, 0.01, 0.01 * 0.03);
  EXPECT_NEAR(dropped, 0.05, 0.01);
}

TEST(LidarTest, BodyFilterRemovesTheMachineMidDigAndKeepsThePile) {
  StaticSite site;
  site.soil().ResetLevel(6);
  site.Mirror();
  const core::Kinematics& kin = core::Kinematics::Default();
  for (const core::JointArray& q : {kMidDig, core::JointArray{0.5, 1.7, 3.0, 0.3},
                                    core::JointArray{0.35, 1.9, 2.6, -0.2}, kParked}) {
    site.Pose(q);
    LidarConfig c;  // the default noise
    Lidar lidar(site.model(), site.index().site_lidar, c);
    LidarScan s;
    lidar.Scan(site.data(), 1, &s);
    const perception::MachineBodies bodies = perception::MachineBodiesAt(kin, q);
    int machine = 0, machine_kept = 0, soil = 0, soil_kept = 0, inside_total = 0;
    for (std::size_t i = 0; i < s.points.size(); ++i) {
      const Eigen::Vector3d p = s.points[i].cast<double>();
      bool inside = false;
      for (const auto& cap : bodies.capsules) inside |= cap.Contains(p);
      for (const auto& box : bodies.boxes) inside |= box.Contains(p);
      inside_total += inside;
      if (site.IsMachineGeom(s.truth_geom[i])) {
        ++machine;
        machine_kept += !inside;
      } else if (s.truth_geom[i] == site.index().geom_soil) {
        ++soil;
        soil_kept += !inside;
      }
    }
    EXPECT_GT(machine, 200) << "the arm must be in the rays";
    EXPECT_EQ(machine_kept, 0) << "of " << machine << " machine returns";
    // The bodies' 4-cm noise margin also takes the soil right around a buried bucket.
    EXPECT_GT(soil_kept, 0.9 * soil);
    std::printf("q (%.2f %.2f %.2f %.2f): %d machine returns, %d soil returns, %d kept\n", q[0],
                q[1], q[2], q[3], machine, soil, soil_kept);
    const perception::PointCloud filtered = perception::FilterMachinePoints(s.points, kin, q);
    EXPECT_EQ(filtered.size(), s.points.size() - inside_total);
  }
}

// Truth per 10-cm map cell: the maximum soil height over the soil cells inside it.
std::vector<double> TruthMax(const soil::SoilModel& soil, const perception::GridGeometry& g) {
  std::vector<double> truth(g.size(), -1e9);
  const soil::TerrainGrid& t = soil.terrain();
  for (int iy = 0; iy < t.ny(); ++iy)
    for (int ix = 0; ix < t.nx(); ++ix) {
      int mx, my;
      if (!g.CellOf(t.CellX(ix), t.CellY(iy), &mx, &my)) continue;
      const double z = t.floor_z() + t.At(ix, iy) * t.quantum();
      truth[g.Index(mx, my)] = std::max(truth[g.Index(mx, my)], z);
    }
  return truth;
}

struct MapError {
  int cells = 0;
  double mean = 0, rms = 0, worst = 0, thickness_worst = 0;
};

// Map of one scan vs the truth over the pool interior (one cell off the walls).
// The pool is ~6% of the sensor's field of view: a map integrates a window of `scans` scans
// (as `autodig record terrain` does), machine returns filtered out.
perception::PointCloud Cloud(StaticSite* site, std::uint64_t first, int scans) {
  site->Pose(kParked);
  Lidar lidar(site->model(), site->index().site_lidar);
  perception::PointCloud all;
  LidarScan s;
  for (int k = 0; k < scans; ++k) {
    lidar.Scan(site->data(), first + k, &s);
    all.insert(all.end(), s.points.begin(), s.points.end());
  }
  return perception::FilterMachinePoints(all, core::Kinematics::Default(), kParked);
}

MapError CompareMap(StaticSite* site, const perception::ElevationMapBuilder& builder,
                    std::uint64_t scan) {
  const perception::ElevationMap map = builder.Build(Cloud(site, scan, 3));
  const perception::GridGeometry& g = map.grid;
  const std::vector<double> truth = TruthMax(site->soil(), g);
  MapError e;
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy) {
      const double x0 = g.x_min + ix * g.cell, y0 = g.y_min + iy * g.cell;
      if (x0 < 0.45 || x0 + g.cell > 1.65 || y0 < -0.75 || y0 + g.cell > 1.25) continue;
      if (!map.Valid(ix, iy)) continue;
      const int i = g.Index(ix, iy);
      const double err = map.surface[i] - truth[i];
      ++e.cells;
      e.mean += err;
      e.rms += err * err;
      e.worst = std::max(e.worst, std::abs(err));
      // Thickness H_d against the truth above the pool floor.
      e.thickness_worst =
          std::max(e.thickness_worst, std::abs(map.Thickness(i) - (truth[i] - (-1.0))));
    }
  e.mean /= e.cells;
  e.rms = std::sqrt(e.rms / e.cells);
  return e;
}

TEST(LidarTest, ElevationMapsMatchTheTerrainTruth) {
  const perception::ElevationMapConfig cfg;
  StaticSite site;
  // Ground from a pre-motion observation of the empty pool.
  site.soil().mutable_terrain().Assign(std::vector<std::int32_t>(site.soil().terrain().size(), 0));
  site.Mirror();
  const perception::GroundModel ground =
      perception::GroundModel::FromCloud(cfg, Cloud(&site, 1000, 10));
  EXPECT_GT(ground.NumObserved(), 250);
  const perception::ElevationMapBuilder builder(cfg, ground);

  // The grid has 17 x 23 cells; the interior checked here is 12 x 20. Range noise 1 cm seen
  // from 1-3 m away and above: the cell maximum of ~10-100 noisy returns sits above the surface
  // by up to ~1-2 sigma of the vertical noise, and a sloped cell's top may be missed by a few mm.
  site.soil().ResetLevel(11);
  site.Mirror();
  const MapError level = CompareMap(&site, builder, 30);
  std::printf("level: %d cells, mean %+.4f rms %.4f worst %.4f thickness worst %.4f m\n",
              level.cells, level.mean, level.rms, level.worst, level.thickness_worst);
  // Measured: mean +4 mm, worst 16 mm (H_d 17 mm) over ~208 cells; limits about twice that.
  EXPECT_GT(level.cells, 180);
  EXPECT_LT(std::abs(level.mean), 0.01);
  EXPECT_LT(level.worst, 0.03);
  EXPECT_LT(level.thickness_worst, 0.035);

  site.soil().ResetCentralDepression(12);
  site.Mirror();
  const MapError dep = CompareMap(&site, builder, 40);
  std::printf("depression: %d cells, mean %+.4f rms %.4f worst %.4f thickness worst %.4f m\n",
              dep.cells, dep.mean, dep.rms, dep.worst, dep.thickness_worst);
  // Measured: mean +4 mm, worst 20 mm (H_d 23 mm).
  EXPECT_GT(dep.cells, 180);
  EXPECT_LT(std::abs(dep.mean), 0.01);
  EXPECT_LT(dep.worst, 0.035);
  EXPECT_LT(dep.thickness_worst, 0.04);
}

TEST(LidarTest, RejectsBadConfig) {
  auto world = SimWorld::Default();
  LidarConfig c;
  c.elevation_min_deg = 60;
  EXPECT_THROW(Lidar(world->model(), world->index().site_lidar, c), std::invalid_argument);
  EXPECT_THROW(Lidar(world->model(), -1, LidarConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::sim
