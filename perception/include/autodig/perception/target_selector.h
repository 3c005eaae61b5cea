// Dig-target selection from elevation maps: the Temporal Target Selector of the paper
// (Sec. III-A, settings in Sec. IV "Target selection") and its two baselines, global highest
// point and Spatial Only. Targets are raw surface points in the machine frame: the approach
// offset (0.2723 m radially outward, 0.5957 m up) and workspace limits belong to planning.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "autodig/perception/elevation_map.h"

namespace autodig::perception {

// The spatial stage: pile mask, morphology, components, eligibility and the score
//   S(x) = w_h*h + w_c*c + w_e*e + w_rel*r_h - w_r*r, clipped to [0, 1],
// where, over the (2*fit_radius_cells+1)^2 window W(x) around cell x (valid cells only):
//   h   = mean soil thickness H_d over W / thickness_norm_m, clipped to [0, 1];
//   c   = mean cell confidence over W;
//   e   = min(1, clearance / clearance_norm_m), clearance = Euclidean distance from x to the
//         nearest cell outside the (morphologically cleaned) pile mask or off the map [m];
//   r_h = 1 at the centre of [rel_height_min, rel_height_max], falling linearly to 0 at its
//         edges; relative height = H_d(x) / max H_d over x's connected component;
//   r   = min(1, RMS residual of the plane fitted to H_s over W / roughness_norm_m).
// Eligible: x valid and in the cleaned mask, its component has >= min_component_cells, relative
// height in range, fitted slope in [slope_min_deg, slope_max_deg], clearance >= min_clearance_m,
// >= min_support_cells cells of W valid and in the mask (local observation support).
// A candidate is an eligible cell with S >= min_score; its height is the plane fit at its centre.
struct CandidateConfig {
  // Pile mask (paper: soil height >= 0.15 m, confidence >= 0.70, >= 3 points).
  double min_soil_height_m = 0.15;
  double min_confidence = 0.70;
  int min_points = 3;
  // Square structuring elements [cells], odd; 1 disables. Opening removes specks, closing
  // fills pinholes.
  int open_kernel_cells = 3;
  int close_kernel_cells = 3;
  int min_component_cells = 4;
  // Eligibility (paper: relative height [0.15, 0.80], slope [10, 45] deg).
  double rel_height_min = 0.15;
  double rel_height_max = 0.80;
  double slope_min_deg = 10.0;
  double slope_max_deg = 45.0;
  // Boundary clearance: 0.15 m excludes the mask's outer ring of cells (at 0.10 or 0.14 m).
  double min_clearance_m = 0.15;
  double clearance_norm_m = 0.40;
  // Local window for the plane fit, support, h, c and r.
  int fit_radius_cells = 1;
  int min_support_cells = 6;
  // Normalizers of h and r [m]. 0.5 m is the span of the height clip [-1.0, -0.5] m.
  double thickness_norm_m = 0.5;
  double roughness_norm_m = 0.05;
  // Score weights (paper: 0.35, 0.25, 0.20, 0.10, 0.10; roughness enters negatively).
  double w_height = 0.35;
  double w_confidence = 0.25;
  double w_clearance = 0.20;
  double w_rel_height = 0.10;
  double w_roughness = 0.10;
  double min_score = 0.45;

  template <class A>
  void Serialize(A* a) {
    a->Visit("min_soil_height_m", &min_soil_height_m, 0.0, 10.0);
    a->Visit("min_confidence", &min_confidence, 0.0, 1.0);
    a->Visit("min_points", &min_points, 0, 100000);
    a->Visit("open_kernel_cells", &open_kernel_cells, 1, 15);
    a->Visit("close_kernel_cells", &close_kernel_cells, 1, 15);
    a->Visit("min_component_cells", &min_component_cells, 1, 100000);
    a->Visit("rel_height_min", &rel_height_min, 0.0, 1.0);
    a->Visit("rel_height_max", &rel_height_max, 0.0, 1.0);
    a->Visit("slope_min_deg", &slope_min_deg, 0.0, 90.0);
    a->Visit("slope_max_deg", &slope_max_deg, 0.0, 90.0);
    a->Visit("min_clearance_m", &min_clearance_m, 0.0, 10.0);
    a->Visit("clearance_norm_m", &clearance_norm_m, 1e-3, 10.0);
    a->Visit("fit_radius_cells", &fit_radius_cells, 1, 5);
    a->Visit("min_support_cells", &min_support_cells, 3, 121);
    a->Visit("thickness_norm_m", &thickness_norm_m, 1e-3, 10.0);
    a->Visit("roughness_norm_m", &roughness_norm_m, 1e-4, 10.0);
    a->Visit("w_height", &w_height, 0.0, 10.0);
    a->Visit("w_confidence", &w_confidence, 0.0, 10.0);
    a->Visit("w_clearance", &w_clearance, 0.0, 10.0);
    a->Visit("w_rel_height", &w_rel_height, 0.0, 10.0);
    a->Visit("w_roughness", &w_roughness, 0.0, 10.0);
    a->Visit("min_score", &min_score, 0.0, 1.0);
  }
  // Throws std::invalid_argument for inconsistent values (even kernel, min > max, ...).
  void Check() const;
};

// The temporal stage (paper: three-cell association radius, three-frame confirmation, 0.10
// replacement margin, at most ten dropout frames). The association radius gates only what counts
// as "the same target"; it does not cap how far an accepted replacement may be.
struct TemporalConfig {
  // Two candidates are associated when their cell centres are within this many cells
  // (Euclidean, in cell units).
  double association_radius_cells = 3.0;
  // Consecutive associated frames before a first target or a replacement is accepted.
  int confirm_frames = 3;
  // A replacement must score above the tracked target's score plus this.
  double replace_margin = 0.10;
  // Consecutive frames without an associated candidate during which the target is retained.
  int max_dropout_frames = 10;

  template <class A>
  void Serialize(A* a) {
    a->Visit("association_radius_cells", &association_radius_cells, 0.0, 100.0);
    a->Visit("confirm_frames", &confirm_frames, 1, 1000);
    a->Visit("replace_margin", &replace_margin, 0.0, 1.0);
    a->Visit("max_dropout_frames", &max_dropout_frames, 0, 100000);
  }
};

struct SelectorConfig {
  CandidateConfig candidates;
  TemporalConfig temporal;

  template <class A>
  void Serialize(A* a) {
    a->Visit("candidates", &candidates);
    a->Visit("temporal", &temporal);
  }
};

// Loads and checks assets/perception/selector.yaml-style files (core::ConfigError on error).
SelectorConfig LoadSelectorConfig(const std::string& path);

// A selected target: a raw surface point in the machine frame.
struct Target {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // [m]; Z from the local surface fit
  double score = 0.0;  // S(x) for scored methods, H_s [m] for Highest
  int cell_ix = -1, cell_iy = -1;
};

// One scored, eligible cell of the spatial stage.
struct Candidate {
  int ix = -1, iy = -1;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // cell centre, fitted height [m]
  double score = 0.0;
  double rel_height = 0.0;  // H_d / component maximum
  double slope_rad = 0.0;   // of the fitted plane
  double clearance_m = 0.0;
  double roughness_m = 0.0;  // RMS plane residual
  int component = 0;         // connected-component label (1-based)
};

// Intermediate layers of the spatial stage, one entry per cell (grid.Index), for tests and plots.
struct CandidateDebug {
  std::vector<std::uint8_t> raw_mask;  // threshold mask before morphology
  std::vector<std::uint8_t> mask;      // after opening, closing, component size filter
  std::vector<int> component;          // label, 0 = none
  std::vector<double> clearance_m;
  std::vector<std::uint8_t> eligible;  // passed every eligibility test
  std::vector<double> score;           // S(x) where eligible, else 0
};

// Least-squares plane z = z0 + gx*dx + gy*dy over the valid cells of a window around (ix, iy),
// dx, dy relative to the cell centre [m]. False with fewer than `min_cells` valid cells or a
// degenerate layout.
struct PlaneFit {
  double z0 = 0.0, gx = 0.0, gy = 0.0;
  double rms_m = 0.0;
  int cells = 0;
  double SlopeRad() const;
};
bool FitLocalPlane(const ElevationMap& map, int ix, int iy, int radius, int min_cells,
                   PlaneFit* fit);

// The spatial stage: candidates with S >= min_score, in cell order (deterministic).
std::vector<Candidate> ComputeCandidates(const ElevationMap& map, const CandidateConfig& config,
                                         CandidateDebug* debug = nullptr);

// Common interface of the three methods. State (if any) is per sequence: call Reset() between.
class TargetSelector {
 public:
  virtual ~TargetSelector() = default;
  // One map in, at most one target out.
  virtual std::optional<Target> Update(const ElevationMap& map) = 0;
  virtual void Reset() = 0;
  virtual std::string_view name() const = 0;
};

// Global highest point: the valid cell with maximum H_s (first in cell order on ties).
class HighestSelector final : public TargetSelector {
 public:
  std::optional<Target> Update(const ElevationMap& map) override;
  void Reset() override {}
  std::string_view name() const override { return "Highest"; }
};

// Spatial Only: the best-scoring candidate of each frame, no memory.
class SpatialOnlySelector final : public TargetSelector {
 public:
  explicit SpatialOnlySelector(const CandidateConfig& config = {});
  std::optional<Target> Update(const ElevationMap& map) override;
  void Reset() override {}
  std::string_view name() const override { return "Spatial Only"; }

 private:
  CandidateConfig config_;
};

// The temporal stage on its own, fed with candidate lists (so that several temporal settings can
// share one frozen candidate computation). A location is proposed (the best candidate; for a
// replacement, the best one scoring above the target plus the margin, outside its association
// radius) and accepted once an associated candidate (qualifying likewise) has been present in
// confirm_frames consecutive frames. While a target is tracked its cell stays fixed; only its
// score (best associated candidate) and height (plane fit at its cell) are refreshed.
class TemporalTracker {
 public:
  explicit TemporalTracker(const TemporalConfig& config = {});
  // `map` (optional) refreshes the tracked target's height from a plane fit at its cell when the
  // cell is not itself a candidate this frame.
  std::optional<Target> Update(const std::vector<Candidate>& candidates,
                               const ElevationMap* map = nullptr, int fit_radius = 1,
                               int fit_min_cells = 6);
  void Reset();

  bool tracking() const { return tracked_.has_value(); }
  int dropout_frames() const { return dropout_; }
  // Accepted replacements of a confirmed target since Reset().
  int switches() const { return switches_; }

 private:
  struct Track {
    int ix = -1, iy = -1;
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    double score = 0.0;
  };
  bool Near(int ix, int iy, const Track& t) const;
  // Best candidate associated with `t`, scoring above `above`, not associated with `exclude`.
  const Candidate* BestNear(const std::vector<Candidate>& candidates, const Track& t, double above,
                            const Track* exclude) const;
  void RefreshHeight(Track* t, const std::vector<Candidate>& candidates, const ElevationMap* map,
                     int fit_radius, int fit_min_cells) const;
  static Track FromCandidate(const Candidate& c);
  static Target ToTarget(const Track& t);

  TemporalConfig config_;
  std::optional<Track> tracked_;
  int dropout_ = 0;
  // Acquisition candidate (no target yet) or replacement challenger (target tracked).
  std::optional<Track> pending_;
  int pending_frames_ = 0;
  int switches_ = 0;
};

// The Temporal Target Selector: spatial stage + temporal stage.
class TemporalTargetSelector final : public TargetSelector {
 public:
  explicit TemporalTargetSelector(const SelectorConfig& config = {});
  std::optional<Target> Update(const ElevationMap& map) override;
  void Reset() override { tracker_.Reset(); }
  std::string_view name() const override { return "Temporal"; }
  const TemporalTracker& tracker() const { return tracker_; }

 private:
  SelectorConfig config_;
  TemporalTracker tracker_;
};

}  // namespace autodig::perception
