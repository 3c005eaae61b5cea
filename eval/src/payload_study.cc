#include "autodig/eval/payload_study.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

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

}  // namespace autodig::eval
