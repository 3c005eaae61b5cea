// Point cloud (machine frame) -> 2.5-D elevation map: per-cell surface height, point support,
// confidence and validity, with the ground (empty pool floor) height beside it.
// Knows nothing of the simulator: the deployment host feeds it real, body-filtered LiDAR points.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

namespace autodig::perception {

// Points in the machine root frame `fk_root` (X forward, Y left, Z up) [m].
using PointCloud = std::vector<Eigen::Vector3f>;

// A regular XY grid. Cell (ix, iy) covers [x_min + ix*cell, x_min + (ix+1)*cell) x
// [y_min + iy*cell, ...). Storage is row-major with ix as the row: index = ix * ny + iy.
struct GridGeometry {
  double x_min = 0.3;   // [m]
  double y_min = -0.9;  // [m]
  double cell = 0.1;    // cell edge [m]
  int nx = 17;          // cells along X
  int ny = 23;          // cells along Y

  int size() const { return nx * ny; }
  int Index(int ix, int iy) const { return ix * ny + iy; }
  bool Contains(int ix, int iy) const { return ix >= 0 && ix < nx && iy >= 0 && iy < ny; }
  double CellX(int ix) const { return x_min + (ix + 0.5) * cell; }  // cell centre X [m]
  double CellY(int iy) const { return y_min + (iy + 0.5) * cell; }  // cell centre Y [m]
  // Cell of a point; false outside the grid.
  bool CellOf(double x, double y, int* ix, int* iy) const;
  bool operator==(const GridGeometry& o) const {
    return x_min == o.x_min && y_min == o.y_min && cell == o.cell && nx == o.nx && ny == o.ny;
  }
};

// Map settings; defaults are the paper's offline-study values (Sec. IV, "Offline target
// stability"). Loaded from assets/perception/elevation_map.yaml.
struct ElevationMapConfig {
  // Valid region of the map in the machine frame [m]; cells of `cell_m`.
  double x_min = 0.3, x_max = 2.0;
  double y_min = -0.9, y_max = 1.4;
  double cell_m = 0.1;
  // Height clip [m]: points outside are dropped before the cell maximum is taken.
  double z_min = -1.0, z_max = -0.5;
  // A cell is valid with at least this many clipped points and this confidence.
  int min_points = 3;
  double min_confidence = 0.70;
  // Confidence of a cell with n points whose clipped heights have standard deviation s [m]:
  //   c = (1 - exp(-n / confidence_n0)) * exp(-0.5 * (s / confidence_spread_m)^2).
  // The first factor is support (more returns, more trust; n = 3 gives 0.78 with n0 = 2); the
  // second penalizes inconsistent heights in one cell (mixed hits on an edge, the bucket, spray).
  // A 45-degree face across a 10-cm cell alone spreads heights by ~0.03 m, costing only ~7%.
  double confidence_n0 = 2.0;
  double confidence_spread_m = 0.08;
  // Ground height where no pre-motion floor observation exists [m] (pool floor).
  double default_floor_z = -1.0;

  GridGeometry Grid() const;

  template <class A>
  void Serialize(A* a) {
    a->Visit("x_min", &x_min, -10.0, 10.0);
    a->Visit("x_max", &x_max, -10.0, 10.0);
    a->Visit("y_min", &y_min, -10.0, 10.0);
    a->Visit("y_max", &y_max, -10.0, 10.0);
    a->Visit("cell_m", &cell_m, 0.01, 1.0);
    a->Visit("z_min", &z_min, -10.0, 10.0);
    a->Visit("z_max", &z_max, -10.0, 10.0);
    a->Visit("min_points", &min_points, 1, 100000);
    a->Visit("min_confidence", &min_confidence, 0.0, 1.0);
    a->Visit("confidence_n0", &confidence_n0, 0.01, 1000.0);
    a->Visit("confidence_spread_m", &confidence_spread_m, 1e-4, 10.0);
    a->Visit("default_floor_z", &default_floor_z, -10.0, 10.0);
  }
  // Throws std::invalid_argument for inconsistent ranges (x_max <= x_min, ...).
  void Check() const;
};

// Loads and checks a map config (core::ConfigError on a bad key/value or inconsistent ranges).
ElevationMapConfig LoadElevationMapConfig(const std::string& path);

// One elevation map. All heights are machine-frame Z [m].
struct ElevationMap {
  GridGeometry grid;
  // Machine clock of the scan [s].
  double stamp_s = 0.0;
  // Surface height H_s: height-clipped cell maximum [m]; NaN where the cell has no point.
  std::vector<double> surface;
  // Ground height H_g from the pre-motion floor observation [m] (always finite).
  std::vector<double> ground;
  // Clipped points that fell in the cell.
  std::vector<std::uint32_t> count;
  // Confidence in [0, 1] (see ElevationMapConfig).
  std::vector<double> confidence;
  // 1 where count >= min_points and confidence >= min_confidence.
  std::vector<std::uint8_t> valid;

  // An all-invalid map over `grid` with a constant ground height.
  static ElevationMap Empty(const GridGeometry& grid, double ground_z);

  bool Valid(int ix, int iy) const { return valid[grid.Index(ix, iy)] != 0; }
  double Surface(int ix, int iy) const { return surface[grid.Index(ix, iy)]; }
  // Soil thickness H_d = max(0, H_s - H_g) [m]; 0 for invalid cells.
  double Thickness(int i) const;
  double Thickness(int ix, int iy) const { return Thickness(grid.Index(ix, iy)); }
  int NumValid() const;
};

// Ground height per cell from a pre-motion observation of the empty pool floor: the same
// height-clipped cell maximum as the surface (so the LiDAR's upward bias of a maximum cancels in
// H_d); cells with fewer than min_points clipped points get default_floor_z.
class GroundModel {
 public:
  // Constant floor at config.default_floor_z.
  explicit GroundModel(const ElevationMapConfig& config);
  static GroundModel FromCloud(const ElevationMapConfig& config, const PointCloud& floor_cloud);
  // From an explicit per-cell height list (e.g. read from a sequence file); size must match.
  static GroundModel FromHeights(const ElevationMapConfig& config, std::vector<double> heights);

  const std::vector<double>& heights() const { return heights_; }
  const GridGeometry& grid() const { return grid_; }
  // Cells that were observed (not filled with the default).
  int NumObserved() const { return observed_; }

 private:
  GridGeometry grid_;
  std::vector<double> heights_;
  int observed_ = 0;
};

// Builds maps from clouds. Holds no per-scan state; Build() allocates only the returned map.
class ElevationMapBuilder {
 public:
  ElevationMapBuilder(const ElevationMapConfig& config, GroundModel ground);
  explicit ElevationMapBuilder(const ElevationMapConfig& config)
      : ElevationMapBuilder(config, GroundModel(config)) {}

  ElevationMap Build(const PointCloud& cloud, double stamp_s = 0.0) const;

  const ElevationMapConfig& config() const { return config_; }
  const GroundModel& ground() const { return ground_; }

 private:
  ElevationMapConfig config_;
  GroundModel ground_;
};

// Recomputes `valid` from count and confidence (after editing a map by hand, or on load).
void UpdateValidity(ElevationMap* map, int min_points, double min_confidence);

}  // namespace autodig::perception
