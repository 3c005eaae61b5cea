#include "autodig/training/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "autodig/core/files.h"

namespace autodig::training {

namespace {

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string Steps(double s) {
  if (s >= 1e6) return Fmt("%.2fM", s / 1e6);
  if (s >= 1e3) return Fmt("%.1fk", s / 1e3);
  return Fmt("%.0f", s);
}

}  // namespace

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "--";
  const long t = long(std::lround(s));
  char b[32];
  if (t >= 3600)
    std::snprintf(b, sizeof b, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    std::snprintf(b, sizeof b, "%ldm%02lds", t / 60, t % 60);
  else
    std::snprintf(b, sizeof b, "%lds", t);
  return b;
}

std::string FormatProgress(const TrainProgress& p) {
  std::string s = Steps(double(p.steps)) + "/" + Steps(double(p.total_steps)) + " steps  " +
                  Fmt("%.0f", p.steps_per_s) + " steps/s  ETA " + FormatDuration(p.eta_s) +
                  "  return " + (std::isfinite(p.mean_return) ? Fmt("%.2f", p.mean_return) : "--") +
                  "  success " +
                  (std::isfinite(p.success_rate) ? Fmt("%.0f%%", 100 * p.success_rate) : "--");
  return s;
}

ProgressPrinter::ProgressPrinter(std::FILE* out, int every)
    : ProgressPrinter(out, every, out && ::isatty(::fileno(out))) {}
ProgressPrinter::ProgressPrinter(std::FILE* out, int every, bool tty)
    : out_(out), every_(std::max(1, every)), tty_(tty) {}

void ProgressPrinter::operator()(const TrainProgress& p) {
  if (!out_) return;
  const bool last = p.steps >= p.total_steps;
  if (tty_) {
    constexpr int kWidth = 24;
    const double frac = p.total_steps > 0 ? std::min(1.0, double(p.steps) / p.total_steps) : 1.0;
    const int filled = int(frac * kWidth);
    std::string bar(std::size_t(filled), '#');
    bar += std::string(std::size_t(kWidth - filled), '.');
    std::fprintf(out_, "\r\033[K[%s] %3.0f%%  %s", bar.c_str(), 100 * frac,
                 FormatProgress(p).c_str());
    open_line_ = true;
    if (last) Finish();
  } else if (p.update % every_ == 0 || last || p.update == 1) {
    std::fprintf(out_, "update %lld  %s  kl %.4f  value_loss %.3g  std %.3f\n", p.update,
                 FormatProgress(p).c_str(), p.approx_kl, p.value_loss, p.action_std);
  }
  std::fflush(out_);
}

void ProgressPrinter::Finish() {
  if (tty_ && open_line_) {
    std::fputc('\n', out_);
    std::fflush(out_);
  }
  open_line_ = false;
}

std::string ProgressCsv(const std::vector<TrainProgress>& h) {
  std::string s =
      "update,steps,elapsed_s,steps_per_s,mean_return,success_rate,mean_episode_length,episodes,"
      "policy_loss,value_loss,entropy,approx_kl,clip_fraction,grad_norm,action_std,rollout_s,"
      "update_s,learner_samples_per_s\n";
  char b[512];
  for (const auto& p : h) {
    std::snprintf(b, sizeof b,
                  "%lld,%lld,%.3f,%.1f,%.6g,%.6g,%.6g,%lld,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.4f,"
                  "%.4f,%.1f\n",
                  p.update, p.steps, p.elapsed_s, p.steps_per_s, p.mean_return, p.success_rate,
                  p.mean_episode_length, p.episodes, p.policy_loss, p.value_loss, p.entropy,
                  p.approx_kl, p.clip_fraction, p.grad_norm, p.action_std, p.rollout_s, p.update_s,
                  p.learner_samples_per_s);
    s += b;
  }
  return s;
}

void WriteProgressCsv(const std::string& path, const std::vector<TrainProgress>& h) {
  core::WriteFileAtomic(path, ProgressCsv(h));
}

std::vector<TrainProgress> ReadProgressCsv(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open file");
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty (expected a header)");
  auto split = [](const std::string& l) {
    std::vector<std::string> out;
    std::stringstream ss(l);
    std::string f;
    while (std::getline(ss, f, ',')) out.push_back(f);
    return out;
  };
  const std::vector<std::string> head = split(line);
  auto col = [&](const char* name) {
    for (std::size_t i = 0; i < head.size(); ++i)
      if (head[i] == name) return int(i);
    throw std::runtime_error(path + ": no column '" + name + "' in the header");
  };
  const int c_update = col("update"), c_steps = col("steps"), c_ret = col("mean_return"),
            c_succ = col("success_rate"), c_elapsed = col("elapsed_s");
  std::vector<TrainProgress> h;
  int row = 1;
  while (std::getline(in, line)) {
    ++row;
    if (line.empty()) continue;
    const std::vector<std::string> f = split(line);
    if (f.size() != head.size())
      throw std::runtime_error(path + ":" + std::to_string(row) + ": expected " +
                               std::to_string(head.size()) + " fields, got " +
                               std::to_string(f.size()));
    try {
      TrainProgress p;
      p.update = std::stoll(f[std::size_t(c_update)]);
      p.steps = std::stoll(f[std::size_t(c_steps)]);
      p.elapsed_s = std::stod(f[std::size_t(c_elapsed)]);
      p.mean_return = std::stod(f[std::size_t(c_ret)]);
      p.success_rate = std::stod(f[std::size_t(c_succ)]);
      h.push_back(p);
    } catch (const std::logic_error&) {
      throw std::runtime_error(path + ":" + std::to_string(row) + ": expected numbers");
    }
  }
  for (auto& p : h) p.total_steps = h.empty() ? 0 : h.back().steps;
  return h;
}

namespace {

// "Nice" tick step for a range (1, 2 or 5 × 10^k).
double TickStep(double range, int target) {
  const double raw = range / std::max(1, target);
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

std::string TickLabel(double v, double step) {
  if (std::abs(v) < 1e-12 * std::max(1.0, step)) return "0";
  if (step >= 1) return Fmt("%.0f", v);
  if (step >= 0.1) return Fmt("%.1f", v);
  return Fmt("%.2f", v);
}

// One panel: the line ys(xs), and where band_lo/band_hi are given (same length as xs) a light
// band between them drawn first (the seeds' range around their mean).
void Panel(cv::Mat& img, cv::Rect area, const std::vector<double>& xs,
           const std::vector<double>& ys, const std::string& label, cv::Scalar color,
           double fixed_lo, double fixed_hi, double x_max, const std::vector<double>& band_lo = {},
           const std::vector<double>& band_hi = {}) {
  const cv::Scalar kAxis(60, 60, 60), kGrid(225, 225, 225), kText(40, 40, 40);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  const int left = 70, right = 20, top = 30, bottom = 45;
  cv::Rect plot(area.x + left, area.y + top, area.width - left - right, area.height - top - bottom);
  double lo = fixed_lo, hi = fixed_hi;
  if (!(hi > lo)) {
    lo = std::numeric_limits<double>::infinity();
    hi = -lo;
    for (const auto* v : {&ys, &band_lo, &band_hi})
      for (double y : *v)
        if (std::isfinite(y)) {
          lo = std::min(lo, y);
          hi = std::max(hi, y);
        }
    if (!std::isfinite(lo)) lo = 0, hi = 1;
    if (hi - lo < 1e-9) lo -= 0.5, hi += 0.5;
    const double pad = 0.05 * (hi - lo);
    lo -= pad;
    hi += pad;
  }
  const double ystep = TickStep(hi - lo, 5);
  const double xstep = TickStep(x_max, 5);
  auto px = [&](double x) { return plot.x + int(std::lround(x / x_max * plot.width)); };
  auto py = [&](double y) {
    return plot.y + plot.height - int(std::lround((y - lo) / (hi - lo) * plot.height));
  };
  for (double y = std::ceil(lo / ystep) * ystep; y <= hi + 1e-9; y += ystep) {
    cv::line(img, {plot.x, py(y)}, {plot.x + plot.width, py(y)}, kGrid, 1);
    std::string t = TickLabel(y, ystep);
    int base = 0;
    cv::Size sz = cv::getTextSize(t, font, 0.45, 1, &base);
    cv::putText(img, t, {plot.x - 8 - sz.width, py(y) + sz.height / 2}, font, 0.45, kText, 1,
                cv::LINE_AA);
  }
  for (double x = 0; x <= x_max + 1e-9; x += xstep) {
    cv::line(img, {px(x), plot.y}, {px(x), plot.y + plot.height}, kGrid, 1);
    std::string t = Steps(x);
    int base = 0;
    cv::Size sz = cv::getTextSize(t, font, 0.45, 1, &base);
    cv::putText(img, t, {px(x) - sz.width / 2, plot.y + plot.height + 20}, font, 0.45, kText, 1,
                cv::LINE_AA);
  }
  if (band_lo.size() == xs.size() && band_hi.size() == xs.size() && xs.size() >= 2) {
    std::vector<cv::Point> poly;
    for (std::size_t i = 0; i < xs.size(); ++i)
      if (std::isfinite(band_hi[i]))
        poly.emplace_back(px(xs[i]), py(std::clamp(band_hi[i], lo, hi)));
    for (std::size_t i = xs.size(); i-- > 0;)
      if (std::isfinite(band_lo[i]))
        poly.emplace_back(px(xs[i]), py(std::clamp(band_lo[i], lo, hi)));
    const cv::Scalar light(255 - (255 - color[0]) / 4, 255 - (255 - color[1]) / 4,
                           255 - (255 - color[2]) / 4);
    if (poly.size() >= 3) cv::fillPoly(img, std::vector<std::vector<cv::Point>>{poly}, light);
  }
  cv::rectangle(img, plot, kAxis, 1);
  cv::putText(img, label, {plot.x, area.y + 20}, font, 0.55, kText, 1, cv::LINE_AA);
  std::vector<cv::Point> pts;
  auto flush = [&] {
    if (pts.size() >= 2) cv::polylines(img, pts, false, color, 2, cv::LINE_AA);
    if (pts.size() == 1) cv::circle(img, pts[0], 3, color, cv::FILLED, cv::LINE_AA);
    pts.clear();
  };
  for (std::size_t i = 0; i < xs.size(); ++i) {
    if (!std::isfinite(ys[i])) {
      flush();
      continue;
    }
    const double y = std::clamp(ys[i], lo, hi);
    pts.emplace_back(px(xs[i]), py(y));
  }
  flush();
}

}  // namespace

void WriteLearningCurvePng(const std::string& path, const std::vector<TrainProgress>& h,
                           const std::string& title) {
  const int W = 900, H = 640;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  std::vector<double> xs, ret, succ;
  double x_max = 1;
  for (const auto& p : h) {
    xs.push_back(double(p.steps));
    ret.push_back(p.mean_return);
    succ.push_back(p.success_rate);
    x_max = std::max({x_max, double(p.steps), double(p.total_steps)});
  }
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(img, title, {20, 30}, font, 0.7, cv::Scalar(20, 20, 20), 2, cv::LINE_AA);
  cv::putText(img, "env steps", {W / 2 - 40, H - 8}, font, 0.5, cv::Scalar(40, 40, 40), 1,
              cv::LINE_AA);
  const int ph = (H - 60) / 2;
  Panel(img, {0, 40, W, ph}, xs, ret, "mean episode return (last rollout)",
        cv::Scalar(180, 100, 30), 0, 0, x_max);
  Panel(img, {0, 40 + ph, W, ph}, xs, succ, "success rate (last rollout)", cv::Scalar(40, 150, 40),
        0.0, 1.0, x_max);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

void WriteSeedCurvesPng(const std::string& path,
                        const std::vector<std::vector<TrainProgress>>& runs,
                        const std::string& title) {
  const int W = 900, H = 640;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  std::size_t n = std::numeric_limits<std::size_t>::max();
  for (const auto& r : runs) n = std::min(n, r.size());
  if (runs.empty()) n = 0;
  std::vector<double> xs, ret[3], succ[3];  // mean, min, max over the runs
  double x_max = 1;
  for (std::size_t i = 0; i < n; ++i) {
    double rs = 0, ss = 0, rlo = 1e300, rhi = -1e300, slo = 1e300, shi = -1e300;
    int rn = 0, sn = 0;
    for (const auto& r : runs) {
      const TrainProgress& p = r[i];
      x_max = std::max({x_max, double(p.steps), double(p.total_steps)});
      if (std::isfinite(p.mean_return)) {
        rs += p.mean_return, ++rn;
        rlo = std::min(rlo, p.mean_return), rhi = std::max(rhi, p.mean_return);
      }
      if (std::isfinite(p.success_rate)) {
        ss += p.success_rate, ++sn;
        slo = std::min(slo, p.success_rate), shi = std::max(shi, p.success_rate);
      }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    xs.push_back(double(runs[0][i].steps));
    ret[0].push_back(rn ? rs / rn : nan);
    ret[1].push_back(rn ? rlo : nan);
    ret[2].push_back(rn ? rhi : nan);
    succ[0].push_back(sn ? ss / sn : nan);
    succ[1].push_back(sn ? slo : nan);
    succ[2].push_back(sn ? shi : nan);
  }
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  cv::putText(img, title, {20, 30}, font, 0.7, cv::Scalar(20, 20, 20), 2, cv::LINE_AA);
  cv::putText(img, "env steps", {W / 2 - 40, H - 8}, font, 0.5, cv::Scalar(40, 40, 40), 1,
              cv::LINE_AA);
  const int ph = (H - 60) / 2;
  Panel(img, {0, 40, W, ph}, xs, ret[0],
        "mean episode return: mean of " + std::to_string(runs.size()) + " seeds, band min-max",
        cv::Scalar(180, 100, 30), 0, 0, x_max, ret[1], ret[2]);
  Panel(img, {0, 40 + ph, W, ph}, xs, succ[0], "success rate (last rollout): mean, band min-max",
        cv::Scalar(40, 150, 40), 0.0, 1.0, x_max, succ[1], succ[2]);
  std::vector<unsigned char> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
}

}  // namespace autodig::training
