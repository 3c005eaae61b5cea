// Tests perception/elevation_map.h: clipping, cell maximum, confidence, validity, ground, config.
#include "autodig/perception/elevation_map.h"

#include <gtest/gtest.h>

#include <cmath>

#include "autodig/core/config.h"
#include "autodig/core/files.h"
#include "synthetic_pile.h"

namespace autodig::perception {
namespace {

TEST(GridGeometry, DefaultsGiveSeventeenByTwentyThreeCells) {
  const GridGeometry g = ElevationMapConfig{}.Grid();
  EXPECT_EQ(g.nx, 17);
  EXPECT_EQ(g.ny, 23);
  int ix, iy;
  ASSERT_TRUE(g.CellOf(0.35, -0.85, &ix, &iy));
  EXPECT_EQ(ix, 0);
  EXPECT_EQ(iy, 0);
  ASSERT_TRUE(g.CellOf(1.999, 1.399, &ix, &iy));
  EXPECT_EQ(ix, 16);
  EXPECT_EQ(iy, 22);
  EXPECT_FALSE(g.CellOf(0.29, 0.0, &ix, &iy));
  EXPECT_FALSE(g.CellOf(2.01, 0.0, &ix, &iy));
  EXPECT_FALSE(g.CellOf(1.0, 1.41, &ix, &iy));
  EXPECT_FALSE(g.CellOf(std::nan(""), 0.0, &ix, &iy));
  EXPECT_NEAR(g.CellX(0), 0.35, 1e-12);
  EXPECT_NEAR(g.CellY(22), 1.35, 1e-12);
}

TEST(ElevationMapBuilder, ClipsBeforeTheCellMaximum) {
  ElevationMapConfig cfg;
  ElevationMapBuilder b(cfg);
  PointCloud cloud = {{1.05f, 0.05f, -0.80f},
                      {1.06f, 0.06f, -0.79f},
                      {1.07f, 0.07f, -0.81f},
                      // Above the clip (e.g. the boom): must not become the maximum.
                      {1.05f, 0.05f, -0.30f},
                      // Below the clip.
                      {1.05f, 0.05f, -1.20f}};
  const ElevationMap m = b.Build(cloud, 4.5);
  int ix, iy;
  ASSERT_TRUE(m.grid.CellOf(1.05, 0.05, &ix, &iy));
  const int i = m.grid.Index(ix, iy);
  EXPECT_EQ(m.count[i], 3u);
  EXPECT_NEAR(m.surface[i], -0.79, 1e-6);
  EXPECT_TRUE(m.valid[i]);
  EXPECT_DOUBLE_EQ(m.stamp_s, 4.5);
  EXPECT_NEAR(m.Thickness(i), 0.21, 1e-6);
  EXPECT_EQ(m.NumValid(), 1);
  // Untouched cells: no height, invalid, zero thickness.
  EXPECT_TRUE(std::isnan(m.surface[0]));
  EXPECT_EQ(m.Thickness(0), 0.0);
}

TEST(ElevationMapBuilder, ConfidenceFollowsSupportAndSpread) {
  ElevationMapConfig cfg;
  ElevationMapBuilder b(cfg);
  // Cell A: 3 points, identical heights -> support term only.
  // Cell B: 2 points -> invalid by support.
  // Cell C: 4 points with 0.2 m spread -> inconsistent, low confidence.
  PointCloud cloud = {{0.35f, 0.05f, -0.9f},  {0.36f, 0.05f, -0.9f},  {0.37f, 0.05f, -0.9f},
                      {0.55f, 0.05f, -0.9f},  {0.56f, 0.05f, -0.9f},  {0.75f, 0.05f, -0.95f},
                      {0.75f, 0.06f, -0.95f}, {0.76f, 0.05f, -0.75f}, {0.76f, 0.06f, -0.75f}};
  const ElevationMap m = b.Build(cloud);
  int ix, iy;
  m.grid.CellOf(0.35, 0.05, &ix, &iy);
  const int a = m.grid.Index(ix, iy);
  EXPECT_NEAR(m.confidence[a], 1.0 - std::exp(-3.0 / 2.0), 1e-6);
  EXPECT_TRUE(m.valid[a]);
  m.grid.CellOf(0.55, 0.05, &ix, &iy);
  const int bb = m.grid.Index(ix, iy);
  EXPECT_EQ(m.count[bb], 2u);
  EXPECT_FALSE(m.valid[bb]);
  m.grid.CellOf(0.75, 0.05, &ix, &iy);
  const int c = m.grid.Index(ix, iy);
  // std 0.1 m: (1 - e^-2) * exp(-0.5 * (0.1/0.08)^2) = 0.4226
  EXPECT_NEAR(m.confidence[c], (1.0 - std::exp(-2.0)) * std::exp(-0.5 * 1.5625), 1e-5);
  EXPECT_FALSE(m.valid[c]);
  EXPECT_NEAR(m.surface[c], -0.75, 1e-6);
}

TEST(GroundModel, FloorObservationSetsGroundAndThickness) {
  ElevationMapConfig cfg;
  const GridGeometry g = cfg.Grid();
  // Floor seen at -0.98 m over the left half only.
  PointCloud floor;
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny / 2; ++iy)
      for (int k = 0; k < 4; ++k)
        floor.emplace_back(float(g.CellX(ix) + 0.01 * k), float(g.CellY(iy)), -0.98f);
  const GroundModel gm = GroundModel::FromCloud(cfg, floor);
  EXPECT_EQ(gm.NumObserved(), g.nx * (g.ny / 2));
  EXPECT_NEAR(gm.heights()[g.Index(3, 2)], -0.98, 1e-6);
  EXPECT_DOUBLE_EQ(gm.heights()[g.Index(3, g.ny - 1)], -1.0);  // default floor

  ElevationMapBuilder b(cfg, gm);
  PointCloud soil;
  for (int k = 0; k < 5; ++k) {
    soil.emplace_back(float(g.CellX(3)), float(g.CellY(2)), -0.70f);
    soil.emplace_back(float(g.CellX(3)), float(g.CellY(g.ny - 1)), -0.70f);
    soil.emplace_back(float(g.CellX(5)), float(g.CellY(2)), -0.99f);  // below ground
  }
  const ElevationMap m = b.Build(soil);
  EXPECT_NEAR(m.Thickness(3, 2), 0.28, 1e-6);
  EXPECT_NEAR(m.Thickness(3, g.ny - 1), 0.30, 1e-6);
  EXPECT_EQ(m.Thickness(5, 2), 0.0);  // clamped at zero
}

// The map of a noisy synthetic pile matches the terrain truth within the noise model.
TEST(ElevationMapBuilder, SyntheticPileMatchesTruth) {
  ElevationMapConfig cfg;
  const GridGeometry g = cfg.Grid();
  testing::PileSpec pile;
  testing::ScanNoise noise;
  noise.spike_prob = 0.0;
  std::mt19937_64 rng(7);
  const ElevationMap m = ElevationMapBuilder(cfg).Build(testing::SampleCloud(pile, g, noise, rng));
  double max_err = 0.0, sum_err = 0.0;
  int n = 0;
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy) {
      if (!m.Valid(ix, iy)) continue;
      // Truth: the highest point of the surface inside the cell (the map keeps the maximum),
      // evaluated on a fine lattice.
      double truth = -1e9;
      for (int a = 0; a <= 10; ++a)
        for (int c = 0; c <= 10; ++c)
          truth = std::max(truth, pile.SurfaceZ(g.x_min + (ix + a / 10.0) * g.cell,
                                                g.y_min + (iy + c / 10.0) * g.cell));
      truth = std::max(truth, cfg.z_min);
      const double err = m.Surface(ix, iy) - truth;
      max_err = std::max(max_err, std::abs(err));
      sum_err += std::abs(err);
      ++n;
    }
  EXPECT_GT(n, g.size() * 8 / 10);
  // Measured: max 0.041 m, mean 0.012 m for sigma 0.01 m (the max of ~8 noisy samples sits
  // +1..2 sigma high; sparse samples miss the cell's true top on steep faces).
  EXPECT_LT(max_err, 0.06);
  EXPECT_LT(sum_err / n, 0.02);
  std::printf("synthetic pile: %d valid cells, max |err| %.4f m, mean |err| %.4f m\n", n, max_err,
              sum_err / n);
}

TEST(ElevationMapConfig, ShippedYamlEqualsDefaults) {
  const ElevationMapConfig c =
      LoadElevationMapConfig(core::AssetPath("perception/elevation_map.yaml"));
  EXPECT_EQ(core::ConfigToYaml(c), core::ConfigToYaml(ElevationMapConfig{}));
}

TEST(ElevationMapConfig, RejectsBadValuesNamingTheKey) {
  try {
    core::LoadConfigFromString<ElevationMapConfig>("min_confidence: 1.5\n", "map.yaml");
    FAIL() << "no error";
  } catch (const core::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("map.yaml"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("min_confidence"), std::string::npos);
  }
  EXPECT_THROW(core::LoadConfigFromString<ElevationMapConfig>("cell_size: 0.1\n"),
               core::ConfigError);
  ElevationMapConfig bad;
  bad.x_max = 0.2;
  EXPECT_THROW(bad.Check(), std::invalid_argument);
  EXPECT_THROW(ElevationMapBuilder{bad}, std::invalid_argument);
}

}  // namespace
}  // namespace autodig::perception
