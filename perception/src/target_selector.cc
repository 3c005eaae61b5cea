#include "autodig/perception/target_selector.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "autodig/core/axes.h"
#include "autodig/core/config.h"

namespace autodig::perception {

void CandidateConfig::Check() const {
  if (open_kernel_cells % 2 == 0) throw std::invalid_argument("open_kernel_cells must be odd");
  if (close_kernel_cells % 2 == 0) throw std::invalid_argument("close_kernel_cells must be odd");
  if (!(rel_height_max > rel_height_min))
    throw std::invalid_argument("rel_height_max must exceed rel_height_min");
  if (!(slope_max_deg >= slope_min_deg))
    throw std::invalid_argument("slope_max_deg must be at least slope_min_deg");
  const int window = (2 * fit_radius_cells + 1) * (2 * fit_radius_cells + 1);
  if (min_support_cells > window)
    throw std::invalid_argument("min_support_cells exceeds the fit window's " +
                                std::to_string(window) + " cells");
}

SelectorConfig LoadSelectorConfig(const std::string& path) {
  SelectorConfig c = core::LoadConfig<SelectorConfig>(path);
  try {
    c.candidates.Check();
  } catch (const std::invalid_argument& e) {
    throw core::ConfigError(path + ": candidates: " + e.what());
  }
  return c;
}

double PlaneFit::SlopeRad() const { return std::atan(std::sqrt(gx * gx + gy * gy)); }

bool FitLocalPlane(const ElevationMap& map, int ix, int iy, int radius, int min_cells,
                   PlaneFit* fit) {
  const GridGeometry& g = map.grid;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  double bb = 0.0;
  int n = 0;
  for (int dx = -radius; dx <= radius; ++dx)
    for (int dy = -radius; dy <= radius; ++dy) {
      const int jx = ix + dx, jy = iy + dy;
      if (!g.Contains(jx, jy) || !map.Valid(jx, jy)) continue;
      const Eigen::Vector3d a(1.0, dx * g.cell, dy * g.cell);
      const double z = map.Surface(jx, jy);
      ata += a * a.transpose();
      atb += a * z;
      bb += z * z;
      ++n;
    }
  if (n < std::max(min_cells, 3)) return false;
  // Cells on one line leave the plane undetermined.
  Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  const double scale = ata(0, 0) * g.cell * g.cell;
  if (ldlt.info() != Eigen::Success || std::abs(ata.determinant()) < 1e-6 * scale * scale)
    return false;
  const Eigen::Vector3d p = ldlt.solve(atb);
  // Residual sum of squares from the normal equations: |b|^2 - 2 p.A'b + p'A'A p.
  const double rss = std::max(0.0, bb - 2.0 * p.dot(atb) + p.dot(ata * p));
  fit->z0 = p[0];
  fit->gx = p[1];
  fit->gy = p[2];
  fit->rms_m = std::sqrt(rss / n);
  fit->cells = n;
  return true;
}

std::vector<Candidate> ComputeCandidates(const ElevationMap& map, const CandidateConfig& cfg,
                                         CandidateDebug* debug) {
  const GridGeometry& g = map.grid;
  const int nx = g.nx, ny = g.ny;
  // Threshold mask; rows = ix, cols = iy, matching the map's storage.
  cv::Mat raw(nx, ny, CV_8U, cv::Scalar(0));
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const int i = g.Index(ix, iy);
      raw.at<std::uint8_t>(ix, iy) = (map.valid[i] && map.Thickness(i) >= cfg.min_soil_height_m &&
                                      map.confidence[i] >= cfg.min_confidence &&
                                      map.count[i] >= std::uint32_t(std::max(cfg.min_points, 0)))
                                         ? 255
                                         : 0;
    }
  cv::Mat mask = raw.clone();
  // Outside the map counts as background for the opening (a pile cut by the map edge is not
  // grown past it) and the closing's border value leaves edge cells alone.
  if (cfg.open_kernel_cells > 1) {
    cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT,
                                          cv::Size(cfg.open_kernel_cells, cfg.open_kernel_cells));
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, k, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
                     cv::Scalar(0));
  }
  if (cfg.close_kernel_cells > 1) {
    cv::Mat k = cv::getStructuringElement(cv::MORPH_RECT,
                                          cv::Size(cfg.close_kernel_cells, cfg.close_kernel_cells));
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, k);
  }
  cv::Mat labels, stats, centroids;
  const int nlabels = cv::connectedComponentsWithStats(mask, labels, stats, centroids, 8, CV_32S);
  // Component sizes (valid cells only: closing may fill cells without a height) and maxima.
  std::vector<int> comp_cells(std::size_t(nlabels), 0);
  std::vector<double> comp_max(std::size_t(nlabels), 0.0);
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const int l = labels.at<int>(ix, iy);
      if (l == 0) continue;
      ++comp_cells[l];
      comp_max[l] = std::max(comp_max[l], map.Thickness(ix, iy));
    }
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      int& l = labels.at<int>(ix, iy);
      if (l != 0 && comp_cells[l] < cfg.min_component_cells) {
        l = 0;
        mask.at<std::uint8_t>(ix, iy) = 0;
      }
    }
  // Clearance: distance to the nearest non-mask cell, the map's outside counting as non-mask.
  cv::Mat padded, dist;
  cv::copyMakeBorder(mask, padded, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  cv::distanceTransform(padded, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);

  if (debug) {
    const std::size_t n = std::size_t(g.size());
    debug->raw_mask.assign(n, 0);
    debug->mask.assign(n, 0);
    debug->component.assign(n, 0);
    debug->clearance_m.assign(n, 0.0);
    debug->eligible.assign(n, 0);
    debug->score.assign(n, 0.0);
    for (int ix = 0; ix < nx; ++ix)
      for (int iy = 0; iy < ny; ++iy) {
        const int i = g.Index(ix, iy);
        debug->raw_mask[i] = raw.at<std::uint8_t>(ix, iy) != 0;
        debug->mask[i] = mask.at<std::uint8_t>(ix, iy) != 0;
        debug->component[i] = labels.at<int>(ix, iy);
        debug->clearance_m[i] = dist.at<float>(ix + 1, iy + 1) * g.cell;
      }
  }

  const double slope_min = core::DegToRad(cfg.slope_min_deg);
  const double slope_max = core::DegToRad(cfg.slope_max_deg);
  const double rel_mid = 0.5 * (cfg.rel_height_min + cfg.rel_height_max);
  const double rel_half = 0.5 * (cfg.rel_height_max - cfg.rel_height_min);
  const int r = cfg.fit_radius_cells;
  std::vector<Candidate> out;
  for (int ix = 0; ix < nx; ++ix)
    for (int iy = 0; iy < ny; ++iy) {
      const int i = g.Index(ix, iy);
      const int label = labels.at<int>(ix, iy);
      if (label == 0 || !map.valid[i]) continue;
      const double rel = comp_max[label] > 0.0 ? map.Thickness(i) / comp_max[label] : 0.0;
      if (rel < cfg.rel_height_min || rel > cfg.rel_height_max) continue;
      const double clearance = dist.at<float>(ix + 1, iy + 1) * g.cell;
      if (clearance < cfg.min_clearance_m) continue;
      // Local support and window means.
      int support = 0, nvalid = 0;
      double sum_h = 0.0, sum_c = 0.0;
      for (int dx = -r; dx <= r; ++dx)
        for (int dy = -r; dy <= r; ++dy) {
          const int jx = ix + dx, jy = iy + dy;
          if (!g.Contains(jx, jy) || !map.Valid(jx, jy)) continue;
          const int j = g.Index(jx, jy);
          ++nvalid;
          sum_h += map.Thickness(j);
          sum_c += map.confidence[j];
          support += mask.at<std::uint8_t>(jx, jy) != 0;
        }
      if (support < cfg.min_support_cells) continue;
      PlaneFit fit;
      if (!FitLocalPlane(map, ix, iy, r, cfg.min_support_cells, &fit)) continue;
      const double slope = fit.SlopeRad();
      if (slope < slope_min || slope > slope_max) continue;

      const double h = std::min(1.0, sum_h / nvalid / cfg.thickness_norm_m);
      const double c = sum_c / nvalid;
      const double e = std::min(1.0, clearance / cfg.clearance_norm_m);
      const double rh = std::clamp(1.0 - std::abs(rel - rel_mid) / rel_half, 0.0, 1.0);
      const double rough = std::min(1.0, fit.rms_m / cfg.roughness_norm_m);
      const double s = std::clamp(cfg.w_height * h + cfg.w_confidence * c + cfg.w_clearance * e +
                                      cfg.w_rel_height * rh - cfg.w_roughness * rough,
                                  0.0, 1.0);
      if (debug) {
        debug->eligible[i] = 1;
        debug->score[i] = s;
      }
      if (s < cfg.min_score) continue;
      Candidate cand;
      cand.ix = ix;
      cand.iy = iy;
      cand.position = Eigen::Vector3d(g.CellX(ix), g.CellY(iy), fit.z0);
      cand.score = s;
      cand.rel_height = rel;
      cand.slope_rad = slope;
      cand.clearance_m = clearance;
      cand.roughness_m = fit.rms_m;
      cand.component = label;
      out.push_back(cand);
    }
  return out;
}

namespace {
// Best candidate, first in cell order on ties (deterministic).
const Candidate* Best(const std::vector<Candidate>& c) {
  const Candidate* best = nullptr;
  for (const Candidate& x : c)
    if (!best || x.score > best->score) best = &x;
  return best;
}
}  // namespace

std::optional<Target> HighestSelector::Update(const ElevationMap& map) {
  int best = -1;
  for (int i = 0; i < map.grid.size(); ++i)
    if (map.valid[i] && (best < 0 || map.surface[i] > map.surface[best])) best = i;
  if (best < 0) return std::nullopt;
  Target t;
  t.cell_ix = best / map.grid.ny;
  t.cell_iy = best % map.grid.ny;
  t.position =
      Eigen::Vector3d(map.grid.CellX(t.cell_ix), map.grid.CellY(t.cell_iy), map.surface[best]);
  t.score = map.surface[best];
  return t;
}

SpatialOnlySelector::SpatialOnlySelector(const CandidateConfig& config) : config_(config) {
  config_.Check();
}

std::optional<Target> SpatialOnlySelector::Update(const ElevationMap& map) {
  const std::vector<Candidate> c = ComputeCandidates(map, config_);
  const Candidate* best = Best(c);
  if (!best) return std::nullopt;
  Target t;
  t.position = best->position;
  t.score = best->score;
  t.cell_ix = best->ix;
  t.cell_iy = best->iy;
  return t;
}

TemporalTracker::TemporalTracker(const TemporalConfig& config) : config_(config) {}

void TemporalTracker::Reset() {
  tracked_.reset();
  pending_.reset();
  dropout_ = 0;
  pending_frames_ = 0;
  switches_ = 0;
}

bool TemporalTracker::Near(int ix, int iy, const Track& t) const {
  const double dx = ix - t.ix, dy = iy - t.iy;
  return dx * dx + dy * dy <= config_.association_radius_cells * config_.association_radius_cells;
}

TemporalTracker::Track TemporalTracker::FromCandidate(const Candidate& c) {
  return Track{c.ix, c.iy, c.position, c.score};
}

Target TemporalTracker::ToTarget(const Track& t) {
  Target out;
  out.position = t.position;
  out.score = t.score;
  out.cell_ix = t.ix;
  out.cell_iy = t.iy;
  return out;
}

const Candidate* TemporalTracker::BestNear(const std::vector<Candidate>& candidates, const Track& t,
                                           double above, const Track* exclude) const {
  const Candidate* best = nullptr;
  for (const Candidate& c : candidates) {
    if (c.score <= above || !Near(c.ix, c.iy, t)) continue;
    if (exclude && Near(c.ix, c.iy, *exclude)) continue;
    if (!best || c.score > best->score) best = &c;
  }
  return best;
}

void TemporalTracker::RefreshHeight(Track* t, const std::vector<Candidate>& candidates,
                                    const ElevationMap* map, int fit_radius,
                                    int fit_min_cells) const {
  for (const Candidate& c : candidates)
    if (c.ix == t->ix && c.iy == t->iy) {
      t->position.z() = c.position.z();
      return;
    }
  PlaneFit fit;
  if (map && FitLocalPlane(*map, t->ix, t->iy, fit_radius, fit_min_cells, &fit))
    t->position.z() = fit.z0;
}

std::optional<Target> TemporalTracker::Update(const std::vector<Candidate>& candidates,
                                              const ElevationMap* map, int fit_radius,
                                              int fit_min_cells) {
  constexpr double kAny = -1.0;  // scores are >= 0
  if (tracked_) {
    // Re-observe the tracked target: best candidate associated with its cell.
    if (const Candidate* assoc = BestNear(candidates, *tracked_, kAny, nullptr)) {
      dropout_ = 0;
      tracked_->score = assoc->score;
      RefreshHeight(&*tracked_, candidates, map, fit_radius, fit_min_cells);
    } else if (++dropout_ > config_.max_dropout_frames) {
      tracked_.reset();
      pending_.reset();
      pending_frames_ = 0;
      dropout_ = 0;
    }
  }
  if (tracked_) {
    // A challenger: a location away from the target where some candidate scores above the
    // target by the margin in confirm_frames consecutive frames.
    const double bar = tracked_->score + config_.replace_margin;
    const Candidate* c = pending_ ? BestNear(candidates, *pending_, bar, &*tracked_) : nullptr;
    if (c) {
      ++pending_frames_;
      pending_->score = c->score;
    } else {
      const Candidate* best = nullptr;
      for (const Candidate& x : candidates)
        if (x.score > bar && !Near(x.ix, x.iy, *tracked_) && (!best || x.score > best->score))
          best = &x;
      if (best) {
        pending_ = FromCandidate(*best);
        pending_frames_ = 1;
      } else {
        pending_.reset();
        pending_frames_ = 0;
      }
    }
    if (pending_ && pending_frames_ >= config_.confirm_frames) {
      tracked_ = pending_;
      RefreshHeight(&*tracked_, candidates, map, fit_radius, fit_min_cells);
      pending_.reset();
      pending_frames_ = 0;
      dropout_ = 0;
      ++switches_;
    }
    return ToTarget(*tracked_);
  }
  // Acquisition: a location (the best candidate when first proposed) that keeps an associated
  // candidate for confirm_frames consecutive frames.
  const Candidate* c = pending_ ? BestNear(candidates, *pending_, kAny, nullptr) : nullptr;
  if (c) {
    ++pending_frames_;
    pending_->score = c->score;
  } else if (const Candidate* best = Best(candidates)) {
    pending_ = FromCandidate(*best);
    pending_frames_ = 1;
  } else {
    pending_.reset();
    pending_frames_ = 0;
    return std::nullopt;
  }
  if (pending_frames_ < config_.confirm_frames) return std::nullopt;
  tracked_ = pending_;
  RefreshHeight(&*tracked_, candidates, map, fit_radius, fit_min_cells);
  pending_.reset();
  pending_frames_ = 0;
  dropout_ = 0;
  return ToTarget(*tracked_);
}

TemporalTargetSelector::TemporalTargetSelector(const SelectorConfig& config)
    : config_(config), tracker_(config.temporal) {
  config_.candidates.Check();
}

std::optional<Target> TemporalTargetSelector::Update(const ElevationMap& map) {
  const std::vector<Candidate> c = ComputeCandidates(map, config_.candidates);
  return tracker_.Update(c, &map, config_.candidates.fit_radius_cells,
                         config_.candidates.min_support_cells);
}

}  // namespace autodig::perception
