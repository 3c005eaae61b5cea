// Simulated LiDAR at the scene's `lidar` site (upside down on the right of the machine, looking
// at the pile): a Livox Mid-360-like 360-degree sensor ray-cast with MuJoCo (`mj_ray`) against
// everything in the scene (terrain heightfield, pool walls, truck, and the machine's own links,
// which the real sensor also sees and perception must filter out by geometry).
//
// Determinism: ray directions depend only on (scan index, ray index) and the noise of each ray
// on a counter-based hash of (seed, scan, ray), so a scan is bit-identical for any thread count.
#pragma once

#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace autodig::sim {

// Sensor model. Values the paper does not give are a Livox Mid-360's datasheet values
// (360 x 59 deg field of view, ~200k points/s, 0.1-40 m, ~2 cm range precision at 10 m).
struct LidarConfig {
  // "nonrepetitive": directions from a 2-D low-discrepancy sequence over the field of view that
  // continues from scan to scan (each scan fills the previous one's gaps, as a Livox does);
  // "spinning": `channels` fixed elevation rings x (rays_per_scan / channels) azimuth steps, the
  // same every scan.
  std::string pattern = "nonrepetitive";
  // Rays per scan; 200k points/s at 6.7 Hz is ~30k.
  int rays_per_scan = 30000;
  int channels = 32;  // "spinning" only
  // Field of view in the sensor frame [deg]: azimuth about the sensor +Z from its +X, elevation
  // above its XY plane. Mounted upside down, +52 deg in the sensor frame looks 52 deg down.
  double azimuth_min_deg = -180.0, azimuth_max_deg = 180.0;
  double elevation_min_deg = -7.0, elevation_max_deg = 52.0;
  // Scan rate [Hz]: the paper's 1062 maps over six sequences of ~26.4 s.
  double rate_hz = 6.7;
  // Returns outside [min_range_m, max_range_m] are not reported [m].
  double min_range_m = 0.1;
  double max_range_m = 40.0;
  // Gaussian range noise (1 sigma) along the ray [m].
  double range_noise_m = 0.01;
  // Probability that a ray that hits something reports nothing.
  double dropout_probability = 0.01;
  // Noise stream seed.
  long long seed = 1;
  // Worker threads casting rays (results do not depend on it).
  int threads = 2;

  template <class A>
  void Serialize(A* a) {
    a->Visit("pattern", &pattern, {"nonrepetitive", "spinning"});
    a->Visit("rays_per_scan", &rays_per_scan, 1, 10000000);
    a->Visit("channels", &channels, 1, 4096);
    a->Visit("azimuth_min_deg", &azimuth_min_deg, -180.0, 180.0);
    a->Visit("azimuth_max_deg", &azimuth_max_deg, -180.0, 180.0);
    a->Visit("elevation_min_deg", &elevation_min_deg, -90.0, 90.0);
    a->Visit("elevation_max_deg", &elevation_max_deg, -90.0, 90.0);
    a->Visit("rate_hz", &rate_hz, 0.01, 1000.0);
    a->Visit("min_range_m", &min_range_m, 0.0, 100.0);
    a->Visit("max_range_m", &max_range_m, 0.01, 1000.0);
    a->Visit("range_noise_m", &range_noise_m, 0.0, 1.0);
    a->Visit("dropout_probability", &dropout_probability, 0.0, 1.0);
    a->Visit("seed", &seed);
    a->Visit("threads", &threads, 1, 256);
  }
  // Throws std::invalid_argument for inconsistent values (min >= max, ...).
  void Check() const;
};

// Loads and checks a LiDAR YAML file (core::ConfigError / std::invalid_argument).
LidarConfig LoadLidarConfig(const std::string& path);

// One scan. Points in the machine root frame fk_root (= MuJoCo world here) [m].
struct LidarScan {
  std::uint64_t index = 0;                           // scan counter (pattern phase, noise stream)
  double stamp_s = 0.0;                              // simulation time of the scan [s]
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // sensor position [m]
  std::vector<Eigen::Vector3f> points;               // returns, in ray order
  // Simulator truth, never on the deployment path: the MuJoCo geom each point came from.
  std::vector<int> truth_geom;
};

class Lidar {
 public:
  // `site_id`: the sensor frame (e.g. SceneIndex::site_lidar). Throws std::invalid_argument for
  // a bad config or site.
  Lidar(const mjModel* m, int site_id, const LidarConfig& config = {});
  ~Lidar();
  Lidar(const Lidar&) = delete;
  Lidar& operator=(const Lidar&) = delete;

  // Casts scan number `scan_index` against `d` (its xpos/xmat must be current: mj_kinematics or
  // mj_forward ran after the last qpos change; hfield edits in the model take effect at once).
  // `d` is only read, from several threads. Reuses `out`'s storage.
  void Scan(const mjData* d, std::uint64_t scan_index, LidarScan* out);

  // Unit ray direction of ray `ray` of scan `scan_index` in the sensor (site) frame.
  Eigen::Vector3d RayDirection(std::uint64_t scan_index, int ray) const;
  double period_s() const { return 1.0 / config_.rate_hz; }
  const LidarConfig& config() const { return config_; }

 private:
  struct Pool;
  void CastRange(const mjData* d, std::uint64_t scan_index, int begin, int end);
  // True if `p` (on heightfield geom `geom`) lies above its surface: a side-face hit.
  bool AboveHfield(const mjData* d, int geom, const Eigen::Vector3d& p) const;

  const mjModel* model_;
  int site_;
  LidarConfig config_;
  // Per-ray scratch: measured range (< 0: no return) and geom id.
  std::vector<double> range_;
  std::vector<int> geom_;
  Eigen::Matrix3d rot_ = Eigen::Matrix3d::Identity();
  Eigen::Vector3d pos_ = Eigen::Vector3d::Zero();
  std::unique_ptr<Pool> pool_;
};

// The counter-based hash behind the noise: 64 well-mixed bits of (seed, scan, ray).
std::uint64_t LidarHash(std::uint64_t seed, std::uint64_t scan, std::uint64_t ray);

}  // namespace autodig::sim
