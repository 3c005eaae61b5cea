#include "autodig/planning/ik.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlopt.hpp>
#include <random>
#include <string>
#include <vector>

#include "autodig/core/axes.h"

namespace autodig::planning {

bool JointBounds::Contains(const core::JointArray& q, double tol) const {
  for (std::size_t i = 0; i < core::kNumAxes; ++i)
    if (!(q[i] >= lower[i] - tol && q[i] <= upper[i] + tol)) return false;
  return true;
}

core::JointArray JointBounds::Clamp(const core::JointArray& q) const {
  core::JointArray out;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) out[i] = std::clamp(q[i], lower[i], upper[i]);
  return out;
}

core::JointArray JointBounds::Mid() const {
  core::JointArray out;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) out[i] = 0.5 * (lower[i] + upper[i]);
  return out;
}

JointBounds BoundsFromKinematics(const core::Kinematics& kin, const IkConfig& cfg) {
  JointBounds b;
  for (std::size_t i = 0; i < core::kNumAxes; ++i) {
    b.lower[i] = kin.lower()[i] + cfg.joint_margin_rad;
    b.upper[i] = kin.upper()[i] - cfg.joint_margin_rad;
  }
  const double swing = core::DegToRad(cfg.swing_limit_deg);
  b.lower[core::kSwing] = std::max(b.lower[core::kSwing], -swing);
  b.upper[core::kSwing] = std::min(b.upper[core::kSwing], swing);
  return b;
}

namespace {

struct Problem {
  const core::Kinematics* kin;
  Eigen::Vector3d target;
  double pitch = 0.0;
  double radius_sq = 0.0;  // phase-2 position constraint |e|^2 <= radius_sq
  int evaluations = 0;
};

core::JointArray ToJoints(const std::vector<double>& x) { return {x[0], x[1], x[2], x[3]}; }

// Phase 1: 0.5 |tip - target|^2.
double PositionCost(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* p = static_cast<Problem*>(data);
  ++p->evaluations;
  const core::JointArray q = ToJoints(x);
  const Eigen::Vector3d e = p->kin->Tip(q) - p->target;
  if (!grad.empty()) {
    const Eigen::Matrix4d j = p->kin->Jacobian(q);
    const Eigen::Vector4d g = j.topRows<3>().transpose() * e;
    for (int i = 0; i < 4; ++i) grad[i] = g[i];
  }
  return 0.5 * e.squaredNorm();
}

// Phase 2: 0.5 (pitch - target)^2 (shortest angle) ...
double PitchCost(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* p = static_cast<Problem*>(data);
  ++p->evaluations;
  const core::JointArray q = ToJoints(x);
  const double e = core::AngleDiff(p->kin->Pitch(q), p->pitch);
  if (!grad.empty()) {
    const Eigen::Matrix4d j = p->kin->Jacobian(q);
    for (int i = 0; i < 4; ++i) grad[i] = e * j(3, i);
  }
  return 0.5 * e * e;
}

// Phase 2a: 0.5 (|tip - target|^2 + (w pitch error)^2): exact where both are reachable.
constexpr double kPitchWeight = 0.05;  // [m/rad]
double PoseCost(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* p = static_cast<Problem*>(data);
  ++p->evaluations;
  const core::JointArray q = ToJoints(x);
  const core::FkResult fk = p->kin->Fk(q);
  const Eigen::Vector3d e = fk.tip - p->target;
  const double ep = kPitchWeight * core::AngleDiff(fk.pitch, p->pitch);
  if (!grad.empty()) {
    const Eigen::Matrix4d j = p->kin->Jacobian(q);
    const Eigen::Vector4d g =
        j.topRows<3>().transpose() * e + kPitchWeight * ep * j.row(3).transpose();
    for (int i = 0; i < 4; ++i) grad[i] = g[i];
  }
  return 0.5 * (e.squaredNorm() + ep * ep);
}

// Phase 2b: the pitch cost subject to |tip - target|^2 - radius^2 <= 0.
double PositionConstraint(const std::vector<double>& x, std::vector<double>& grad, void* data) {
  auto* p = static_cast<Problem*>(data);
  const core::JointArray q = ToJoints(x);
  const Eigen::Vector3d e = p->kin->Tip(q) - p->target;
  if (!grad.empty()) {
    const Eigen::Matrix4d j = p->kin->Jacobian(q);
    const Eigen::Vector4d g = 2.0 * j.topRows<3>().transpose() * e;
    for (int i = 0; i < 4; ++i) grad[i] = g[i];
  }
  return e.squaredNorm() - p->radius_sq;
}

// Runs one local solve; NLopt's roundoff/stop exceptions still leave its best point in x.
void RunLocal(nlopt::opt& opt, std::vector<double>* x) {
  double f = 0.0;
  try {
    opt.optimize(*x, f);
  } catch (const std::exception&) {
    // x holds the best point found; the caller re-evaluates it.
  }
}

std::string Fmt(const char* fmt, double a, double b = 0, double c = 0, double d = 0) {
  char buf[160];
  std::snprintf(buf, sizeof buf, fmt, a, b, c, d);
  return buf;
}

}  // namespace

IkSolver::IkSolver(const core::Kinematics& kin, JointBounds bounds, IkConfig cfg)
    : kin_(kin), bounds_(bounds), cfg_(cfg) {}

IkResult IkSolver::Solve(const Eigen::Vector3d& target, std::optional<double> pitch,
                         const std::optional<core::JointArray>& seed, bool require_pitch) const {
  const std::vector<double> lo(bounds_.lower.begin(), bounds_.lower.end());
  const std::vector<double> hi(bounds_.upper.begin(), bounds_.upper.end());
  Problem prob{&kin_, target};
  if (pitch) prob.pitch = *pitch;

  // Seeds: warm start, then the yaw that faces the target (the arm's plane contains the swing
  // axis) with mid-range arm joints, the same facing away, then seeded random restarts.
  std::vector<core::JointArray> seeds;
  if (seed) seeds.push_back(bounds_.Clamp(*seed));
  const Eigen::Vector3d& ax = kin_.swing_axis();
  const double facing = std::atan2(target.y() - ax.y(), target.x() - ax.x());
  for (double yaw : {facing, core::WrapAngle(facing + core::kPi)}) {
    core::JointArray q = bounds_.Mid();
    q[core::kSwing] = yaw;
    seeds.push_back(bounds_.Clamp(q));
  }
  std::mt19937_64 rng(static_cast<std::uint64_t>(cfg_.seed));
  for (int r = 0; r < cfg_.restarts; ++r) {
    core::JointArray q;
    for (std::size_t i = 0; i < core::kNumAxes; ++i)
      q[i] = std::uniform_real_distribution<double>(bounds_.lower[i], bounds_.upper[i])(rng);
    if (r % 2 == 0) q[core::kSwing] = std::clamp(facing, bounds_.lower[3], bounds_.upper[3]);
    seeds.push_back(q);
  }

  const double pos_tol = cfg_.position_tolerance_m;
  const double pitch_tol = core::DegToRad(cfg_.pitch_tolerance_deg);
  IkResult best;
  bool have_best = false;
  auto better = [&](const IkResult& a, const IkResult& b) {
    if (a.position_reachable != b.position_reachable) return a.position_reachable;
    if (!a.position_reachable) return a.position_residual_m < b.position_residual_m;
    return a.pitch_residual_rad < b.pitch_residual_rad;
  };

  for (const core::JointArray& s : seeds) {
    std::vector<double> x(s.begin(), s.end());
    nlopt::opt p1(nlopt::LD_SLSQP, 4);
    p1.set_lower_bounds(lo);
    p1.set_upper_bounds(hi);
    p1.set_min_objective(PositionCost, &prob);
    p1.set_xtol_abs(cfg_.xtol_rad);
    p1.set_ftol_abs(1e-14);
    p1.set_maxeval(cfg_.max_evaluations);
    RunLocal(p1, &x);
    core::JointArray q = bounds_.Clamp(ToJoints(x));
    double d1 = (kin_.Tip(q) - target).norm();

    if (pitch) {
      // Use the remaining freedom for the pitch without giving up more than a fifth of the
      // position tolerance beyond phase 1's residual: first the joint least-squares problem
      // (exact where both are reachable), then, if the pitch is still missed, the pitch under a
      // position constraint.
      const double radius = d1 + 0.2 * pos_tol;
      prob.radius_sq = radius * radius;
      auto pitch_err = [&](const core::JointArray& qq) {
        return std::abs(core::AngleDiff(kin_.Pitch(qq), *pitch));
      };
      auto run = [&](nlopt::vfunc f, bool constrained, const core::JointArray& from) {
        std::vector<double> x2(from.begin(), from.end());
        nlopt::opt o(nlopt::LD_SLSQP, 4);
        o.set_lower_bounds(lo);
        o.set_upper_bounds(hi);
        o.set_min_objective(f, &prob);
        if (constrained) o.add_inequality_constraint(PositionConstraint, &prob, 1e-10);
        o.set_xtol_abs(cfg_.xtol_rad);
        o.set_ftol_abs(1e-14);
        o.set_maxeval(cfg_.max_evaluations);
        RunLocal(o, &x2);
        const core::JointArray q2 = bounds_.Clamp(ToJoints(x2));
        const double d2 = (kin_.Tip(q2) - target).norm();
        if (d2 <= radius + 1e-7 && pitch_err(q2) <= pitch_err(q)) q = q2, d1 = d2;
      };
      run(PoseCost, false, q);
      if (pitch_err(q) > pitch_tol) run(PitchCost, true, q);
    }

    IkResult r;
    const core::FkResult fk = kin_.Fk(q);
    r.q = q;
    r.tip = fk.tip;
    r.pitch = fk.pitch;
    r.position_residual_m = d1;
    r.pitch_residual_rad = pitch ? std::abs(core::AngleDiff(fk.pitch, *pitch)) : 0.0;
    r.position_reachable = d1 <= pos_tol;
    r.pitch_reachable = r.pitch_residual_rad <= pitch_tol;
    if (!have_best || better(r, best)) best = r, have_best = true;
    if (best.position_reachable && best.pitch_reachable) break;
  }

  best.reachable = best.position_reachable && (!require_pitch || best.pitch_reachable);
  if (!best.position_reachable) {
    std::string at_limits;
    static const char* kNames[4] = {"boom", "stick", "bucket", "swing"};
    for (std::size_t i = 0; i < core::kNumAxes; ++i) {
      const double m = 1e-4;
      if (best.q[i] <= bounds_.lower[i] + m || best.q[i] >= bounds_.upper[i] - m)
        at_limits += std::string(at_limits.empty() ? "" : ", ") + kNames[i];
    }
    best.reason =
        Fmt("tip target (%.3f, %.3f, %.3f) m is out of reach: nearest reachable "
            "point at distance %.3f m",
            target.x(), target.y(), target.z(), best.position_residual_m);
    best.reason += Fmt(" (%.3f, %.3f, %.3f)", best.tip.x(), best.tip.y(), best.tip.z());
    if (!at_limits.empty()) best.reason += ", limited by " + at_limits;
  } else if (require_pitch && !best.pitch_reachable) {
    best.reason =
        Fmt("pitch %.1f deg is not reachable at this tip position: best %.1f deg "
            "(residual %.1f deg)",
            core::RadToDeg(*pitch), core::RadToDeg(best.pitch),
            core::RadToDeg(best.pitch_residual_rad));
  }
  return best;
}

}  // namespace autodig::planning
