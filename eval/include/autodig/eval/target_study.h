// The offline target-stability study of the paper (Sec. IV "Offline target stability",
// Table I, Fig. 3): Highest, Spatial Only and the Temporal Target Selector replayed over recorded
// static sequences, history reset per sequence. Raw targets (no approach offset) are compared.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include "autodig/perception/sequence.h"
#include "autodig/perception/target_selector.h"

namespace autodig::eval {

// Study settings (assets/perception/target_study.yaml); the selectors' settings come from
// `selector` (assets/perception/selector.yaml).
struct StudyOptions {
  // A jump is an adjacent-valid-frame XY change above this [m] (paper: 0.1 m; MACHINE-FACTS'
  // "switch distance").
  double jump_threshold_m = 0.10;
  // Jumps above this are counted separately as large jumps [m] (MACHINE-FACTS' "maximum target
  // jump considered").
  double max_jump_m = 0.30;
  // Run the sixteen frozen-candidate temporal variants.
  bool run_variants = true;
  perception::SelectorConfig selector;

  template <class A>
  void Serialize(A* a) {
    a->Visit("jump_threshold_m", &jump_threshold_m, 0.0, 10.0);
    a->Visit("max_jump_m", &max_jump_m, 0.0, 10.0);
    a->Visit("run_variants", &run_variants);
  }
};

// Loads target_study.yaml and selector.yaml (either path may be empty for the defaults).
StudyOptions LoadStudyOptions(const std::string& study_yaml, const std::string& selector_yaml);

// One method's statistics over one sequence (or the total).
struct MethodStats {
  int frames = 0;
  int outputs = 0;      // frames with a target
  int pairs = 0;        // consecutive frames that both have a target (missing outputs not bridged)
  int jumps = 0;        // pairs whose XY change exceeds jump_threshold_m
  int large_jumps = 0;  // pairs whose XY change exceeds max_jump_m
  double sum_xy_m = 0.0, sum_xyz_m = 0.0;  // summed pair displacements [m]
  std::vector<double> frame_time_us;       // wall time of each Update() [us]

  double OutputFraction() const { return frames ? double(outputs) / frames : 0.0; }
  double MeanXyz() const { return pairs ? sum_xyz_m / pairs : 0.0; }
  double MeanXy() const { return pairs ? sum_xy_m / pairs : 0.0; }
  double MedianTimeUs() const;
  double MaxTimeUs() const;
  // q in [0, 1], nearest rank (the max is sensitive to OS preemption on a busy host).
  double PercentileTimeUs(double q) const;
  void Add(const MethodStats& o);
};

enum Method { kHighest = 0, kSpatial = 1, kTemporal = 2 };
inline constexpr int kNumMethods = 3;
inline constexpr const char* kMethodNames[kNumMethods] = {"Highest", "Spatial", "Temporal"};

struct SequenceResult {
  std::string name;  // the sequence's own name (file header)
  std::string file;
  perception::GridGeometry grid;
  int frames = 0;
  MethodStats method[kNumMethods];
  // Per frame, the raw target of each method (nullopt: no output).
  std::vector<std::optional<Eigen::Vector3d>> targets[kNumMethods];
};

// One temporal setting run on the candidates of the base spatial stage ("frozen candidates").
struct VariantResult {
  std::string label;
  perception::TemporalConfig temporal;
  int frames = 0, outputs = 0, jumps = 0;
  double OutputFraction() const { return frames ? double(outputs) / frames : 0.0; }
  // Mean over sequences of each sequence's mean adjacent-valid-pair XYZ displacement [m].
  double mean_xyz_m = 0.0;
  std::vector<double> sequence_mean_xyz_m;
};

struct StudyResult {
  StudyOptions options;
  std::vector<SequenceResult> sequences;
  MethodStats total[kNumMethods];
  int total_frames = 0;
  std::vector<VariantResult> variants;
};

// The sixteen variants: every combination of confirm_frames {2, 4}, replace_margin
// {0.05, 0.15}, association_radius_cells {2, 4}, max_dropout_frames {5, 15} around the paper's
// (3, 0.10, 3, 10).
std::vector<VariantResult> FrozenCandidateVariants();

// Runs the study. Frame times are wall times of each selector's Update() (Temporal includes its
// spatial stage); one untimed warm-up call per selector precedes them (OpenCV's lazy start-up).
// Throws perception::SequenceError for an unreadable file.
StudyResult RunTargetStudy(const std::vector<std::string>& sequence_files,
                           const StudyOptions& options);
StudyResult RunTargetStudy(const std::vector<perception::Sequence>& sequences,
                           const StudyOptions& options);

// Table I layout (per sequence and total, the paper's totals beside), the variants and timing.
void PrintTable(const StudyResult& result, std::ostream& out);
// JSON: {"sequences": [...], "total": {frames, h_jumps, s_jumps, f_jumps, h_pairs, s_pairs,
// f_pairs, f_outputs, ...}, "variants": [...], "timing_us": {...}, "paper": {...}}.
void WriteJson(const StudyResult& result, const std::string& path);
// Fig. 3: middle-frame elevation maps (machine-frame surface Z, blank where invalid) with every
// valid target of each method; writes <dir>/target_selections.png and returns its path.
std::string WritePlots(const StudyResult& result,
                       const std::vector<perception::Sequence>& sequences, const std::string& dir);
std::string WritePlots(const StudyResult& result, const std::vector<std::string>& sequence_files,
                       const std::string& dir);

}  // namespace autodig::eval
