// `eval mission` (Table IV) and `eval payload --png` end to end: the binary runs as a separate
// process in a temporary folder. The real runs use the scripted motions (no policy needed).
#include <gtest/gtest.h>

#include <cstdint>

#include "cli_harness.h"

namespace autodig::apps::testing {
namespace {

// Width and height of a PNG file (0, 0 if it is not one).
std::pair<int, int> PngSize(const std::string& path) {
  const std::string b = Slurp(path);
  if (b.size() < 24 || b.substr(0, 8) != std::string("\x89PNG\r\n\x1a\n", 8) ||
      b.substr(12, 4) != "IHDR")
    return {0, 0};
  auto be32 = [&](std::size_t o) {
    return (int(std::uint8_t(b[o])) << 24) | (int(std::uint8_t(b[o + 1])) << 16) |
           (int(std::uint8_t(b[o + 2])) << 8) | int(std::uint8_t(b[o + 3]));
  };
  return {be32(16), be32(20)};
}

// One run of one scoop with the scripted reference dig: the table, the JSON, the figure; and the
// run is `mission run --seed 1` (the same payload from the same pile).
TEST(CliEvalMissionTest, OneReferenceScoopEndToEnd) {
  TempDir dir;
  const RunResult r = RunCli("eval mission --runs 1 --scoops 1 --dig reference --json " +
                                 (dir / "m.json") + " --png " + (dir / "m.png"),
                             dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("Table IV: 1 runs of 1 scoops, dig reference, motion scripted"),
            std::string::npos)
      << r.out;
  EXPECT_NE(r.out.find("returned"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("1/1 returned"), std::string::npos) << r.out;
  const JsonValue j = ParseJson(Slurp(dir / "m.json"));
  EXPECT_EQ(j["runs"].num, 1.0);
  EXPECT_EQ(j["scoops_completed"].num, 1.0);
  EXPECT_EQ(j["interventions"].num, 0.0);
  ASSERT_EQ(j["run"].arr.size(), 1u);
  const JsonValue& run = j["run"][0];
  EXPECT_EQ(run["seed"].num, 1.0);
  EXPECT_TRUE(run["returned"].b);
  ASSERT_EQ(run["payload_kg"].arr.size(), 1u);
  EXPECT_GT(run["payload_kg"][0].num, 3.0);
  EXPECT_NEAR(run["net_kg"].num, run["payload_kg"][0].num, 1e-9);
  EXPECT_GT(run["duration_s"].num, 10.0);
  EXPECT_EQ(PngSize(dir / "m.png"), std::make_pair(1000, 560));

  const RunResult m = RunCli("mission run --scoops 1 --seed 1 --json " + (dir / "one.json"), dir);
  ASSERT_EQ(m.rc, 0) << m.all();
  const JsonValue one = ParseJson(Slurp(dir / "one.json"));
  EXPECT_DOUBLE_EQ(one["total_kg"].num, run["net_kg"].num);
  EXPECT_DOUBLE_EQ(one["duration_s"].num, run["duration_s"].num);
}

TEST(CliEvalMissionTest, BadOptionsAreClearErrors) {
  TempDir dir;
  RunResult r = RunCli("eval mission --dig shovel", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--dig: expected reference, fixed or act, got 'shovel'"),
            std::string::npos)
      << r.all();
  r = RunCli("eval mission --dig act", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--dig act needs --act-policy"), std::string::npos) << r.all();
  r = RunCli("eval mission --runs 0", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--runs: expected at least 1"), std::string::npos) << r.all();
  r = RunCli("eval mission --scoops 0", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--scoops: expected at least 1"), std::string::npos) << r.all();
  r = RunCli("eval mission --reset bumpy", dir);
  EXPECT_NE(r.rc, 0);
  EXPECT_NE(r.all().find("--reset"), std::string::npos) << r.all();
  r = RunCli("eval mission --help", dir);
  EXPECT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.all().find("--act-policy"), std::string::npos) << r.all();
}

// `eval payload --png`: one pair (two five-scoop blocks), the figure of both methods.
TEST(CliEvalPayloadTest, PngFigureOfBothMethods) {
  TempDir dir;
  const RunResult r = RunCli("eval payload --pairs 1 --png " + (dir / "p.png"), dir);
  ASSERT_EQ(r.rc, 0) << r.all();
  EXPECT_NE(r.out.find("wrote " + (dir / "p.png")), std::string::npos) << r.out;
  EXPECT_EQ(PngSize(dir / "p.png"), std::make_pair(1200, 560));
}

}  // namespace
}  // namespace autodig::apps::testing
