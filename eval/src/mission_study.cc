#include "autodig/eval/mission_study.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "autodig/eval/tracker_protocols.h"
#include "plot.h"

namespace autodig::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// The paper's Table IV and per-scoop figure (real machine, ACT + RL Tracker).
constexpr double kPaperProfessionalKg = 6.95, kPaperTeleoperationKg = 5.15;

std::string Fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}

// "6.32 +- 0.33", "6.32" with one value, "-" with none.
std::string MeanSd(double mean, double sd) {
  if (!std::isfinite(mean)) return "-";
  if (!std::isfinite(sd)) return Fmt("%.2f", mean);
  char b[64];
  std::snprintf(b, sizeof b, "%.2f +- %.2f", mean, sd);
  return b;
}

}  // namespace

MissionRunRow SummarizeMissionRun(int run, std::uint64_t seed, int scoops,
                                  const mission::MissionReport& rep) {
  MissionRunRow row;
  row.run = run;
  row.seed = seed;
  row.scoops = scoops;
  for (const mission::ScoopReport& s : rep.scoops) {
    if (s.ok) {
      row.payloads_kg.push_back(s.payload_kg);
      continue;
    }
    ++row.interventions;
    const std::string stage = s.failed_stage.empty() ? "unknown stage" : s.failed_stage;
    row.failed.push_back("scoop " + std::to_string(s.index) + " " + stage + ": " + s.error);
    if (row.status.empty())
      row.status = "stopped at scoop " + std::to_string(s.index) + " (" + stage + ")";
  }
  row.scoops_completed = int(row.payloads_kg.size());
  row.payload_mean_kg = Mean(row.payloads_kg);
  row.payload_sd_kg = SampleSd(row.payloads_kg);
  row.net_kg = rep.total_kg;
  row.duration_s = rep.duration_s;
  row.duration_per_scoop_s =
      row.scoops_completed ? rep.duration_s / double(row.scoops_completed) : kNaN;
  row.returned = rep.ok && row.interventions == 0 && row.scoops_completed == scoops;
  if (row.returned) {
    row.status = "returned";
  } else if (row.status.empty()) {
    // Not a failed stage the scheduler reported (a report that ended short without one).
    ++row.interventions;
    row.failed.push_back("run: " + (rep.error.empty() ? std::string("ended short") : rep.error));
    row.status = "stopped after " + std::to_string(row.scoops_completed) + " scoops";
  }
  return row;
}

MissionStudy SummarizeMissionStudy(const std::vector<mission::MissionReport>& reports, int scoops,
                                   std::uint64_t first_seed) {
  MissionStudy st;
  st.scoops = scoops;
  st.reports = reports;
  std::vector<double> all, nets, per_scoop;
  double duration = 0;
  for (std::size_t i = 0; i < reports.size(); ++i) {
    MissionRunRow row = SummarizeMissionRun(int(i) + 1, first_seed + i, scoops, reports[i]);
    all.insert(all.end(), row.payloads_kg.begin(), row.payloads_kg.end());
    nets.push_back(row.net_kg);
    if (std::isfinite(row.duration_per_scoop_s)) per_scoop.push_back(row.duration_per_scoop_s);
    duration += row.duration_s;
    st.total_kg += row.net_kg;
    st.scoops_completed += row.scoops_completed;
    st.interventions += row.interventions;
    st.runs_returned += row.returned;
    st.rows.push_back(std::move(row));
  }
  st.payload_mean_kg = Mean(all);
  st.payload_sd_kg = SampleSd(all);
  st.run_mean_kg = Mean(nets);
  st.run_sd_kg = SampleSd(nets);
  st.duration_per_scoop_s = st.scoops_completed ? duration / st.scoops_completed : kNaN;
  st.duration_per_scoop_min_s =
      per_scoop.empty() ? kNaN : *std::min_element(per_scoop.begin(), per_scoop.end());
  st.duration_per_scoop_max_s =
      per_scoop.empty() ? kNaN : *std::max_element(per_scoop.begin(), per_scoop.end());
  // Index-wise means: scoop k of every run that completed it (a run stops at its first
  // failure, so its completed scoops are scoops 1..n).
  for (int k = 0; k < scoops; ++k) {
    std::vector<double> at;
    for (const MissionRunRow& row : st.rows)
      if (std::size_t(k) < row.payloads_kg.size()) at.push_back(row.payloads_kg[std::size_t(k)]);
    st.index_mean_kg.push_back(Mean(at));
  }
  return st;
}

MissionStudy RunMissionStudy(const MissionStudyConfig& c, const MissionRunner& runner,
                             const std::function<void(const MissionRunRow&)>& on_run) {
  if (c.runs < 1) throw std::invalid_argument("mission study: --runs: expected at least 1");
  if (c.scoops < 1) throw std::invalid_argument("mission study: --scoops: expected at least 1");
  if (!runner) throw std::invalid_argument("mission study: no mission runner");
  std::vector<mission::MissionReport> reports;
  for (int i = 1; i <= c.runs; ++i) {
    const std::uint64_t seed = c.first_seed + std::uint64_t(i - 1);
    reports.push_back(runner(i, seed));
    if (on_run) on_run(SummarizeMissionRun(i, seed, c.scoops, reports.back()));
  }
  MissionStudy st = SummarizeMissionStudy(reports, c.scoops, c.first_seed);
  st.dig = c.dig;
  st.motion = c.motion;
  return st;
}

std::string FormatMissionTable(const MissionStudy& st) {
  std::string out;
  char b[512];
  std::snprintf(b, sizeof b,
                "Table IV: %zu runs of %d scoops, dig %s, motion %s (duration: machine clock, "
                "startup to the last stage)\n",
                st.rows.size(), st.scoops, st.dig.c_str(), st.motion.c_str());
  out += b;
  std::snprintf(b, sizeof b, "%-4s %5s %7s  %-22s %10s %10s %10s %6s  %s\n", "run", "seed",
                "scoops", "payload/scoop [kg]", "net [kg]", "time [s]", "s/scoop", "interv",
                "status");
  out += b;
  for (const MissionRunRow& r : st.rows) {
    std::snprintf(
        b, sizeof b, "S%-3d %5llu %3d/%-3d  %-22s %10.2f %10.2f %10s %6d  %s\n", r.run,
        (unsigned long long)r.seed, r.scoops_completed, r.scoops,
        MeanSd(r.payload_mean_kg, r.payload_sd_kg).c_str(), r.net_kg, r.duration_s,
        std::isfinite(r.duration_per_scoop_s) ? Fmt("%.1f", r.duration_per_scoop_s).c_str() : "-",
        r.interventions, r.status.c_str());
    out += b;
  }
  std::snprintf(
      b, sizeof b, "%-10s %3d/%-3d  %-22s %10.2f %10s %10s %6d  %d/%zu returned\n", "total",
      st.scoops_completed, st.scoops * int(st.rows.size()),
      MeanSd(st.payload_mean_kg, st.payload_sd_kg).c_str(), st.total_kg, "-",
      std::isfinite(st.duration_per_scoop_s) ? Fmt("%.1f", st.duration_per_scoop_s).c_str() : "-",
      st.interventions, st.runs_returned, st.rows.size());
  out += b;
  std::snprintf(
      b, sizeof b,
      "all runs: payload per scoop %s kg (n = %d scoops); net mass per run %s kg (n = "
      "%zu); %s s per scoop",
      MeanSd(st.payload_mean_kg, st.payload_sd_kg).c_str(), st.scoops_completed,
      MeanSd(st.run_mean_kg, st.run_sd_kg).c_str(), st.rows.size(),
      std::isfinite(st.duration_per_scoop_s) ? Fmt("%.1f", st.duration_per_scoop_s).c_str() : "-");
  out += b;
  if (std::isfinite(st.duration_per_scoop_min_s) && st.rows.size() > 1) {
    std::snprintf(b, sizeof b, " (runs %.1f-%.1f)", st.duration_per_scoop_min_s,
                  st.duration_per_scoop_max_s);
    out += b;
  }
  out += "; " + std::to_string(st.interventions) + " interventions\n";
  out += "index-wise mean payload [kg]:";
  for (std::size_t k = 0; k < st.index_mean_kg.size(); ++k) {
    std::snprintf(
        b, sizeof b, "  %zu: %s", k + 1,
        std::isfinite(st.index_mean_kg[k]) ? Fmt("%.2f", st.index_mean_kg[k]).c_str() : "-");
    out += b;
  }
  out += "\n";
  for (const MissionRunRow& r : st.rows)
    for (const std::string& f : r.failed)
      out += "intervention S" + std::to_string(r.run) + ": " + f + "\n";
  out +=
      "paper (real machine, ACT + RL Tracker): S1-S3 5/5 scoops each, 31.75 / 29.90 / 33.10 kg, "
      "204.40 / 235.14 / 193.95 s; 6.32 +- 0.33 kg per scoop (n = 15), 31.58 +- 1.61 kg per run, "
      "38.8-47.0 s per scoop, no interventions\n";
  return out;
}

void WriteMissionPng(const MissionStudy& st, const std::string& path, const std::string& title) {
  const int W = kMissionPngWidth, H = kMissionPngHeight;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  plot::Title(img, title, {20, 30});
  const int n = std::max(1, st.scoops);
  double top = 0;
  for (const MissionRunRow& r : st.rows)
    for (double v : r.payloads_kg) top = std::max(top, v);
  top = plot::NiceTop(std::max(top, kPaperProfessionalKg), 4.0, 4);
  // X: scoop indices 1..n with a tick at each (n = 1: 0..2).
  plot::Axes ax{{90, 80, 560, 400},
                n > 1 ? 1.0 : 0.0,
                n > 1 ? double(n) : 2.0,
                0.0,
                top,
                n > 1 ? std::min(n - 1, 10) : 2};
  ax.Draw(img, "scoop index", "payload per scoop [kg]", 1, 0);
  ax.DashedH(img, kPaperProfessionalKg, plot::SeriesColor(6), 1);
  ax.DashedH(img, kPaperTeleoperationKg, plot::SeriesColor(4), 1);
  for (std::size_t i = 0; i < st.rows.size(); ++i) {
    const MissionRunRow& r = st.rows[i];
    std::vector<double> xs;
    for (std::size_t k = 0; k < r.payloads_kg.size(); ++k) xs.push_back(double(k + 1));
    ax.Line(img, xs, r.payloads_kg, plot::SeriesColor(int(i)), 1);
    ax.Points(img, xs, r.payloads_kg, plot::SeriesColor(int(i)), 2);
  }
  std::vector<double> xs;
  for (std::size_t k = 0; k < st.index_mean_kg.size(); ++k) xs.push_back(double(k + 1));
  ax.Line(img, xs, st.index_mean_kg, plot::kInk, 3);
  ax.Points(img, xs, st.index_mean_kg, plot::kInk, 5);
  // Legend, right of the panel.
  const int lx = 690;
  int ly = 100;
  for (std::size_t i = 0; i < st.rows.size() && i < 12; ++i, ly += 22)
    plot::LegendEntry(img, {lx, ly},
                      "S" + std::to_string(st.rows[i].run) + " (seed " +
                          std::to_string(st.rows[i].seed) + ", " +
                          std::to_string(st.rows[i].scoops_completed) + " scoops)",
                      plot::SeriesColor(int(i)), 1);
  if (st.rows.size() > 12) {
    plot::Text(img, "... " + std::to_string(st.rows.size() - 12) + " more runs", {lx, ly});
    ly += 22;
  }
  plot::LegendEntry(img, {lx, ly}, "index-wise mean", plot::kInk, 3);
  ly += 30;
  plot::LegendEntry(img, {lx, ly}, "paper: professional 6.95 kg", plot::SeriesColor(6), 1, true);
  ly += 22;
  plot::LegendEntry(img, {lx, ly}, "paper: teleoperation 5.15 kg", plot::SeriesColor(4), 1, true);
  ly += 34;
  plot::Text(img,
             "all: " + MeanSd(st.payload_mean_kg, st.payload_sd_kg) +
                 " kg (n = " + std::to_string(st.scoops_completed) + ")",
             {lx, ly});
  plot::Text(img, std::to_string(st.interventions) + " interventions", {lx, ly + 20});
  plot::WritePng(img, path);
}

}  // namespace autodig::eval
