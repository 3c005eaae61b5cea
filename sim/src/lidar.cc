#include "autodig/sim/lidar.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "autodig/core/config.h"

namespace autodig::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// A heightfield hit this far above the (bilinear) surface is a side-face artefact [m]; MuJoCo's
// triangles and the bilinear surface differ by < 4 mm on 35-degree slopes of 2.5-cm cells.
constexpr double kHfieldSideTolerance = 0.005;

std::uint64_t SplitMix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

// Uniform in (0, 1) from the top 53 bits.
double Unit(std::uint64_t h) { return (double(h >> 11) + 0.5) * (1.0 / 9007199254740992.0); }

double Frac(double x) { return x - std::floor(x); }

}  // namespace

std::uint64_t LidarHash(std::uint64_t seed, std::uint64_t scan, std::uint64_t ray) {
  return SplitMix(SplitMix(SplitMix(seed) ^ scan) ^ (ray * 0xD1B54A32D192ED03ULL));
}

void LidarConfig::Check() const {
  if (!(azimuth_max_deg > azimuth_min_deg))
    throw std::invalid_argument("lidar: azimuth_max_deg must exceed azimuth_min_deg");
  if (!(elevation_max_deg > elevation_min_deg))
    throw std::invalid_argument("lidar: elevation_max_deg must exceed elevation_min_deg");
  if (!(max_range_m > min_range_m))
    throw std::invalid_argument("lidar: max_range_m must exceed min_range_m");
  if (pattern == "spinning" && channels > rays_per_scan)
    throw std::invalid_argument("lidar: channels must not exceed rays_per_scan");
}

LidarConfig LoadLidarConfig(const std::string& path) {
  LidarConfig c = core::LoadConfig<LidarConfig>(path);
  try {
    c.Check();
  } catch (const std::invalid_argument& e) {
    throw core::ConfigError(path + ": " + e.what());
  }
  return c;
}

// A small persistent pool: the caller and `workers` threads pull fixed chunks of rays from an
// atomic counter. Each ray writes only its own slot, so the split does not change results.
struct Lidar::Pool {
  explicit Pool(int workers) {
    for (int i = 0; i < workers; ++i) threads.emplace_back([this] { Loop(); });
  }
  ~Pool() {
    {
      std::lock_guard<std::mutex> lock(mu);
      stop = true;
    }
    cv.notify_all();
    for (auto& t : threads) t.join();
  }
  void Run(int items, int chunk_size, const std::function<void(int, int)>& fn) {
    {
      std::lock_guard<std::mutex> lock(mu);
      job = &fn;
      n = items;
      chunk = chunk_size;
      next.store(0);
      active = int(threads.size());
      ++generation;
    }
    cv.notify_all();
    Work();
    std::unique_lock<std::mutex> lock(mu);
    done_cv.wait(lock, [this] { return active == 0; });
    job = nullptr;
  }

 private:
  void Work() {
    for (int b; (b = next.fetch_add(chunk)) < n;) (*job)(b, std::min(n, b + chunk));
  }
  void Loop() {
    std::uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mu);
        cv.wait(lock, [&] { return stop || generation != seen; });
        if (stop) return;
        seen = generation;
      }
      Work();
      {
        std::lock_guard<std::mutex> lock(mu);
        --active;
      }
      done_cv.notify_one();
    }
  }

  std::vector<std::thread> threads;
  std::mutex mu;
  std::condition_variable cv, done_cv;
  const std::function<void(int, int)>* job = nullptr;
  std::atomic<int> next{0};
  int n = 0, chunk = 1, active = 0;
  std::uint64_t generation = 0;
  bool stop = false;
};

Lidar::Lidar(const mjModel* m, int site_id, const LidarConfig& config)
    : model_(m), site_(site_id), config_(config) {
  config_.Check();
  if (!m || site_id < 0 || site_id >= m->nsite)
    throw std::invalid_argument("lidar: site id " + std::to_string(site_id) + " is not a site");
  range_.resize(config_.rays_per_scan);
  geom_.resize(config_.rays_per_scan);
  if (config_.threads > 1) pool_ = std::make_unique<Pool>(config_.threads - 1);
}

Lidar::~Lidar() = default;

Eigen::Vector3d Lidar::RayDirection(std::uint64_t scan_index, int ray) const {
  const LidarConfig& c = config_;
  double u, v;  // in [0, 1): azimuth and elevation fractions of the field of view
  if (c.pattern == "spinning") {
    const int steps = c.rays_per_scan / c.channels;
    const int ch = ray % c.channels, step = std::min(ray / c.channels, steps - 1);
    u = (step + 0.5) / steps;
    v = c.channels > 1 ? double(ch) / (c.channels - 1) : 0.5;
  } else {
    // R2 sequence (plastic number): well spread in 2-D for any prefix, continued across scans.
    constexpr double g = 1.32471795724474602596;
    constexpr double a1 = 1.0 / g, a2 = 1.0 / (g * g);
    const double n = double(scan_index) * c.rays_per_scan + ray;
    u = Frac(0.5 + a1 * n);
    v = Frac(0.5 + a2 * n);
  }
  const double az = (c.azimuth_min_deg + u * (c.azimuth_max_deg - c.azimuth_min_deg)) * kPi / 180;
  // Uniform in sin(elevation): equal rays per solid angle, as a rotating prism pattern gives.
  const double s0 = std::sin(c.elevation_min_deg * kPi / 180);
  const double s1 = std::sin(c.elevation_max_deg * kPi / 180);
  const double se = s0 + v * (s1 - s0), ce = std::sqrt(std::max(0.0, 1.0 - se * se));
  return Eigen::Vector3d(ce * std::cos(az), ce * std::sin(az), se);
}

bool Lidar::AboveHfield(const mjData* d, int geom, const Eigen::Vector3d& p) const {
  const mjModel* m = model_;
  Eigen::Matrix3d R;
  for (int r = 0; r < 3; ++r)
    for (int k = 0; k < 3; ++k) R(r, k) = d->geom_xmat[9 * geom + 3 * r + k];
  const Eigen::Vector3d local = R.transpose() * (p - Eigen::Vector3d(d->geom_xpos + 3 * geom));
  const int h = m->geom_dataid[geom];
  const int nrow = m->hfield_nrow[h], ncol = m->hfield_ncol[h];
  const mjtNum* size = m->hfield_size + 4 * h;
  const float* data = m->hfield_data + m->hfield_adr[h];
  const double fx = std::clamp((local.x() + size[0]) / (2 * size[0]) * (ncol - 1), 0.0, ncol - 1.0);
  const double fy = std::clamp((local.y() + size[1]) / (2 * size[1]) * (nrow - 1), 0.0, nrow - 1.0);
  const int c0 = std::min(int(fx), ncol - 2), r0 = std::min(int(fy), nrow - 2);
  const double tx = fx - c0, ty = fy - r0;
  const double z =
      (1 - ty) * ((1 - tx) * data[r0 * ncol + c0] + tx * data[r0 * ncol + c0 + 1]) +
      ty * ((1 - tx) * data[(r0 + 1) * ncol + c0] + tx * data[(r0 + 1) * ncol + c0 + 1]);
  return local.z() > z * size[2] + kHfieldSideTolerance;
}

void Lidar::CastRange(const mjData* d, std::uint64_t scan_index, int begin, int end) {
  const LidarConfig& c = config_;
  const mjtByte groups[mjNGROUP] = {1, 1, 1, 1, 1, 1};
  const mjtNum pnt[3] = {pos_.x(), pos_.y(), pos_.z()};
  for (int r = begin; r < end; ++r) {
    const Eigen::Vector3d dir = rot_ * RayDirection(scan_index, r);
    const mjtNum vec[3] = {dir.x(), dir.y(), dir.z()};
    int geom = -1;
    double dist = mj_ray(model_, d, pnt, vec, groups, 1, -1, &geom);
    // MuJoCo 2.2.2 reports hits on a heightfield's bounding-box side faces above the surface
    // (air over the soil's edge): continue such rays past the face.
    for (int tries = 0;
         tries < 4 && dist >= 0 && geom >= 0 && model_->geom_type[geom] == mjGEOM_HFIELD; ++tries) {
      const Eigen::Vector3d hit = pos_ + dist * dir;
      if (!AboveHfield(d, geom, hit)) break;
      constexpr double kStep = 1e-4;
      const mjtNum again[3] = {hit.x() + kStep * dir.x(), hit.y() + kStep * dir.y(),
                               hit.z() + kStep * dir.z()};
      int g2 = -1;
      const double d2 = mj_ray(model_, d, again, vec, groups, 1, -1, &g2);
      geom = g2;
      dist = d2 < 0 ? -1.0 : dist + kStep + d2;
    }
    double range = -1.0;
    if (dist >= 0 && geom >= 0) {
      const std::uint64_t h1 = LidarHash(std::uint64_t(c.seed), scan_index, 2 * std::uint64_t(r));
      const std::uint64_t h2 =
          LidarHash(std::uint64_t(c.seed), scan_index, 2 * std::uint64_t(r) + 1);
      const std::uint64_t h3 = SplitMix(h2);
      if (Unit(h3) >= c.dropout_probability) {
        // Box-Muller from two independent uniforms.
        const double gauss = std::sqrt(-2.0 * std::log(Unit(h1))) * std::cos(2 * kPi * Unit(h2));
        const double measured = dist + c.range_noise_m * gauss;
        if (dist <= c.max_range_m && measured >= c.min_range_m && measured <= c.max_range_m)
          range = measured;
      }
    }
    range_[r] = range;
    geom_[r] = geom;
  }
}

void Lidar::Scan(const mjData* d, std::uint64_t scan_index, LidarScan* out) {
  for (int r = 0; r < 3; ++r) {
    pos_[r] = d->site_xpos[3 * site_ + r];
    for (int k = 0; k < 3; ++k) rot_(r, k) = d->site_xmat[9 * site_ + 3 * r + k];
  }
  const int n = config_.rays_per_scan;
  std::function<void(int, int)> fn = [&](int b, int e) { CastRange(d, scan_index, b, e); };
  if (pool_)
    pool_->Run(n, 512, fn);
  else
    fn(0, n);
  out->index = scan_index;
  out->stamp_s = d->time;
  out->origin = pos_;
  out->points.clear();
  out->truth_geom.clear();
  for (int r = 0; r < n; ++r) {
    if (range_[r] < 0) continue;
    const Eigen::Vector3d p = pos_ + range_[r] * (rot_ * RayDirection(scan_index, r));
    out->points.push_back(p.cast<float>());
    out->truth_geom.push_back(geom_[r]);
  }
}

}  // namespace autodig::sim
