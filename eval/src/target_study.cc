#include "autodig/eval/target_study.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iomanip>
#include <limits>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <stdexcept>

#include "autodig/core/config.h"
#include "autodig/core/files.h"

namespace autodig::eval {

namespace {
using perception::ElevationMap;
using perception::Sequence;
using Clock = std::chrono::steady_clock;

// The paper's Table I totals, printed for reference.
struct PaperTotals {
  int frames = 1062, h_jumps = 300, s_jumps = 523, f_jumps = 1, f_outputs = 1048;
  int h_pairs = 1056, s_pairs = 1056, f_pairs = 1041;
  double variant_fraction_lo = 0.9613, variant_fraction_hi = 0.9951;
  double variant_xyz_lo = 0.00032, variant_xyz_hi = 0.00370;
};

// Tolerance for "above the threshold": adjacent 10-cm cells are 0.1 m apart up to rounding.
constexpr double kJumpEps = 1e-9;

void AccumulatePairs(const std::vector<std::optional<Eigen::Vector3d>>& t, double jump_m,
                     double large_m, MethodStats* s) {
  s->frames = int(t.size());
  s->outputs = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (!t[k]) continue;
    ++s->outputs;
    if (k == 0 || !t[k - 1]) continue;
    const double dxy = (*t[k] - *t[k - 1]).head<2>().norm();
    const double dxyz = (*t[k] - *t[k - 1]).norm();
    ++s->pairs;
    s->jumps += dxy > jump_m + kJumpEps;
    s->large_jumps += dxy > large_m + kJumpEps;
    s->sum_xy_m += dxy;
    s->sum_xyz_m += dxyz;
  }
}

std::string Fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string JsonString(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      o += Fmt("\\u%04x", double(int(c)));
    } else {
      o += c;
    }
  }
  return o + "\"";
}
}  // namespace

StudyOptions LoadStudyOptions(const std::string& study_yaml, const std::string& selector_yaml) {
  StudyOptions o;
  if (!study_yaml.empty()) o = core::LoadConfig<StudyOptions>(study_yaml);
  if (!selector_yaml.empty()) o.selector = perception::LoadSelectorConfig(selector_yaml);
  return o;
}

double MethodStats::MedianTimeUs() const {
  if (frame_time_us.empty()) return 0.0;
  std::vector<double> v = frame_time_us;
  const std::size_t m = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + m, v.end());
  if (v.size() % 2) return v[m];
  const double hi = v[m];
  return 0.5 * (hi + *std::max_element(v.begin(), v.begin() + m));
}

double MethodStats::MaxTimeUs() const {
  return frame_time_us.empty() ? 0.0
                               : *std::max_element(frame_time_us.begin(), frame_time_us.end());
}

double MethodStats::PercentileTimeUs(double q) const {
  if (frame_time_us.empty()) return 0.0;
  std::vector<double> v = frame_time_us;
  const std::size_t k =
      std::min(v.size() - 1, std::size_t(std::ceil(std::clamp(q, 0.0, 1.0) * v.size())) - (q > 0));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}

void MethodStats::Add(const MethodStats& o) {
  frames += o.frames;
  outputs += o.outputs;
  pairs += o.pairs;
  jumps += o.jumps;
  large_jumps += o.large_jumps;
  sum_xy_m += o.sum_xy_m;
  sum_xyz_m += o.sum_xyz_m;
  frame_time_us.insert(frame_time_us.end(), o.frame_time_us.begin(), o.frame_time_us.end());
}

std::vector<VariantResult> FrozenCandidateVariants() {
  std::vector<VariantResult> out;
  for (int confirm : {2, 4})
    for (double margin : {0.05, 0.15})
      for (double radius : {2.0, 4.0})
        for (int dropout : {5, 15}) {
          VariantResult v;
          v.temporal.confirm_frames = confirm;
          v.temporal.replace_margin = margin;
          v.temporal.association_radius_cells = radius;
          v.temporal.max_dropout_frames = dropout;
          char label[64];
          std::snprintf(label, sizeof label, "c%d m%.2f a%.0f d%d", confirm, margin, radius,
                        dropout);
          v.label = label;
          out.push_back(v);
        }
  return out;
}

StudyResult RunTargetStudy(const std::vector<std::string>& files, const StudyOptions& options) {
  std::vector<Sequence> seqs;
  seqs.reserve(files.size());
  for (const std::string& f : files) seqs.push_back(perception::ReadSequence(f));
  StudyResult r = RunTargetStudy(seqs, options);
  for (std::size_t i = 0; i < files.size(); ++i) r.sequences[i].file = files[i];
  return r;
}

StudyResult RunTargetStudy(const std::vector<Sequence>& seqs, const StudyOptions& options) {
  StudyResult r;
  r.options = options;
  perception::HighestSelector highest;
  perception::SpatialOnlySelector spatial(options.selector.candidates);
  perception::TemporalTargetSelector temporal(options.selector);
  perception::TargetSelector* selectors[kNumMethods] = {&highest, &spatial, &temporal};
  if (options.run_variants) r.variants = FrozenCandidateVariants();
  std::vector<perception::TemporalTracker> trackers;
  for (const VariantResult& v : r.variants) trackers.emplace_back(v.temporal);
  std::vector<MethodStats> variant_seq(r.variants.size());

  // One untimed call per selector first: OpenCV initializes itself lazily on first use, which
  // would otherwise show up as the study's maximum frame time.
  for (const Sequence& seq : seqs)
    if (!seq.frames.empty()) {
      for (auto* s : selectors) s->Update(seq.frames.front().map);
      break;
    }
  const int fit_r = options.selector.candidates.fit_radius_cells;
  const int fit_n = options.selector.candidates.min_support_cells;
  for (const Sequence& seq : seqs) {
    SequenceResult sr;
    sr.name = seq.name;
    sr.grid = seq.grid;
    sr.frames = int(seq.frames.size());
    for (auto* s : selectors) s->Reset();  // history resets per sequence
    for (auto& t : trackers) t.Reset();
    std::vector<std::vector<std::optional<Eigen::Vector3d>>> vt(r.variants.size());
    for (const perception::SequenceFrame& f : seq.frames) {
      for (int m = 0; m < kNumMethods; ++m) {
        const auto t0 = Clock::now();
        const std::optional<perception::Target> t = selectors[m]->Update(f.map);
        const auto t1 = Clock::now();
        sr.method[m].frame_time_us.push_back(
            std::chrono::duration<double, std::micro>(t1 - t0).count());
        sr.targets[m].push_back(t ? std::optional<Eigen::Vector3d>(t->position) : std::nullopt);
      }
      if (!trackers.empty()) {
        const auto cands = perception::ComputeCandidates(f.map, options.selector.candidates);
        for (std::size_t v = 0; v < trackers.size(); ++v) {
          const auto t = trackers[v].Update(cands, &f.map, fit_r, fit_n);
          vt[v].push_back(t ? std::optional<Eigen::Vector3d>(t->position) : std::nullopt);
        }
      }
    }
    for (int m = 0; m < kNumMethods; ++m) {
      AccumulatePairs(sr.targets[m], options.jump_threshold_m, options.max_jump_m, &sr.method[m]);
      r.total[m].Add(sr.method[m]);
    }
    for (std::size_t v = 0; v < r.variants.size(); ++v) {
      MethodStats s;
      AccumulatePairs(vt[v], options.jump_threshold_m, options.max_jump_m, &s);
      VariantResult& vr = r.variants[v];
      vr.frames += s.frames;
      vr.outputs += s.outputs;
      vr.jumps += s.jumps;
      if (s.pairs > 0) vr.sequence_mean_xyz_m.push_back(s.MeanXyz());
    }
    r.total_frames += sr.frames;
    r.sequences.push_back(std::move(sr));
  }
  for (VariantResult& v : r.variants) {
    double sum = 0.0;
    for (double x : v.sequence_mean_xyz_m) sum += x;
    v.mean_xyz_m = v.sequence_mean_xyz_m.empty() ? 0.0 : sum / v.sequence_mean_xyz_m.size();
  }
  return r;
}

void PrintTable(const StudyResult& r, std::ostream& out) {
  const PaperTotals p;
  auto row = [&](const std::string& name, int frames, const MethodStats* s) {
    out << std::left << std::setw(24) << name << std::right << std::setw(7) << frames
        << std::setw(9) << s[kHighest].jumps << std::setw(9) << s[kSpatial].jumps << std::setw(9)
        << s[kTemporal].jumps << std::setw(10) << s[kTemporal].outputs << std::setw(9)
        << s[kHighest].pairs << std::setw(9) << s[kSpatial].pairs << std::setw(9)
        << s[kTemporal].pairs << std::setw(9)
        << Fmt("%.2f%%", 100.0 * s[kTemporal].OutputFraction()) << "\n";
  };
  out << "Static-terrain target selection (jumps: adjacent-valid-frame XY change > "
      << Fmt("%.2f", r.options.jump_threshold_m) << " m)\n";
  out << std::left << std::setw(24) << "Sequence" << std::right << std::setw(7) << "Frames"
      << std::setw(9) << "H jumps" << std::setw(9) << "S jumps" << std::setw(9) << "F jumps"
      << std::setw(10) << "F outputs" << std::setw(9) << "H pairs" << std::setw(9) << "S pairs"
      << std::setw(9) << "F pairs" << std::setw(9) << "F out"
      << "\n";
  out << std::string(104, '-') << "\n";
  for (const SequenceResult& s : r.sequences)
    row(s.name.empty() ? s.file : s.name.substr(0, 23), s.frames, s.method);
  out << std::string(104, '-') << "\n";
  row("Total", r.total_frames, r.total);
  out << std::left << std::setw(24) << "Paper total (Table I)" << std::right << std::setw(7)
      << p.frames << std::setw(9) << p.h_jumps << std::setw(9) << p.s_jumps << std::setw(9)
      << p.f_jumps << std::setw(10) << p.f_outputs << std::setw(9) << p.h_pairs << std::setw(9)
      << p.s_pairs << std::setw(9) << p.f_pairs << std::setw(9)
      << Fmt("%.2f%%", 100.0 * p.f_outputs / p.frames) << "\n";
  out << "Output fractions: H " << Fmt("%.2f%%", 100.0 * r.total[kHighest].OutputFraction())
      << ", S " << Fmt("%.2f%%", 100.0 * r.total[kSpatial].OutputFraction()) << ", F "
      << Fmt("%.2f%%", 100.0 * r.total[kTemporal].OutputFraction())
      << "  (paper: 100%, 100%, 98.68%)\n";
  out << "Jumps above " << Fmt("%.2f", r.options.max_jump_m) << " m: H "
      << r.total[kHighest].large_jumps << ", S " << r.total[kSpatial].large_jumps << ", F "
      << r.total[kTemporal].large_jumps << "\n";

  if (!r.variants.empty()) {
    out << "\nFrozen-candidate temporal variants (c confirm frames, m replacement margin, "
           "a association radius [cells], d max dropout frames)\n";
    out << std::left << std::setw(22) << "Variant" << std::right << std::setw(10) << "Outputs"
        << std::setw(10) << "Fraction" << std::setw(8) << "Jumps" << std::setw(18)
        << "mean XYZ step [m]"
        << "\n";
    double flo = 1e9, fhi = -1e9, xlo = 1e9, xhi = -1e9;
    for (const VariantResult& v : r.variants) {
      out << std::left << std::setw(22) << v.label << std::right << std::setw(10) << v.outputs
          << std::setw(10) << Fmt("%.2f%%", 100.0 * v.OutputFraction()) << std::setw(8) << v.jumps
          << std::setw(18) << Fmt("%.5f", v.mean_xyz_m) << "\n";
      flo = std::min(flo, v.OutputFraction());
      fhi = std::max(fhi, v.OutputFraction());
      xlo = std::min(xlo, v.mean_xyz_m);
      xhi = std::max(xhi, v.mean_xyz_m);
    }
    out << "Range: output fraction " << Fmt("%.2f", 100 * flo) << "-" << Fmt("%.2f%%", 100 * fhi)
        << ", mean XYZ step " << Fmt("%.5f", xlo) << "-" << Fmt("%.5f m", xhi)
        << "  (paper: 96.13-99.51%, 0.00032-0.00370 m)\n";
  }
  out << "\nTime per frame [us]";
  if (!r.sequences.empty())
    out << " on " << r.sequences[0].grid.nx << " x " << r.sequences[0].grid.ny << " cell maps of "
        << Fmt("%.0f", r.sequences[0].grid.cell * 100) << " cm";
  out << "\n";
  for (int m = 0; m < kNumMethods; ++m)
    out << "  " << std::left << std::setw(10) << kMethodNames[m] << std::right << " median "
        << Fmt("%8.1f", r.total[m].MedianTimeUs()) << "   p99 "
        << Fmt("%8.1f", r.total[m].PercentileTimeUs(0.99)) << "   max "
        << Fmt("%8.1f", r.total[m].MaxTimeUs()) << "\n";
}

void WriteJson(const StudyResult& r, const std::string& path) {
  std::ostringstream o;
  o << std::setprecision(10);
  auto stats = [&](const MethodStats* s, int frames) {
    o << "\"frames\": " << frames;
    const char* keys[kNumMethods] = {"h", "s", "f"};
    for (int m = 0; m < kNumMethods; ++m) {
      const std::string k = keys[m];
      o << ", \"" << k << "_jumps\": " << s[m].jumps << ", \"" << k << "_pairs\": " << s[m].pairs
        << ", \"" << k << "_outputs\": " << s[m].outputs << ", \"" << k
        << "_large_jumps\": " << s[m].large_jumps << ", \"" << k
        << "_output_fraction\": " << s[m].OutputFraction() << ", \"" << k
        << "_mean_xy_step_m\": " << s[m].MeanXy() << ", \"" << k
        << "_mean_xyz_step_m\": " << s[m].MeanXyz() << ", \"" << k
        << "_time_median_us\": " << s[m].MedianTimeUs() << ", \"" << k
        << "_time_p99_us\": " << s[m].PercentileTimeUs(0.99) << ", \"" << k
        << "_time_max_us\": " << s[m].MaxTimeUs();
    }
  };
  o << "{\n  \"jump_threshold_m\": " << r.options.jump_threshold_m
    << ",\n  \"max_jump_m\": " << r.options.max_jump_m << ",\n  \"sequences\": [\n";
  for (std::size_t i = 0; i < r.sequences.size(); ++i) {
    const SequenceResult& s = r.sequences[i];
    o << "    {\"name\": " << JsonString(s.name) << ", \"file\": " << JsonString(s.file) << ", ";
    stats(s.method, s.frames);
    o << "}" << (i + 1 < r.sequences.size() ? "," : "") << "\n";
  }
  o << "  ],\n  \"total\": {";
  stats(r.total, r.total_frames);
  o << "},\n  \"variants\": [\n";
  for (std::size_t i = 0; i < r.variants.size(); ++i) {
    const VariantResult& v = r.variants[i];
    o << "    {\"label\": " << JsonString(v.label)
      << ", \"confirm_frames\": " << v.temporal.confirm_frames
      << ", \"replace_margin\": " << v.temporal.replace_margin
      << ", \"association_radius_cells\": " << v.temporal.association_radius_cells
      << ", \"max_dropout_frames\": " << v.temporal.max_dropout_frames
      << ", \"frames\": " << v.frames << ", \"outputs\": " << v.outputs
      << ", \"output_fraction\": " << v.OutputFraction() << ", \"jumps\": " << v.jumps
      << ", \"mean_xyz_step_m\": " << v.mean_xyz_m << "}" << (i + 1 < r.variants.size() ? "," : "")
      << "\n";
  }
  const PaperTotals p;
  o << "  ],\n  \"paper\": {\"frames\": " << p.frames << ", \"h_jumps\": " << p.h_jumps
    << ", \"s_jumps\": " << p.s_jumps << ", \"f_jumps\": " << p.f_jumps
    << ", \"f_outputs\": " << p.f_outputs << ", \"h_pairs\": " << p.h_pairs
    << ", \"s_pairs\": " << p.s_pairs << ", \"f_pairs\": " << p.f_pairs << "}\n}\n";
  core::WriteFileAtomic(path, o.str());
}

// --- Fig. 3 ---------------------------------------------------------------------------------

namespace {
constexpr int kCellPx = 24;
constexpr int kPanelLeft = 56, kPanelTop = 36, kPanelRight = 16, kPanelBottom = 44;
const cv::Scalar kMarkerColor[kNumMethods] = {cv::Scalar(30, 30, 230), cv::Scalar(230, 160, 0),
                                              cv::Scalar(200, 0, 220)};
const int kMarkerType[kNumMethods] = {cv::MARKER_TILTED_CROSS, cv::MARKER_DIAMOND,
                                      cv::MARKER_SQUARE};
const char* kLegend[kNumMethods] = {"Highest", "Spatial", "Temporal"};

void Text(cv::Mat& img, const std::string& s, cv::Point p, double scale = 0.45, int thickness = 1,
          cv::Scalar color = cv::Scalar(20, 20, 20)) {
  cv::putText(img, s, p, cv::FONT_HERSHEY_SIMPLEX, scale, color, thickness, cv::LINE_AA);
}

cv::Vec3b ColorOf(double z, double zlo, double zhi) {
  const double t = zhi > zlo ? std::clamp((z - zlo) / (zhi - zlo), 0.0, 1.0) : 0.5;
  cv::Mat one(1, 1, CV_8U, cv::Scalar(int(std::lround(255 * t))));
  cv::Mat c;
  cv::applyColorMap(one, c, cv::COLORMAP_VIRIDIS);
  return c.at<cv::Vec3b>(0, 0);
}

// A top-down panel: X (forward) up, Y (left) to the left, as seen from above the machine.
void DrawPanel(cv::Mat& img, cv::Point origin, const ElevationMap& m, const SequenceResult& sr,
               double zlo, double zhi) {
  const perception::GridGeometry& g = m.grid;
  const double x_top = g.x_min + g.nx * g.cell, y_left = g.y_min + g.ny * g.cell;
  auto to_px = [&](double x, double y) {
    return cv::Point2d(origin.x + kPanelLeft + (y_left - y) / g.cell * kCellPx,
                       origin.y + kPanelTop + (x_top - x) / g.cell * kCellPx);
  };
  for (int ix = 0; ix < g.nx; ++ix)
    for (int iy = 0; iy < g.ny; ++iy) {
      const cv::Point2d tl = to_px(g.x_min + (ix + 1) * g.cell, g.y_min + (iy + 1) * g.cell);
      const cv::Rect cell(int(std::lround(tl.x)), int(std::lround(tl.y)), kCellPx, kCellPx);
      if (m.Valid(ix, iy)) {
        const cv::Vec3b c = ColorOf(m.Surface(ix, iy), zlo, zhi);
        cv::rectangle(img, cell, cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
      }
      cv::rectangle(img, cell, cv::Scalar(225, 225, 225), 1);
    }
  const cv::Point2d a = to_px(x_top, y_left), b = to_px(g.x_min, g.y_min);
  cv::rectangle(img, cv::Point(int(a.x), int(a.y)), cv::Point(int(b.x), int(b.y)),
                cv::Scalar(60, 60, 60), 1);
  // Ticks every 0.5 m.
  for (double x = std::ceil(g.x_min * 2) / 2; x <= x_top + 1e-9; x += 0.5) {
    const cv::Point2d p = to_px(x, y_left);
    cv::line(img, cv::Point(int(p.x) - 4, int(p.y)), cv::Point(int(p.x), int(p.y)),
             cv::Scalar(60, 60, 60));
    Text(img, Fmt("%.1f", x), cv::Point(int(p.x) - 36, int(p.y) + 5), 0.4);
  }
  for (double y = std::ceil(g.y_min * 2) / 2; y <= y_left + 1e-9; y += 0.5) {
    const cv::Point2d p = to_px(g.x_min, y);
    cv::line(img, cv::Point(int(p.x), int(p.y)), cv::Point(int(p.x), int(p.y) + 4),
             cv::Scalar(60, 60, 60));
    Text(img, Fmt("%.1f", y), cv::Point(int(p.x) - 12, int(p.y) + 18), 0.4);
  }
  Text(img, "Y [m]", cv::Point(int((a.x + b.x) / 2) - 16, int(b.y) + 36), 0.42);
  Text(img, "X [m]", cv::Point(origin.x + 4, int(a.y) - 14), 0.42);
  Text(img, sr.name.empty() ? sr.file : sr.name, cv::Point(origin.x + kPanelLeft, origin.y + 22),
       0.6, 2);
  // Every valid target of each method; Temporal last so it stays visible.
  const int sizes[kNumMethods] = {11, 13, 15};
  for (int mth = 0; mth < kNumMethods; ++mth)
    for (const auto& t : sr.targets[mth]) {
      if (!t) continue;
      const cv::Point2d p = to_px(t->x(), t->y());
      cv::drawMarker(img, cv::Point(int(std::lround(p.x)), int(std::lround(p.y))),
                     kMarkerColor[mth], kMarkerType[mth], sizes[mth], 2, cv::LINE_AA);
    }
}
}  // namespace

std::string WritePlots(const StudyResult& r, const std::vector<Sequence>& seqs,
                       const std::string& dir) {
  if (seqs.size() != r.sequences.size())
    throw std::invalid_argument("WritePlots: " + std::to_string(seqs.size()) +
                                " sequences given for a result of " +
                                std::to_string(r.sequences.size()));
  std::filesystem::create_directories(dir);
  // Shared colour scale over the middle frames' valid surfaces.
  double zlo = std::numeric_limits<double>::infinity(), zhi = -zlo;
  int max_nx = 1, max_ny = 1;
  for (const Sequence& s : seqs) {
    max_nx = std::max(max_nx, s.grid.nx);
    max_ny = std::max(max_ny, s.grid.ny);
    if (s.frames.empty()) continue;
    const ElevationMap& m = s.frames[s.frames.size() / 2].map;
    for (int i = 0; i < m.grid.size(); ++i)
      if (m.valid[i]) {
        zlo = std::min(zlo, m.surface[i]);
        zhi = std::max(zhi, m.surface[i]);
      }
  }
  if (!(zhi >= zlo)) zlo = -1.0, zhi = -0.5;
  const int cols = seqs.size() > 1 ? 2 : 1;
  const int rows = int((seqs.size() + cols - 1) / cols);
  const int pw = kPanelLeft + max_ny * kCellPx + kPanelRight;
  const int ph = kPanelTop + max_nx * kCellPx + kPanelBottom;
  const int legend_h = 56, bar_w = 110;
  cv::Mat img(legend_h + std::max(rows, 1) * ph + 10, cols * pw + bar_w, CV_8UC3,
              cv::Scalar(255, 255, 255));
  // Legend.
  Text(img, "Offline target selections over middle-frame elevation maps", cv::Point(12, 22), 0.6,
       2);
  int lx = 12;
  for (int m = 0; m < kNumMethods; ++m) {
    cv::drawMarker(img, cv::Point(lx + 8, 42), kMarkerColor[m], kMarkerType[m], 14, 2, cv::LINE_AA);
    Text(img, kLegend[m], cv::Point(lx + 22, 47), 0.5);
    lx += 130;
  }
  Text(img, "blank: no valid height", cv::Point(lx + 10, 47), 0.45);
  for (std::size_t i = 0; i < seqs.size(); ++i) {
    if (seqs[i].frames.empty()) continue;
    const cv::Point origin(int(i % cols) * pw, legend_h + int(i / cols) * ph);
    DrawPanel(img, origin, seqs[i].frames[seqs[i].frames.size() / 2].map, r.sequences[i], zlo, zhi);
  }
  // Colour bar of machine-frame surface Z.
  const int bx = cols * pw + 20, by0 = legend_h + kPanelTop, bh = std::max(rows, 1) * ph - 120;
  for (int y = 0; y < bh; ++y) {
    const cv::Vec3b c = ColorOf(zhi - (zhi - zlo) * y / std::max(bh - 1, 1), zlo, zhi);
    cv::line(img, cv::Point(bx, by0 + y), cv::Point(bx + 22, by0 + y),
             cv::Scalar(c[0], c[1], c[2]));
  }
  cv::rectangle(img, cv::Point(bx, by0), cv::Point(bx + 22, by0 + bh), cv::Scalar(60, 60, 60));
  for (int k = 0; k <= 4; ++k) {
    const double z = zhi - (zhi - zlo) * k / 4.0;
    const int y = by0 + (bh - 1) * k / 4;
    Text(img, Fmt("%.2f", z), cv::Point(bx + 26, y + 5), 0.4);
  }
  Text(img, "Z [m]", cv::Point(bx - 4, by0 - 10), 0.45);
  const std::string path = (std::filesystem::path(dir) / "target_selections.png").string();
  std::vector<uchar> png;
  if (!cv::imencode(".png", img, png)) throw std::runtime_error(path + ": PNG encoding failed");
  core::WriteFileAtomic(path,
                        std::string_view(reinterpret_cast<const char*>(png.data()), png.size()));
  return path;
}

std::string WritePlots(const StudyResult& r, const std::vector<std::string>& files,
                       const std::string& dir) {
  std::vector<Sequence> seqs;
  for (const std::string& f : files) seqs.push_back(perception::ReadSequence(f));
  return WritePlots(r, seqs, dir);
}

}  // namespace autodig::eval
