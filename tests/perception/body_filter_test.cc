// Tests perception/body_filter.h: geometric removal of the machine's own returns.
#include "autodig/perception/body_filter.h"

#include <gtest/gtest.h>

#include <random>

namespace autodig::perception {
namespace {

TEST(Capsule, ContainsPointsWithinRadiusOfTheSegment) {
  Capsule c{{0, 0, 0}, {1, 0, 0}, 0.1};
  EXPECT_TRUE(c.Contains({0.5, 0.09, 0}));
  EXPECT_FALSE(c.Contains({0.5, 0.11, 0}));
  EXPECT_TRUE(c.Contains({1.09, 0, 0}));  // spherical end cap
  EXPECT_FALSE(c.Contains({1.0, 0.08, 0.08}));
  EXPECT_TRUE(c.Contains({-0.05, 0.05, 0.0}));
  Capsule point{{1, 1, 1}, {1, 1, 1}, 0.2};  // degenerate segment = sphere
  EXPECT_TRUE(point.Contains({1.1, 1.1, 1.1}));
  EXPECT_FALSE(point.Contains({1.2, 1.2, 1.0}));
}

TEST(OrientedBox, UsesItsOwnAxes) {
  OrientedBox b;
  b.center = {1, 0, 0};
  b.rotation = Eigen::AngleAxisd(M_PI / 4, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  b.half_extents = {0.5, 0.05, 0.05};
  EXPECT_TRUE(b.Contains({1.3, 0.3, 0.0}));  // along the rotated long axis
  EXPECT_FALSE(b.Contains({1.3, -0.3, 0.0}));
  EXPECT_FALSE(b.Contains({1.0, 0.0, 0.06}));
}

// A cloud taken mid-dig: pile surface points plus returns from a boom/stick/bucket chain above
// it. The filter removes every arm return and keeps every surface return away from the arm.
TEST(FilterBodyPoints, RemovesArmReturnsKeepsSoil) {
  const Eigen::Vector3d boom_foot(0.05, 0, 0), stick_pivot(0.7, 0, 0.2), bucket_pivot(1.0, 0, -0.1),
      tip(1.1, 0, -0.28);
  const std::vector<Capsule> bodies = {
      {boom_foot, stick_pivot, 0.08}, {stick_pivot, bucket_pivot, 0.06}, {bucket_pivot, tip, 0.10}};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  PointCloud cloud;
  int soil = 0, arm = 0;
  for (int k = 0; k < 2000; ++k) {  // soil surface at z = -0.8 over the map
    cloud.emplace_back(float(0.3 + 1.7 * u(rng)), float(-0.9 + 2.3 * u(rng)), -0.8f);
    ++soil;
  }
  for (const Capsule& c : bodies)
    for (int k = 0; k < 300; ++k) {  // returns on the link surfaces
      const double t = u(rng);
      const Eigen::Vector3d axis = (c.b - c.a).normalized();
      Eigen::Vector3d n = axis.unitOrthogonal();
      n = Eigen::AngleAxisd(2 * M_PI * u(rng), axis) * n;
      const Eigen::Vector3d p = c.a + t * (c.b - c.a) + 0.9 * c.radius * n;
      cloud.push_back(p.cast<float>());
      ++arm;
    }
  const PointCloud out = FilterBodyPoints(cloud, bodies);
  // The bucket capsule reaches down to -0.38 m: no soil at -0.8 m is inside any body.
  EXPECT_EQ(int(out.size()), soil);
  for (const auto& p : out) EXPECT_FLOAT_EQ(p.z(), -0.8f);
  EXPECT_GT(arm, 0);
}

}  // namespace
}  // namespace autodig::perception
