// autodig bench sensors: LiDAR scans per second (1 and 2 threads), elevation-map builds per
// second, camera frames per second at 640x480 and 160x120, measured in one run on the parked
// machine over a level pile.
#include <cstdio>

#include "autodig/core/kinematics.h"
#include "autodig/perception/elevation_map.h"
#include "autodig/perception/machine_bodies.h"
#include "autodig/sim/camera.h"
#include "autodig/sim/lidar.h"
#include "autodig/sim/world.h"
#include "autodig/soil/soil_model.h"
#include "cli.h"

namespace autodig::apps {
namespace {

template <class F>
double Rate(double seconds, F&& f) {
  f();  // warm-up
  long n = 0;
  const double t0 = NowSeconds();
  do {
    f();
    ++n;
  } while (NowSeconds() - t0 < seconds);
  return n / (NowSeconds() - t0);
}

int BenchSensors(const std::vector<std::string>& argv) {
  Args args("bench sensors",
            "LiDAR scans/s with rays per scan (1 and 2 threads), elevation-map builds/s, camera\n"
            "frames/s at 640x480 and 160x120 (with and without shadows).");
  args.Opt("seconds", "2", "time per measurement").Opt("rays", "30000", "rays per LiDAR scan");
  if (!args.Parse(argv)) return 0;
  const double secs = args.GetDouble("seconds");
  sim::InstallMujocoHandlers();
  auto world = sim::SimWorld::Default();
  sim::ModelPtr model = world->CopyModel();
  const sim::SceneIndex& ix = world->index();
  soil::SoilModel soil(soil::DefaultSoilParams());
  soil.ResetLevel(1);
  soil.terrain().WriteNormalized(model->hfield_data + model->hfield_adr[ix.hfield_soil],
                                 soil::CellRect{0, 0, soil.terrain().nx(), soil.terrain().ny()},
                                 model->hfield_size[4 * ix.hfield_soil + 2]);
  sim::DataPtr data(mj_makeData(model.get()));
  const core::JointArray q{1.0, 1.2, 2.0, 0.0};
  for (int a = 0; a < 3; ++a) data->qpos[ix.qpos[a]] = q[a];
  mj_forward(model.get(), data.get());

  sim::LidarConfig lc;
  lc.rays_per_scan = int(args.GetInt("rays"));
  sim::LidarScan scan;
  std::uint64_t k = 0;
  for (int threads : {1, 2}) {
    lc.threads = threads;
    sim::Lidar lidar(model.get(), ix.site_lidar, lc);
    const double r = Rate(secs, [&] { lidar.Scan(data.get(), k++, &scan); });
    std::printf(
        "lidar %d thread%s: %7.1f scans/s x %d rays = %.2f Mrays/s (%zu returns/scan; "
        "%.1f scans/s needed)\n",
        threads, threads > 1 ? "s" : " ", r, lc.rays_per_scan, r * lc.rays_per_scan / 1e6,
        scan.points.size(), lc.rate_hz);
  }
  // Maps from a 3-scan window (as `autodig record terrain` builds them), machine filtered.
  perception::PointCloud cloud;
  {
    lc.threads = 2;
    sim::Lidar lidar(model.get(), ix.site_lidar, lc);
    for (int s = 0; s < 3; ++s) {
      lidar.Scan(data.get(), s, &scan);
      cloud.insert(cloud.end(), scan.points.begin(), scan.points.end());
    }
  }
  const core::Kinematics& kin = core::Kinematics::Default();
  const double filt = Rate(secs, [&] { perception::FilterMachinePoints(cloud, kin, q); });
  const perception::PointCloud filtered = perception::FilterMachinePoints(cloud, kin, q);
  const perception::ElevationMapBuilder builder{perception::ElevationMapConfig{}};
  const double maps = Rate(secs, [&] { builder.Build(filtered); });
  std::printf("body filter: %9.1f clouds/s (%zu points)\n", filt, cloud.size());
  std::printf("elevation map: %7.1f builds/s (%zu points, 17 x 23 cells of 10 cm)\n", maps,
              filtered.size());

  sim::RgbImage img;
  for (const auto& size : {std::pair{640, 480}, std::pair{160, 120}})
    for (bool shadows : {true, false}) {
      sim::CameraConfig cc;
      cc.width = size.first;
      cc.height = size.second;
      cc.shadows = shadows;
      sim::CameraRenderer cam(model.get(), cc);
      const double r = Rate(secs, [&] { cam.Render(data.get(), ix.cam_front, &img); });
      std::printf("camera %3dx%-3d %-10s: %6.1f frames/s (render + read back)\n", size.first,
                  size.second, shadows ? "shadows" : "no shadows", r);
    }
  return 0;
}

Register reg_bench_sensors("bench sensors",
                           "LiDAR, elevation-map and camera rates (scans/s, builds/s, fps)",
                           BenchSensors);

}  // namespace
}  // namespace autodig::apps
