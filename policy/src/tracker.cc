#include "autodig/policy/tracker.h"

#include <algorithm>
#include <cmath>

namespace autodig::policy {

double DistanceToSegment(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                         const Eigen::Vector3d& p) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

void TrackerProgress::Reset(const TrackerTask& task, const Eigen::Vector3d& tip) {
  target_ = std::min<int>(1, int(task.points.size()) - 1);
  done_ = false;
  anchor_ = task.points.empty() ? tip : task.points[0];
  Update(task, tip);
}

int TrackerProgress::Update(const TrackerTask& task, const Eigen::Vector3d& tip) {
  const int last = int(task.points.size()) - 1;
  int arrivals = 0;
  while (!done_) {
    const double tol = target_ == last ? task.endpoint_tol_m : task.intermediate_tol_m;
    if ((task.points[target_] - tip).norm() > tol) break;
    ++arrivals;
    if (target_ == last) {
      done_ = true;
    } else {
      ++target_;
      anchor_ = tip;
    }
  }
  d_target_ = (task.points[target_] - tip).norm();
  d_path_ = DistanceToSegment(anchor_, task.points[target_], tip);
  return arrivals;
}

double TrackerProgress::progress(const TrackerTask& task) const {
  const int segments = int(task.points.size()) - 1;
  if (segments <= 0) return 1.0;
  const int reached = done_ ? segments : target_ - 1;
  return double(reached) / segments;
}

namespace {
inline double Clamp1(double x) { return std::clamp(x, -1.0, 1.0); }
int Periods(double seconds, double period_s) {
  return std::max(1, int(std::lround(seconds / period_s)));
}
}  // namespace

TrackerSteps TrackerStepsFor(double episode_s, double timeout_s, double period_s) {
  TrackerSteps s;
  s.episode = Periods(episode_s, period_s);
  s.timeout = timeout_s > 0 ? Periods(timeout_s, period_s) : s.episode;
  return s;
}

bool BuildTrackerObservation(const TrackerObsConfig& cfg, const core::MachineState& s,
                             const TrackerTask& task, const TrackerProgress& progress,
                             double episode_progress, const core::AxisArray& prev_action,
                             float* out) {
  double o[kTrackerObsDim];
  int k = 0;
  for (int a = 0; a < 3; ++a) {
    const double span = cfg.norm_hi[a] - cfg.norm_lo[a];
    o[k++] = Clamp1(1.0 - 2.0 * (s.cyl_pos_m[a] - cfg.norm_lo[a]) / span);
  }
  for (int a = 0; a < 3; ++a) {
    const double v = s.cyl_vel_mps[a];  // encoder rate, + lengthening
    o[k++] = Clamp1(-v / (v >= 0 ? cfg.rate_limit_pos[a] : cfg.rate_limit_neg[a]));
  }
  o[k++] = std::sin(s.swing_rad);
  o[k++] = std::cos(s.swing_rad);
  const double w = s.swing_rate_radps;
  o[k++] = Clamp1(w / (w >= 0 ? cfg.rate_limit_pos[3] : cfg.rate_limit_neg[3]));
  for (int i = 0; i < 3; ++i) o[k++] = s.tip_pos_m[i] / cfg.position_norm_m;
  for (int i = 0; i < 3; ++i) o[k++] = s.tip_vel_mps[i] / cfg.velocity_scale_mps;
  const int last = int(task.points.size()) - 1;
  const int cur = progress.target_index();
  const int idx[3] = {cur, std::min(cur + 1, last), last};
  for (int n = 0; n < 3; ++n) {
    const Eigen::Vector3d e = task.points[idx[n]] - s.tip_pos_m;
    const double d = e.norm();
    const double gain = n == 0 && cfg.tracked_error_scale_m > 0
                            ? (d > 1e-12 ? std::tanh(d / cfg.tracked_error_scale_m) / d
                                         : 1.0 / cfg.tracked_error_scale_m)
                            : 1.0 / cfg.position_norm_m;
    for (int i = 0; i < 3; ++i) o[k++] = e[i] * gain;
  }
  o[k++] = progress.progress(task);
  o[k++] = std::min(progress.path_distance() / cfg.tube_norm_m, 10.0);
  o[k++] = cur == last ? 1.0 : 0.0;
  o[k++] = task.mode == TaskMode::kApproach ? 1.0 : 0.0;
  o[k++] = task.mode == TaskMode::kTransport ? 1.0 : 0.0;
  o[k++] = std::clamp(episode_progress, 0.0, 1.0);
  for (int a = 0; a < 4; ++a) o[k++] = Clamp1(prev_action[a]);
  o[k++] = s.bucket_pitch_rad / cfg.pitch_norm_rad;
  o[k++] = core::WrapAngle(task.target_pitch_rad) / cfg.pitch_norm_rad;
  o[k++] = core::AngleDiff(s.bucket_pitch_rad, task.target_pitch_rad) / cfg.pitch_norm_rad;
  o[k++] = Clamp1(s.bucket_pitch_rate_radps / cfg.pitch_rate_norm_radps);
  for (int i = 0; i < kTrackerObsDim; ++i)
    if (!std::isfinite(o[i])) return false;
  for (int i = 0; i < kTrackerObsDim; ++i) out[i] = float(o[i]);
  return true;
}

core::Command ActionFilter::Apply(const float* action) {
  core::Command c;
  c.mode = core::CommandMode::kVelocity;
  for (int a = 0; a < 4; ++a) {
    double x = std::isfinite(action[a]) ? Clamp1(double(action[a])) : 0.0;
    filtered_[a] += cfg_.smoothing * (x - filtered_[a]);
    if (!std::isfinite(filtered_[a])) filtered_[a] = 0.0;
    const double f = filtered_[a];
    c.value[a] = f * (f >= 0 ? cfg_.speed_limit_pos[a] : cfg_.speed_limit_neg[a]);
  }
  return c;
}

}  // namespace autodig::policy
