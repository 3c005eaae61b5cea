// eval::RunMissionStudy and Table IV from hand-made mission reports: per-run rows (scoops
// completed, payload mean +- SD, net mass, duration, interventions, status), the aggregate over
// runs, the index-wise means, the table's text and the per-scoop figure's PNG.
#include "autodig/eval/mission_study.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace autodig::eval {
namespace {

mission::ScoopReport Scoop(int index, double payload, double duration_s) {
  mission::ScoopReport s;
  s.index = index;
  s.ok = true;
  s.payload_kg = payload;
  s.duration_s = duration_s;
  return s;
}

// A report as the scheduler makes it: completed scoops with `payloads`, then optionally one
// failed scoop (the run stops there).
mission::MissionReport Report(const std::vector<double>& payloads, int scoops,
                              const std::string& failed_stage = "", const std::string& why = "") {
  mission::MissionReport rep;
  int i = 1;
  for (double p : payloads) {
    rep.scoops.push_back(Scoop(i++, p, 40.0));
    rep.total_kg += p;
    rep.duration_s += 40.0;
  }
  if (!failed_stage.empty()) {
    mission::ScoopReport s;
    s.index = i;
    s.ok = false;
    s.failed_stage = failed_stage;
    s.error = why;
    s.duration_s = 10.0;
    rep.duration_s += 10.0;
    rep.scoops.push_back(s);
    rep.error = "scoop " + std::to_string(i) + ": " + why;
  }
  rep.ok = failed_stage.empty() && int(payloads.size()) == scoops;
  return rep;
}

TEST(MissionStudyTest, RowOfACompletedRun) {
  const MissionRunRow r = SummarizeMissionRun(1, 1, 5, Report({6, 7, 6, 7, 6}, 5));
  EXPECT_EQ(r.scoops_completed, 5);
  EXPECT_EQ(r.payloads_kg, (std::vector<double>{6, 7, 6, 7, 6}));
  EXPECT_DOUBLE_EQ(r.payload_mean_kg, 6.4);
  // Sample SD: squared deviations 3 x 0.16 + 2 x 0.36 = 1.2, over n - 1 = 4.
  EXPECT_NEAR(r.payload_sd_kg, std::sqrt(0.3), 1e-12);
  EXPECT_DOUBLE_EQ(r.net_kg, 32.0);
  EXPECT_DOUBLE_EQ(r.duration_s, 200.0);
  EXPECT_DOUBLE_EQ(r.duration_per_scoop_s, 40.0);
  EXPECT_EQ(r.interventions, 0);
  EXPECT_TRUE(r.failed.empty());
  EXPECT_TRUE(r.returned);
  EXPECT_EQ(r.status, "returned");
}

TEST(MissionStudyTest, AFailedStageIsOneInterventionAndStopsTheRun) {
  const MissionRunRow r =
      SummarizeMissionRun(2, 2, 5, Report({5, 6, 7}, 5, "dig", "fixed dig: stage curl timed out"));
  EXPECT_EQ(r.scoops_completed, 3);
  EXPECT_DOUBLE_EQ(r.payload_mean_kg, 6.0);
  EXPECT_DOUBLE_EQ(r.payload_sd_kg, 1.0);
  EXPECT_DOUBLE_EQ(r.net_kg, 18.0);
  EXPECT_DOUBLE_EQ(r.duration_s, 130.0);
  EXPECT_DOUBLE_EQ(r.duration_per_scoop_s, 130.0 / 3);
  EXPECT_EQ(r.interventions, 1);
  ASSERT_EQ(r.failed.size(), 1u);
  EXPECT_EQ(r.failed[0], "scoop 4 dig: fixed dig: stage curl timed out");
  EXPECT_FALSE(r.returned);
  EXPECT_EQ(r.status, "stopped at scoop 4 (dig)");

  // A selection that found nothing on the first scoop: no payload, no mean, one intervention.
  const MissionRunRow s = SummarizeMissionRun(
      3, 3, 5, Report({}, 5, "select", "select: no confirmed target within the selection time"));
  EXPECT_EQ(s.scoops_completed, 0);
  EXPECT_TRUE(std::isnan(s.payload_mean_kg));
  EXPECT_TRUE(std::isnan(s.payload_sd_kg));
  EXPECT_TRUE(std::isnan(s.duration_per_scoop_s));
  EXPECT_EQ(s.interventions, 1);
  EXPECT_EQ(s.status, "stopped at scoop 1 (select)");

  // A report that ended short without a failed scoop still counts (and says so).
  mission::MissionReport short_rep = Report({6}, 5);
  short_rep.error = "aborted";
  const MissionRunRow t = SummarizeMissionRun(4, 4, 5, short_rep);
  EXPECT_EQ(t.interventions, 1);
  EXPECT_FALSE(t.returned);
  EXPECT_EQ(t.status, "stopped after 1 scoops");
}

TEST(MissionStudyTest, AggregateOverRunsAndIndexWiseMeans) {
  const MissionStudy st = SummarizeMissionStudy(
      {Report({6, 7, 6, 7, 6}, 5), Report({5, 6, 7}, 5, "transport", "carry: timed out"),
       Report({7, 7, 7, 7, 7}, 5)},
      5, 1);
  ASSERT_EQ(st.rows.size(), 3u);
  EXPECT_EQ(st.rows[1].seed, 2u);
  EXPECT_EQ(st.rows[2].run, 3);
  EXPECT_EQ(st.scoops_completed, 13);
  EXPECT_DOUBLE_EQ(st.total_kg, 32 + 18 + 35);
  // Every completed scoop: mean 85 / 13; SD from the 13 values.
  const std::vector<double> all{6, 7, 6, 7, 6, 5, 6, 7, 7, 7, 7, 7, 7};
  double m = 85.0 / 13, ss = 0;
  for (double v : all) ss += (v - m) * (v - m);
  EXPECT_NEAR(st.payload_mean_kg, m, 1e-12);
  EXPECT_NEAR(st.payload_sd_kg, std::sqrt(ss / 12), 1e-12);
  // Net mass per run: 32, 18, 35 -> mean 28.33, SD sqrt(((3.67)^2 + (10.33)^2 + (6.67)^2) / 2).
  EXPECT_NEAR(st.run_mean_kg, 85.0 / 3, 1e-12);
  const double d1 = 32 - 85.0 / 3, d2 = 18 - 85.0 / 3, d3 = 35 - 85.0 / 3;
  EXPECT_NEAR(st.run_sd_kg, std::sqrt((d1 * d1 + d2 * d2 + d3 * d3) / 2), 1e-12);
  // Duration per scoop: (200 + 130 + 200) s over 13 scoops; runs 40 .. 43.3 s.
  EXPECT_NEAR(st.duration_per_scoop_s, 530.0 / 13, 1e-12);
  EXPECT_DOUBLE_EQ(st.duration_per_scoop_min_s, 40.0);
  EXPECT_NEAR(st.duration_per_scoop_max_s, 130.0 / 3, 1e-12);
  // Scoop k over the runs that completed it (the failed run ends after scoop 3).
  ASSERT_EQ(st.index_mean_kg.size(), 5u);
  EXPECT_DOUBLE_EQ(st.index_mean_kg[0], 6.0);
  EXPECT_DOUBLE_EQ(st.index_mean_kg[2], 20.0 / 3);
  EXPECT_DOUBLE_EQ(st.index_mean_kg[3], 7.0);
  EXPECT_EQ(st.interventions, 1);
  EXPECT_EQ(st.runs_returned, 2);
}

TEST(MissionStudyTest, RunsEachSeedThroughTheRunnerAndPrintsTheTable) {
  std::vector<std::pair<int, std::uint64_t>> calls;
  std::vector<int> seen;
  MissionStudyConfig cfg;
  cfg.runs = 3;
  cfg.scoops = 5;
  cfg.dig = "fixed";
  const MissionStudy st = RunMissionStudy(
      cfg,
      [&](int run, std::uint64_t seed) {
        calls.emplace_back(run, seed);
        return run == 2 ? Report({4, 5}, 5, "approach", "approach (scripted): cycle cap")
                        : Report({6, 6, 6, 6, 6}, 5);
      },
      [&](const MissionRunRow& r) { seen.push_back(r.run); });
  EXPECT_EQ(calls, (std::vector<std::pair<int, std::uint64_t>>{{1, 1}, {2, 2}, {3, 3}}));
  EXPECT_EQ(seen, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(st.dig, "fixed");
  EXPECT_EQ(st.reports.size(), 3u);
  const std::string t = FormatMissionTable(st);
  EXPECT_NE(t.find("Table IV: 3 runs of 5 scoops, dig fixed"), std::string::npos) << t;
  EXPECT_NE(t.find("S1"), std::string::npos) << t;
  EXPECT_NE(t.find("5/5"), std::string::npos) << t;
  EXPECT_NE(t.find("2/5"), std::string::npos) << t;
  EXPECT_NE(t.find("6.00 +- 0.00"), std::string::npos) << t;
  EXPECT_NE(t.find("4.50 +- 0.71"), std::string::npos) << t;
  EXPECT_NE(t.find("stopped at scoop 3 (approach)"), std::string::npos) << t;
  EXPECT_NE(t.find("intervention S2: scoop 3 approach: approach (scripted): cycle cap"),
            std::string::npos)
      << t;
  EXPECT_NE(t.find("2/3 returned"), std::string::npos) << t;
  EXPECT_NE(t.find("(n = 12 scoops)"), std::string::npos) << t;

  const auto none = [](int, std::uint64_t) { return mission::MissionReport{}; };
  cfg.runs = 0;
  EXPECT_THROW(RunMissionStudy(cfg, none), std::invalid_argument);
  cfg.runs = 1;
  cfg.scoops = 0;
  EXPECT_THROW(RunMissionStudy(cfg, none), std::invalid_argument);
}

// PNG signature and IHDR size.
void ExpectPng(const std::string& path, int width, int height) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string b = ss.str();
  ASSERT_GT(b.size(), 1000u);
  EXPECT_EQ(b.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  EXPECT_EQ(b.substr(12, 4), "IHDR");
  auto be32 = [&](std::size_t o) {
    return (int(std::uint8_t(b[o])) << 24) | (int(std::uint8_t(b[o + 1])) << 16) |
           (int(std::uint8_t(b[o + 2])) << 8) | int(std::uint8_t(b[o + 3]));
  };
  EXPECT_EQ(be32(16), width);
  EXPECT_EQ(be32(20), height);
}

TEST(MissionStudyTest, PerScoopFigureIsAPngOfItsSize) {
  const std::string path =
      (std::filesystem::temp_directory_path() / "autodig_mission_study_test.png").string();
  const MissionStudy st = SummarizeMissionStudy(
      {Report({6, 7, 6, 7, 6}, 5), Report({5, 6}, 5, "dump", "x"), Report({7, 6.5, 7, 6, 6.2}, 5)},
      5);
  WriteMissionPng(st, path, "Per-scoop payload: test");
  ExpectPng(path, kMissionPngWidth, kMissionPngHeight);
  // One scoop per run and a run without any: still a figure.
  WriteMissionPng(SummarizeMissionStudy({Report({6}, 1), Report({}, 1, "select", "none")}, 1), path,
                  "one scoop");
  ExpectPng(path, kMissionPngWidth, kMissionPngHeight);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace autodig::eval
