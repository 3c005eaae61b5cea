// eval::AnalyzePayloadBlocks: block totals, per-cycle means, paired differences and the
// exhaustive paired bootstrap of the paper's payload study, against hand-computed values.
#include "autodig/eval/payload_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace autodig::eval {
namespace {

TEST(PayloadStudyTest, EnumeratesAllNToTheNResamples) {
  const std::vector<double> m = EnumeratedBootstrapMeans({1, 2, 3, 4});
  ASSERT_EQ(m.size(), 256u);
  EXPECT_DOUBLE_EQ(m.front(), 1.0);
  EXPECT_DOUBLE_EQ(m.back(), 4.0);
  double s = 0;
  for (double v : m) s += v;
  EXPECT_NEAR(s / m.size(), 2.5, 1e-12);  // the bootstrap mean is the sample mean
  // Exactly one resample of each constant tuple, 4 of (1,1,1,2) permutations...
  EXPECT_EQ(std::count(m.begin(), m.end(), 1.0), 1);
  EXPECT_EQ(std::count(m.begin(), m.end(), 1.25), 4);
  EXPECT_EQ(EnumeratedBootstrapMeans({7}).size(), 1u);
}

TEST(PayloadStudyTest, PercentileInterpolatesBetweenRanks) {
  const std::vector<double> v{0, 10, 20, 30, 40};
  EXPECT_DOUBLE_EQ(Percentile(v, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 1.0), 40.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.5), 20.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.125), 5.0);
}

TEST(PayloadStudyTest, PairedBlocksAreTheReplicationUnit) {
  // Four pairs of five-scoop blocks; B misses one cycle in pair 3 (4 completed).
  const std::vector<Block> a{{6, 7, 6, 7, 6}, {7, 7, 7, 7, 7}, {6, 6, 6, 6, 6}, {5, 6, 7, 6, 5}};
  const std::vector<Block> b{{3, 2, 3, 2, 3}, {2, 2, 2, 2, 2}, {3, 3, 3, 3}, {1, 2, 3, 2, 1}};
  const PayloadAnalysis r = AnalyzePayloadBlocks(a, b);
  EXPECT_EQ(r.totals_a, (std::vector<double>{32, 35, 30, 29}));
  EXPECT_EQ(r.totals_b, (std::vector<double>{13, 10, 12, 9}));
  EXPECT_EQ(r.differences, (std::vector<double>{19, 25, 18, 20}));
  EXPECT_DOUBLE_EQ(r.total_a, 126);
  EXPECT_DOUBLE_EQ(r.total_b, 44);
  EXPECT_EQ(r.cycles_a, 20);
  EXPECT_EQ(r.cycles_b, 19);
  EXPECT_DOUBLE_EQ(r.mean_cycle_a, 6.3);
  EXPECT_DOUBLE_EQ(r.mean_cycle_b, 44.0 / 19);
  EXPECT_DOUBLE_EQ(r.mean_difference, 20.5);
  EXPECT_EQ(r.pairs_favoring_a, 4);
  EXPECT_EQ(r.resamples, 256);
  EXPECT_GT(r.interval_lo, 18.0);
  EXPECT_LT(r.interval_lo, r.mean_difference);
  EXPECT_GT(r.interval_hi, r.mean_difference);
  EXPECT_LT(r.interval_hi, 25.0);
  ASSERT_EQ(r.index_mean_b.size(), 5u);
  EXPECT_DOUBLE_EQ(r.index_mean_a[0], 6.0);
  EXPECT_DOUBLE_EQ(r.index_mean_b[4], 2.0);  // pair 3 has no fifth cycle: (3 + 2 + 1) / 3
}

TEST(PayloadStudyTest, MismatchedOrEmptyPairsAreRefused) {
  EXPECT_THROW(AnalyzePayloadBlocks({}, {}), std::invalid_argument);
  EXPECT_THROW(AnalyzePayloadBlocks({{1}}, {{1}, {2}}), std::invalid_argument);
}

TEST(PayloadStudyTest, FigureIsAPngOfItsSize) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "autodig_payload_study_test.png").string();
  const std::vector<Block> a{{6, 7, 6, 7, 6}, {7, 7, 7, 7, 7}, {6, 6, 6, 6, 6}, {5, 6, 7, 6, 5}};
  const std::vector<Block> b{{3, 2, 3, 2, 3}, {2, 2, 2, 2, 2}, {3, 3, 3, 3}, {1, 2, 3, 2, 1}};
  WritePayloadPng(a, b, "act", "fixed", path, "Payload per cycle: test");
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string png = ss.str();
  ASSERT_GT(png.size(), 1000u);
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  auto be32 = [&](std::size_t o) {
    return (int(std::uint8_t(png[o])) << 24) | (int(std::uint8_t(png[o + 1])) << 16) |
           (int(std::uint8_t(png[o + 2])) << 8) | int(std::uint8_t(png[o + 3]));
  };
  EXPECT_EQ(be32(16), kPayloadPngWidth);
  EXPECT_EQ(be32(20), kPayloadPngHeight);
  std::filesystem::remove(path);
  EXPECT_THROW(WritePayloadPng({}, {}, "a", "b", path, "t"), std::invalid_argument);
  EXPECT_FALSE(std::filesystem::exists(path));
}

}  // namespace
}  // namespace autodig::eval
