#include "autodig/perception/elevation_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "autodig/core/config.h"

namespace autodig::perception {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int CellsAlong(double lo, double hi, double cell) {
  // Tolerate the rounding of e.g. (2.0 - 0.3) / 0.1 = 16.999999999999996.
  return int(std::floor((hi - lo) / cell + 1e-6));
}
}  // namespace

bool GridGeometry::CellOf(double x, double y, int* ix, int* iy) const {
  const double fx = (x - x_min) / cell, fy = (y - y_min) / cell;
  if (!(fx >= 0.0 && fy >= 0.0)) return false;  // also rejects NaN
  const int cx = int(fx), cy = int(fy);
  if (cx >= nx || cy >= ny) return false;
  *ix = cx;
  *iy = cy;
  return true;
}

GridGeometry ElevationMapConfig::Grid() const {
  GridGeometry g;
  g.x_min = x_min;
  g.y_min = y_min;
  g.cell = cell_m;
  g.nx = CellsAlong(x_min, x_max, cell_m);
  g.ny = CellsAlong(y_min, y_max, cell_m);
  return g;
}

void ElevationMapConfig::Check() const {
  if (!(x_max > x_min)) throw std::invalid_argument("x_max must exceed x_min");
  if (!(y_max > y_min)) throw std::invalid_argument("y_max must exceed y_min");
  if (!(z_max > z_min)) throw std::invalid_argument("z_max must exceed z_min");
  const GridGeometry g = Grid();
  if (g.nx < 1 || g.ny < 1) throw std::invalid_argument("the map holds no full cell");
  if (g.size() > 1 << 22) throw std::invalid_argument("the map has more than 4M cells");
}

ElevationMapConfig LoadElevationMapConfig(const std::string& path) {
  ElevationMapConfig c = core::LoadConfig<ElevationMapConfig>(path);
  try {
    c.Check();
  } catch (const std::invalid_argument& e) {
    throw core::ConfigError(path + ": " + e.what());
  }
  return c;
}

ElevationMap ElevationMap::Empty(const GridGeometry& grid, double ground_z) {
  ElevationMap m;
  m.grid = grid;
  const std::size_t n = std::size_t(grid.size());
  m.surface.assign(n, kNaN);
  m.ground.assign(n, ground_z);
  m.count.assign(n, 0);
  m.confidence.assign(n, 0.0);
  m.valid.assign(n, 0);
  return m;
}

double ElevationMap::Thickness(int i) const {
  if (!valid[i]) return 0.0;
  return std::max(0.0, surface[i] - ground[i]);
}

int ElevationMap::NumValid() const {
  int n = 0;
  for (std::uint8_t v : valid) n += v != 0;
  return n;
}

void UpdateValidity(ElevationMap* map, int min_points, double min_confidence) {
  for (std::size_t i = 0; i < map->valid.size(); ++i)
    map->valid[i] = map->count[i] >= std::uint32_t(min_points) &&
                    map->confidence[i] >= min_confidence && std::isfinite(map->surface[i]);
}

namespace {
// Per-cell clipped maximum, count and height spread of a cloud.
struct CellStats {
  std::vector<double> max, sum, sum2;
  std::vector<std::uint32_t> n;
};

CellStats Accumulate(const ElevationMapConfig& c, const GridGeometry& g, const PointCloud& cloud) {
  CellStats s;
  const std::size_t n = std::size_t(g.size());
  s.max.assign(n, -std::numeric_limits<double>::infinity());
  s.sum.assign(n, 0.0);
  s.sum2.assign(n, 0.0);
  s.n.assign(n, 0);
  for (const Eigen::Vector3f& p : cloud) {
    const double z = p.z();
    if (!(z >= c.z_min && z <= c.z_max)) continue;  // clip before the maximum; drops NaN
    int ix, iy;
    if (!g.CellOf(p.x(), p.y(), &ix, &iy)) continue;
    const int i = g.Index(ix, iy);
    const double dz = z - c.z_min;  // offset keeps the variance well conditioned
    s.max[i] = std::max(s.max[i], z);
    s.sum[i] += dz;
    s.sum2[i] += dz * dz;
    ++s.n[i];
  }
  return s;
}
}  // namespace

GroundModel::GroundModel(const ElevationMapConfig& config) {
  config.Check();
  grid_ = config.Grid();
  heights_.assign(std::size_t(grid_.size()), config.default_floor_z);
}

GroundModel GroundModel::FromCloud(const ElevationMapConfig& config, const PointCloud& cloud) {
  GroundModel gm(config);
  const CellStats s = Accumulate(config, gm.grid_, cloud);
  for (std::size_t i = 0; i < gm.heights_.size(); ++i)
    if (s.n[i] >= std::uint32_t(config.min_points)) {
      gm.heights_[i] = s.max[i];
      ++gm.observed_;
    }
  return gm;
}

GroundModel GroundModel::FromHeights(const ElevationMapConfig& config,
                                     std::vector<double> heights) {
  GroundModel gm(config);
  if (heights.size() != gm.heights_.size())
    throw std::invalid_argument("ground height list has " + std::to_string(heights.size()) +
                                " cells, the grid " + std::to_string(gm.heights_.size()));
  for (double h : heights)
    if (!std::isfinite(h)) throw std::invalid_argument("ground height is not finite");
  gm.heights_ = std::move(heights);
  gm.observed_ = gm.grid_.size();
  return gm;
}

ElevationMapBuilder::ElevationMapBuilder(const ElevationMapConfig& config, GroundModel ground)
    : config_(config), ground_(std::move(ground)) {
  config_.Check();
  if (!(ground_.grid() == config_.Grid()))
    throw std::invalid_argument("ground model grid differs from the map grid");
}

ElevationMap ElevationMapBuilder::Build(const PointCloud& cloud, double stamp_s) const {
  const GridGeometry g = config_.Grid();
  ElevationMap m = ElevationMap::Empty(g, config_.default_floor_z);
  m.stamp_s = stamp_s;
  m.ground = ground_.heights();
  const CellStats s = Accumulate(config_, g, cloud);
  const double inv_spread2 = 1.0 / (config_.confidence_spread_m * config_.confidence_spread_m);
  for (std::size_t i = 0; i < m.surface.size(); ++i) {
    const std::uint32_t n = s.n[i];
    m.count[i] = n;
    if (n == 0) continue;
    m.surface[i] = s.max[i];
    const double mean = s.sum[i] / n;
    const double var = std::max(0.0, s.sum2[i] / n - mean * mean);
    m.confidence[i] =
        (1.0 - std::exp(-double(n) / config_.confidence_n0)) * std::exp(-0.5 * var * inv_spread2);
  }
  UpdateValidity(&m, config_.min_points, config_.min_confidence);
  return m;
}

}  // namespace autodig::perception
