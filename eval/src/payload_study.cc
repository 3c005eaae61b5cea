#include "autodig/eval/payload_study.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "plot.h"

namespace autodig::eval {

std::vector<double> EnumeratedBootstrapMeans(const std::vector<double>& d) {
  const int n = int(d.size());
  if (n == 0) return {};
  long total = 1;
  for (int i = 0; i < n; ++i) total *= n;
  std::vector<double> means;
  means.reserve(std::size_t(total));
  std::vector<int> idx(n, 0);
  for (long k = 0; k < total; ++k) {
    double s = 0;
    for (int i = 0; i < n; ++i) s += d[std::size_t(idx[i])];
    means.push_back(s / n);
    for (int i = 0; i < n; ++i) {  // next index tuple (odometer)
      if (++idx[i] < n) break;
      idx[i] = 0;
    }
  }
  std::sort(means.begin(), means.end());
  return means;
}

double Percentile(const std::vector<double>& v, double p) {
  if (v.empty()) return std::nan("");
  const double pos = std::clamp(p, 0.0, 1.0) * double(v.size() - 1);
  const std::size_t lo = std::size_t(std::floor(pos));
  const std::size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (pos - double(lo)) * (v[hi] - v[lo]);
}

PayloadAnalysis AnalyzePayloadBlocks(const std::vector<Block>& a, const std::vector<Block>& b,
                                     double interval) {
  if (a.empty() || a.size() != b.size())
    throw std::invalid_argument("payload study: need the same nonzero number of blocks per method");
  if (a.size() > 8)
    throw std::invalid_argument("payload study: at most 8 pairs (n^n bootstrap enumeration)");
  PayloadAnalysis r;
  std::size_t longest = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double ta = std::accumulate(a[i].begin(), a[i].end(), 0.0);
    const double tb = std::accumulate(b[i].begin(), b[i].end(), 0.0);
    r.totals_a.push_back(ta);
    r.totals_b.push_back(tb);
    r.total_a += ta;
    r.total_b += tb;
    r.cycles_a += int(a[i].size());
    r.cycles_b += int(b[i].size());
    r.differences.push_back(ta - tb);
    if (ta > tb) ++r.pairs_favoring_a;
    longest = std::max({longest, a[i].size(), b[i].size()});
  }
  r.mean_cycle_a = r.cycles_a ? r.total_a / r.cycles_a : 0.0;
  r.mean_cycle_b = r.cycles_b ? r.total_b / r.cycles_b : 0.0;
  r.mean_difference =
      std::accumulate(r.differences.begin(), r.differences.end(), 0.0) / r.differences.size();
  const std::vector<double> means = EnumeratedBootstrapMeans(r.differences);
  r.resamples = long(means.size());
  r.interval_lo = Percentile(means, 0.5 * (1.0 - interval));
  r.interval_hi = Percentile(means, 1.0 - 0.5 * (1.0 - interval));
  auto index_means = [&](const std::vector<Block>& blocks, std::vector<double>* out) {
    for (std::size_t k = 0; k < longest; ++k) {
      double s = 0;
      int n = 0;
      for (const Block& bl : blocks)
        if (k < bl.size()) s += bl[k], ++n;
      out->push_back(n ? s / n : std::nan(""));
    }
  };
  index_means(a, &r.index_mean_a);
  index_means(b, &r.index_mean_b);
  return r;
}

void WritePayloadPng(const std::vector<Block>& a, const std::vector<Block>& b,
                     const std::string& name_a, const std::string& name_b, const std::string& path,
                     const std::string& title) {
  const PayloadAnalysis r = AnalyzePayloadBlocks(a, b);
  const int W = kPayloadPngWidth, H = kPayloadPngHeight;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  plot::Title(img, title, {20, 30});
  double top = 0;
  for (const auto* blocks : {&a, &b})
    for (const Block& bl : *blocks)
      for (double v : bl) top = std::max(top, v);
  top = plot::NiceTop(top, 4.0, 4);
  const int n = std::max(1, int(r.index_mean_a.size()));
  const cv::Scalar kMean = plot::kInk, kOther(150, 150, 150);
  auto panel = [&](int x, const std::vector<Block>& blocks, const std::vector<double>& mean,
                   const std::vector<double>& other_mean, const std::string& name) {
    plot::Axes ax{{x, 90, 400, 380},
                  n > 1 ? 1.0 : 0.0,
                  n > 1 ? double(n) : 2.0,
                  0.0,
                  top,
                  n > 1 ? std::min(n - 1, 10) : 2};
    ax.Draw(img, "scoop index", name + ": payload per cycle [kg]", 1, 0);
    auto xs_of = [](std::size_t m) {
      std::vector<double> xs;
      for (std::size_t k = 0; k < m; ++k) xs.push_back(double(k + 1));
      return xs;
    };
    for (std::size_t p = 0; p < blocks.size(); ++p) {
      const std::vector<double> xs = xs_of(blocks[p].size());
      ax.Line(img, xs, blocks[p], plot::SeriesColor(int(p)), 1);
      ax.Points(img, xs, blocks[p], plot::SeriesColor(int(p)), 2);
    }
    // The other method's index-wise mean, dashed.
    const std::vector<double> xo = xs_of(other_mean.size());
    for (std::size_t k = 0; k + 1 < xo.size(); ++k) {
      if (!std::isfinite(other_mean[k]) || !std::isfinite(other_mean[k + 1])) continue;
      const cv::Point p0{ax.px(xo[k]), ax.py(std::clamp(other_mean[k], 0.0, top))},
          p1{ax.px(xo[k + 1]), ax.py(std::clamp(other_mean[k + 1], 0.0, top))};
      for (int j = 0; j < 10; j += 2)
        cv::line(img, p0 + (p1 - p0) * j / 10, p0 + (p1 - p0) * (j + 1) / 10, kOther, 2,
                 cv::LINE_AA);
    }
    const std::vector<double> xm = xs_of(mean.size());
    ax.Line(img, xm, mean, kMean, 3);
    ax.Points(img, xm, mean, kMean, 5);
  };
  panel(80, a, r.index_mean_a, r.index_mean_b, name_a);
  panel(560, b, r.index_mean_b, r.index_mean_a, name_b);
  // Legend, right of the panels.
  const int lx = 990;
  int ly = 100;
  for (std::size_t p = 0; p < a.size(); ++p, ly += 22)
    plot::LegendEntry(img, {lx, ly}, "pair " + std::to_string(p + 1) + " block",
                      plot::SeriesColor(int(p)), 1);
  plot::LegendEntry(img, {lx, ly}, "index-wise mean", kMean, 3);
  ly += 22;
  plot::LegendEntry(img, {lx, ly}, "other method's mean", kOther, 2, true);
  ly += 34;
  plot::Text(img, "mean per cycle [kg]", {lx, ly});
  plot::Text(
      img,
      name_a + ": " + plot::Num(r.mean_cycle_a, 2) + " (n = " + std::to_string(r.cycles_a) + ")",
      {lx, ly + 20});
  plot::Text(
      img,
      name_b + ": " + plot::Num(r.mean_cycle_b, 2) + " (n = " + std::to_string(r.cycles_b) + ")",
      {lx, ly + 40});
  plot::WritePng(img, path);
}

}  // namespace autodig::eval
