// Synthetic piles for tests: a surface made of Gaussian mounds (or depressions) on a flat floor,
// sampled into LiDAR-like clouds (per-cell point support, range noise, occluded cells, spikes).
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "autodig/perception/elevation_map.h"

namespace autodig::perception::testing {

struct Mound {
  double x = 1.1, y = 0.2;  // centre [m]
  double height = 0.4;      // peak [m]; negative for a depression
  double sigma = 0.35;      // [m]
};

struct PileSpec {
  double floor_z = -1.0;
  std::vector<Mound> mounds{Mound{}};
  // Soil cannot go below the floor.
  double SurfaceZ(double x, double y) const {
    double z = 0.0;
    for (const Mound& m : mounds) {
      const double r2 = (x - m.x) * (x - m.x) + (y - m.y) * (y - m.y);
      z += m.height * std::exp(-0.5 * r2 / (m.sigma * m.sigma));
    }
    return floor_z + std::max(0.0, z);
  }
};

struct ScanNoise {
  double points_per_cell = 8.0;  // Poisson mean per 10-cm cell
  double range_sigma_m = 0.01;   // Gaussian noise on Z
  double cell_dropout = 0.03;    // probability a cell gets no return (occlusion)
  double spike_prob = 0.002;     // per point: a spurious return 0.05-0.15 m above the surface
};

// One scan of the surface over `grid` (plus nothing outside it).
inline PointCloud SampleCloud(const PileSpec& pile, const GridGeometry& grid,
                              const ScanNoise& noise, std::mt19937_64& rng) {
  std::poisson_distribution<int> npts(noise.points_per_cell);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> n(0.0, noise.range_sigma_m);
  PointCloud cloud;
  for (int ix = 0; ix < grid.nx; ++ix)
    for (int iy = 0; iy < grid.ny; ++iy) {
      if (u(rng) < noise.cell_dropout) continue;
      const int k = npts(rng);
      for (int p = 0; p < k; ++p) {
        const double x = grid.x_min + (ix + u(rng)) * grid.cell;
        const double y = grid.y_min + (iy + u(rng)) * grid.cell;
        double z = pile.SurfaceZ(x, y) + n(rng);
        if (u(rng) < noise.spike_prob) z += 0.05 + 0.10 * u(rng);
        cloud.emplace_back(float(x), float(y), float(z));
      }
    }
  return cloud;
}

// A noiseless hand-made map: every cell valid with `count` points and `confidence`, surface from
// `z(x, y)` at the cell centre, ground at `ground_z`.
template <class F>
ElevationMap MakeMap(const GridGeometry& grid, F z, double ground_z = -1.0,
                     std::uint32_t count = 10, double confidence = 0.95) {
  ElevationMap m = ElevationMap::Empty(grid, ground_z);
  for (int ix = 0; ix < grid.nx; ++ix)
    for (int iy = 0; iy < grid.ny; ++iy) {
      const int i = grid.Index(ix, iy);
      m.surface[i] = z(grid.CellX(ix), grid.CellY(iy));
      m.count[i] = count;
      m.confidence[i] = confidence;
      m.valid[i] = 1;
    }
  return m;
}

}  // namespace autodig::perception::testing
