// Reachability and inverse kinematics of the tooth tip (position, optionally bucket pitch)
// within the stroke-derived joint ranges and the swing limit. NLopt SLSQP with box bounds on
// the URDF Jacobian: a warm start, analytic seeds and seeded random restarts; best kept.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "autodig/core/kinematics.h"
#include "autodig/planning/config.h"

namespace autodig::hydraulics {
class Linkage;
}

namespace autodig::planning {

// Box of the machine joint vector [boom, stick, bucket, yaw] [rad].
struct JointBounds {
  core::JointArray lower{};
  core::JointArray upper{};
  bool Contains(const core::JointArray& q, double tol = 1e-9) const;
  core::JointArray Clamp(const core::JointArray& q) const;
  core::JointArray Mid() const;
};
// Joint ranges of boom/stick/bucket from the linkage's cylinder strokes (the mapping is
// monotone, so the stroke ends give the joint ends), yaw within +-swing_limit_deg; shrunk by
// joint_margin_rad.
JointBounds BoundsFromLinkage(const hydraulics::Linkage& linkage, const IkConfig& cfg);
// The URDF's joint limits (the stroke ranges with a small margin), yaw within
// +-swing_limit_deg; shrunk by joint_margin_rad. For code that has no linkage at hand.
JointBounds BoundsFromKinematics(const core::Kinematics& kin, const IkConfig& cfg);

struct IkResult {
  // Best joint vector found (always within the bounds) and where it puts the tip.
  core::JointArray q{};
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();
  double pitch = 0.0;
  // |tip - target| [m] and |shortest-angle pitch - target pitch| [rad] (0 without a pitch).
  double position_residual_m = 0.0;
  double pitch_residual_rad = 0.0;
  bool position_reachable = false;
  bool pitch_reachable = false;
  // Position (and, where requested, pitch) within the tolerances.
  bool reachable = false;
  // Empty when reachable; otherwise says what was missed and by how much.
  std::string reason;
};

class IkSolver {
 public:
  IkSolver(const core::Kinematics& kin, JointBounds bounds, IkConfig cfg = {});

  // Tip position first (nearest reachable point when the target is out of reach), then the
  // pitch as well as possible without giving up position. `seed` warm-starts the search.
  // `require_pitch`: whether a pitch miss makes the result unreachable.
  IkResult Solve(const Eigen::Vector3d& target, std::optional<double> pitch = std::nullopt,
                 const std::optional<core::JointArray>& seed = std::nullopt,
                 bool require_pitch = false) const;

  const JointBounds& bounds() const { return bounds_; }
  const core::Kinematics& kinematics() const { return kin_; }
  const IkConfig& config() const { return cfg_; }

 private:
  const core::Kinematics& kin_;
  JointBounds bounds_;
  IkConfig cfg_;
};

}  // namespace autodig::planning
