// Tests eval/sim2real.h: reading both result formats, pairing, statistics, table and figure.
#include "autodig/eval/sim2real.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>

namespace autodig::eval {
namespace {

// As `eval tracker --tasks --json` writes it.
const char* kSim = R"({"policy": "p.bin", "success_rate": 1, "results": [
  {"name": "P01", "mode": "approach", "success": true, "time_s": 2.5, "terminal_error_m": 0.24},
  {"name": "P02", "mode": "approach", "success": true, "time_s": 2.9, "terminal_error_m": 0.245},
  {"name": "P03", "mode": "transport", "success": false, "time_s": 20, "terminal_error_m": 0.6}]})";
// As `autodig-deploy tasks --json` writes it (extra keys, a task that did not run).
const char* kReal = R"({"command": "tasks", "results": [
  {"name": "P02", "mode": "approach", "positioned": true, "ran": true, "success": true,
   "time_s": 3.4, "steps": 68, "terminal_error_m": 0.243, "joint_error_rad": [0, 0, 0, 0]},
  {"name": "P01", "ran": true, "success": true, "time_s": 3.0, "terminal_error_m": 0.248},
  {"name": "P03", "ran": false, "success": true, "time_s": null, "terminal_error_m": null},
  {"name": "P09", "ran": true, "success": true, "time_s": 1, "terminal_error_m": 0.1}]})";

TEST(Sim2RealTest, PairsByNameAndComputesThePapersStatistics) {
  const auto a = ParseTaskOutcomes(kSim, "sim.json");
  const auto b = ParseTaskOutcomes(kReal, "real.json");
  ASSERT_EQ(a.size(), 3u);
  ASSERT_EQ(b.size(), 4u);
  EXPECT_FALSE(b[2].success);  // did not run
  const Sim2RealComparison c = CompareSim2Real(a, b);
  ASSERT_EQ(c.pairs.size(), 3u);
  EXPECT_EQ(c.pairs[0].name, "P01");
  EXPECT_DOUBLE_EQ(c.pairs[0].b.time_s, 3.0);
  ASSERT_EQ(c.unpaired.size(), 1u);
  EXPECT_EQ(c.unpaired[0], "P09");
  EXPECT_EQ(c.a.completed, 2);
  EXPECT_EQ(c.b.completed, 2);
  EXPECT_EQ(c.both_completed, 2);
  EXPECT_NEAR(c.a.time_mean_s, 2.7, 1e-12);
  EXPECT_NEAR(c.a.time_sd_s, std::sqrt(0.08), 1e-12);  // sample SD of 2.5, 2.9
  EXPECT_NEAR(c.b.error_mean_m, 0.2455, 1e-12);
  // (3.0 - 2.5 + 3.4 - 2.9) / 2 and (0.248 - 0.24 + 0.243 - 0.245) / 2.
  EXPECT_NEAR(c.time_difference_mean_s, 0.5, 1e-12);
  EXPECT_NEAR(c.error_difference_mean_m, 0.003, 1e-12);
  const std::string table = FormatSim2Real(c);
  EXPECT_NE(table.find("completed  2/3"), std::string::npos) << table;
  EXPECT_NE(table.find("+0.500 s"), std::string::npos) << table;
}

TEST(Sim2RealTest, WritesAFigure) {
  const Sim2RealComparison c =
      CompareSim2Real(ParseTaskOutcomes(kSim, "a"), ParseTaskOutcomes(kReal, "b"), "sim", "emu");
  const auto path = std::filesystem::temp_directory_path() / "autodig_sim2real_test.png";
  WriteSim2RealPng(c, path.string());
  const cv::Mat img = cv::imread(path.string());
  ASSERT_FALSE(img.empty());
  EXPECT_EQ(img.cols, 900);
  std::filesystem::remove(path);
}

TEST(Sim2RealTest, BadInputNamesTheFileAndKey) {
  try {
    ParseTaskOutcomes(R"({"results": [{"name": "P01", "success": true}]})", "x.json");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x.json: results[0]: missing key 'time_s'"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(ParseTaskOutcomes(R"({"episodes": 3})", "y.json"), std::runtime_error);
  EXPECT_THROW(CompareSim2Real(ParseTaskOutcomes(kSim, "a"), {}), std::invalid_argument);
}

}  // namespace
}  // namespace autodig::eval
