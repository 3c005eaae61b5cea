// The digging-skill payload study of the paper (Sec. "Digging-skill payload"): paired five-scoop
// blocks of two digging skills on reset piles, analysed with the paired blocks as the
// replication unit: block totals, mean completed-cycle payload, per-pair block differences,
// their mean and an exploratory 95 % percentile interval from every paired bootstrap resample
// (n^n of them for n pairs: 4^4 = 256 in the paper).
#pragma once

#include <string>
#include <vector>

namespace autodig::eval {

// One block: the weighed payload of each completed cycle, in scoop order [kg].
using Block = std::vector<double>;

struct PayloadAnalysis {
  std::vector<double> totals_a, totals_b;  // per pair, block totals [kg]
  double total_a = 0, total_b = 0;         // over all blocks [kg]
  int cycles_a = 0, cycles_b = 0;          // completed cycles
  double mean_cycle_a = 0, mean_cycle_b = 0;
  std::vector<double> differences;  // totals_a - totals_b per pair [kg]
  double mean_difference = 0;
  int pairs_favoring_a = 0;
  // Exploratory percentile interval of the mean difference over all n^n resamples.
  double interval_lo = 0, interval_hi = 0;
  long resamples = 0;
  // Index-wise mean payload per scoop position (the paper's payload curve) [kg].
  std::vector<double> index_mean_a, index_mean_b;
};

// `a[i]` and `b[i]` are pair i's blocks. Throws std::invalid_argument for no pairs, unequal
// pair counts, or more than 8 pairs (8^8 resamples is the enumeration limit here).
PayloadAnalysis AnalyzePayloadBlocks(const std::vector<Block>& a, const std::vector<Block>& b,
                                     double interval = 0.95);

// The paper's payload figure (Fig. "ACT versus Fixed Dig completed-cycle payload"): two panels
// side by side on one scale, method A's blocks and method B's, payload per cycle [kg] against
// the scoop index (the catalog target), a thin line per pair's block (the same colour for a
// pair in both panels), the index-wise mean thick with points (and the other method's mean
// dashed, for comparison); a legend and `title`. Names label the panels. Throws as
// AnalyzePayloadBlocks. kPayloadPngWidth x kPayloadPngHeight pixels.
constexpr int kPayloadPngWidth = 1200, kPayloadPngHeight = 560;
void WritePayloadPng(const std::vector<Block>& a, const std::vector<Block>& b,
                     const std::string& name_a, const std::string& name_b, const std::string& path,
                     const std::string& title);

// Every mean of n values drawn with replacement from `d` (n = d.size()), n^n of them, sorted.
std::vector<double> EnumeratedBootstrapMeans(const std::vector<double>& d);
// Percentile p in [0, 1] of sorted values, linear interpolation between closest ranks.
double Percentile(const std::vector<double>& sorted, double p);

}  // namespace autodig::eval
