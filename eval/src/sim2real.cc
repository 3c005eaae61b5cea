#include "autodig/eval/sim2real.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "autodig/core/files.h"

namespace autodig::eval {
namespace {

void MeanSd(const std::vector<double>& v, double* mean, double* sd) {
  *mean = *sd = 0.0;
  if (v.empty()) return;
  for (double x : v) *mean += x;
  *mean /= double(v.size());
  if (v.size() < 2) return;
  double ss = 0.0;
  for (double x : v) ss += (x - *mean) * (x - *mean);
  *sd = std::sqrt(ss / double(v.size() - 1));
}

DomainStats Stats(const std::vector<TaskOutcome>& v) {
  DomainStats s;
  std::vector<double> t, e;
  for (const TaskOutcome& o : v) {
    ++s.tasks;
    if (!o.success) continue;
    ++s.completed;
    t.push_back(o.time_s);
    e.push_back(o.terminal_error_m);
  }
  MeanSd(t, &s.time_mean_s, &s.time_sd_s);
  MeanSd(e, &s.error_mean_m, &s.error_sd_m);
  return s;
}

}  // namespace

std::vector<TaskOutcome> ParseTaskOutcomes(const std::string& text, const std::string& name) {
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw std::runtime_error(name + ": not JSON: " + e.what());
  }
  const YAML::Node results = root.IsMap() ? root["results"] : YAML::Node();
  if (!results || !results.IsSequence())
    throw std::runtime_error(name +
                             ": expected an object with a \"results\" array (the --json of "
                             "`autodig eval tracker --tasks` or `autodig-deploy tasks`)");
  std::vector<TaskOutcome> out;
  for (std::size_t i = 0; i < results.size(); ++i) {
    const YAML::Node r = results[i];
    const std::string at = name + ": results[" + std::to_string(i) + "]";
    auto need = [&](const char* key) {
      if (!r.IsMap() || !r[key]) throw std::runtime_error(at + ": missing key '" + key + "'");
      return r[key];
    };
    TaskOutcome o;
    try {
      o.name = need("name").as<std::string>();
      o.success = need("success").as<bool>();
      if (r["ran"] && !r["ran"].as<bool>()) o.success = false;
      const YAML::Node t = need("time_s"), e = need("terminal_error_m");
      o.time_s = t.IsNull() ? NAN : t.as<double>();
      o.terminal_error_m = e.IsNull() ? NAN : e.as<double>();
    } catch (const YAML::Exception& e) {
      throw std::runtime_error(at + ": " + e.what());
    }
    if (o.name.empty()) throw std::runtime_error(at + ": key 'name' is empty");
    out.push_back(o);
  }
  return out;
}

std::vector<TaskOutcome> ReadTaskOutcomes(const std::string& path) {
  return ParseTaskOutcomes(core::ReadFile(path), path);
}

Sim2RealComparison CompareSim2Real(const std::vector<TaskOutcome>& a,
                                   const std::vector<TaskOutcome>& b, const std::string& label_a,
                                   const std::string& label_b) {
  Sim2RealComparison c;
  c.label_a = label_a;
  c.label_b = label_b;
  std::map<std::string, const TaskOutcome*> in_b;
  for (const TaskOutcome& o : b) in_b[o.name] = &o;
  std::vector<TaskOutcome> pa, pb;
  std::vector<double> dt, de;
  for (const TaskOutcome& o : a) {
    auto it = in_b.find(o.name);
    if (it == in_b.end()) {
      c.unpaired.push_back(o.name);
      continue;
    }
    c.pairs.push_back({o.name, o, *it->second});
    pa.push_back(o);
    pb.push_back(*it->second);
    if (o.success && it->second->success) {
      ++c.both_completed;
      dt.push_back(it->second->time_s - o.time_s);
      de.push_back(it->second->terminal_error_m - o.terminal_error_m);
    }
    in_b.erase(it);
  }
  for (const auto& [name, o] : in_b) c.unpaired.push_back(name);
  if (c.pairs.empty()) throw std::invalid_argument("sim2real: no task name is in both files");
  c.a = Stats(pa);
  c.b = Stats(pb);
  double sd = 0.0;
  MeanSd(dt, &c.time_difference_mean_s, &sd);
  MeanSd(de, &c.error_difference_mean_m, &sd);
  return c;
}

std::string FormatSim2Real(const Sim2RealComparison& c) {
  std::string out;
  char b[256];
  std::snprintf(b, sizeof b, "%-6s  %-24s  %-24s\n", "task",
                (c.label_a + ": done, time, dist").c_str(),
                (c.label_b + ": done, time, dist").c_str());
  out += b;
  auto cell = [](const TaskOutcome& o) {
    char s[64];
    std::snprintf(s, sizeof s, "%-4s %6.3f s %6.2f cm", o.success ? "yes" : "NO", o.time_s,
                  100 * o.terminal_error_m);
    return std::string(s);
  };
  for (const Sim2RealPair& p : c.pairs) {
    std::snprintf(b, sizeof b, "%-6s  %-24s  %-24s\n", p.name.c_str(), cell(p.a).c_str(),
                  cell(p.b).c_str());
    out += b;
  }
  auto row = [&](const std::string& label, const DomainStats& s) {
    std::snprintf(b, sizeof b,
                  "%-6s  completed %2d/%-2d  duration %.3f +- %.3f s  terminal %.2f +- %.2f cm\n",
                  label.c_str(), s.completed, s.tasks, s.time_mean_s, s.time_sd_s,
                  100 * s.error_mean_m, 100 * s.error_sd_m);
    out += b;
  };
  out += "\n";
  row(c.label_a, c.a);
  row(c.label_b, c.b);
  std::snprintf(b, sizeof b,
                "paired (%s - %s, %d pairs both completed): duration %+.3f s, terminal %+.2f cm\n",
                c.label_b.c_str(), c.label_a.c_str(), c.both_completed, c.time_difference_mean_s,
                100 * c.error_difference_mean_m);
  out += b;
  out +=
      "paper (real vs sim): 10/10 both; duration 3.061 +- 0.207 vs 2.686 +- 0.204 s (+0.375 s); "
      "terminal 24.21 +- 0.64 vs 24.12 +- 0.30 cm\n";
  if (!c.unpaired.empty()) {
    out += "unpaired:";
    for (const auto& n : c.unpaired) out += " " + n;
    out += "\n";
  }
  return out;
}

namespace {
const cv::Scalar kText(30, 30, 30), kGrid(225, 225, 225), kAxis(90, 90, 90);
void Put(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.45,
         cv::Scalar color = kText) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, color, 1, cv::LINE_AA);
}

// One panel: x = the two domains, y = value, a line per pair; failed tasks drawn hollow.
void Panel(cv::Mat& img, cv::Rect r, const Sim2RealComparison& c, bool distance,
           double threshold_m) {
  std::vector<double> vals;
  for (const auto& p : c.pairs)
    for (const TaskOutcome* o : {&p.a, &p.b}) {
      const double v = distance ? 100 * o->terminal_error_m : o->time_s;
      if (std::isfinite(v)) vals.push_back(v);
    }
  double lo = vals.empty() ? 0 : *std::min_element(vals.begin(), vals.end());
  double hi = vals.empty() ? 1 : *std::max_element(vals.begin(), vals.end());
  if (distance) {  // expanded around the threshold
    lo = std::min(lo, 100 * threshold_m - 2.0);
    hi = std::max(hi, 100 * threshold_m + 1.0);
  }
  const double pad = std::max(0.05 * (hi - lo), distance ? 0.2 : 0.05);
  lo -= pad;
  hi += pad;
  auto py = [&](double v) {
    return int(std::lround(r.y + r.height - (v - lo) / (hi - lo) * r.height));
  };
  const int x0 = r.x + r.width / 4, x1 = r.x + 3 * r.width / 4;
  cv::rectangle(img, r, kAxis, 1);
  const int ticks = 5;
  for (int i = 0; i <= ticks; ++i) {
    const double v = lo + (hi - lo) * i / ticks;
    cv::line(img, {r.x, py(v)}, {r.x + r.width, py(v)}, kGrid, 1);
    char t[32];
    std::snprintf(t, sizeof t, distance ? "%.1f" : "%.2f", v);
    Put(img, t, {r.x - 48, py(v) + 5}, 0.4);
  }
  if (distance) {
    const int y = py(100 * threshold_m);
    for (int x = r.x; x < r.x + r.width; x += 12)
      cv::line(img, {x, y}, {x + 6, y}, cv::Scalar(40, 40, 200), 2);
    char t[48];
    std::snprintf(t, sizeof t, "%.0f-cm threshold", 100 * threshold_m);
    Put(img, t, {r.x + 6, y - 6}, 0.4, cv::Scalar(40, 40, 200));
  }
  const int n = int(c.pairs.size());
  for (int i = 0; i < n; ++i) {
    const auto& p = c.pairs[std::size_t(i)];
    cv::Mat one(1, 1, CV_8U, cv::Scalar(n > 1 ? 255 * i / (n - 1) : 0));
    cv::Mat col;
    cv::applyColorMap(one, col, cv::COLORMAP_VIRIDIS);
    const cv::Vec3b cc = col.at<cv::Vec3b>(0, 0);
    const cv::Scalar color(cc[0] * 0.85, cc[1] * 0.85, cc[2] * 0.85);
    const double va = distance ? 100 * p.a.terminal_error_m : p.a.time_s;
    const double vb = distance ? 100 * p.b.terminal_error_m : p.b.time_s;
    if (!std::isfinite(va) || !std::isfinite(vb)) continue;
    cv::line(img, {x0, py(va)}, {x1, py(vb)}, color, 2, cv::LINE_AA);
    cv::circle(img, {x0, py(va)}, 5, color, p.a.success ? -1 : 2, cv::LINE_AA);
    cv::circle(img, {x1, py(vb)}, 5, color, p.b.success ? -1 : 2, cv::LINE_AA);
    Put(img, p.name, {x1 + 10, py(vb) + 4}, 0.35, color);
  }
  Put(img, c.label_a, {x0 - 14, r.y + r.height + 20}, 0.5);
  Put(img, c.label_b, {x1 - 14, r.y + r.height + 20}, 0.5);
  Put(img, distance ? "terminal distance (cm)" : "tracking duration (s)", {r.x, r.y - 10}, 0.5);
}
}  // namespace

void WriteSim2RealPng(const Sim2RealComparison& c, const std::string& path, double threshold_m) {
  const int W = 900, H = 520;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  char title[160];
  std::snprintf(title, sizeof title, "P01-P10: %s vs %s, %d pairs (hollow: not completed)",
                c.label_a.c_str(), c.label_b.c_str(), int(c.pairs.size()));
  Put(img, title, {20, 28}, 0.6);
  Panel(img, cv::Rect(80, 80, 320, 380), c, false, threshold_m);
  Panel(img, cv::Rect(540, 80, 320, 380), c, true, threshold_m);
  std::vector<uchar> buf;
  if (!cv::imencode(".png", img, buf)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

}  // namespace autodig::eval
