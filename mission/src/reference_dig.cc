#include "autodig/mission/reference_dig.h"

#include <cmath>
#include <cstdio>

#include "autodig/planning/config.h"
#include "autodig/planning/plan.h"

namespace autodig::mission {
namespace {

// The bucket's vertical plane at yaw psi about the swing axis.
struct Plane {
  Eigen::Vector2d axis;  // swing axis (x, y) [m]
  double psi = 0;        // yaw [rad]
  Eigen::Vector3d At(double r, double z) const {
    return {axis.x() + r * std::cos(psi), axis.y() + r * std::sin(psi), z};
  }
  double Radius(const Eigen::Vector3d& p) const {
    return (p.head<2>() - axis).dot(Eigen::Vector2d(std::cos(psi), std::sin(psi)));
  }
};

// Teeth minus pivot for a bucket at pitch `pitch` in `plane`, from the URDF tip offset `off`
// (bucket frame: x pivot -> teeth, z completing the frame).
Eigen::Vector3d TipOffset(const Plane& plane, const Eigen::Vector3d& off, double pitch) {
  const Eigen::Vector3d u(std::cos(plane.psi), std::sin(plane.psi), 0.0);
  const Eigen::Vector3d xb = std::cos(pitch) * u + Eigen::Vector3d(0, 0, -std::sin(pitch));
  const Eigen::Vector3d zb = std::sin(pitch) * u + Eigen::Vector3d(0, 0, std::cos(pitch));
  return off.x() * xb + off.z() * zb;
}

Eigen::Vector3d BucketTipOffset(const core::Kinematics& kin, const core::JointArray& q) {
  const core::FkResult fk = kin.Fk(q);
  return fk.bucket_rot.transpose() * (fk.tip - fk.bucket_pivot);
}

// Solves every pose in order (each seeded by the previous solution) and fills the waypoints.
// Every pose must be reachable in position within `max_residual_m` (< 0: the IK tolerance);
// the pitch is an objective that may be missed by up to `max_pitch_miss` (the curl range limits
// it near the edges of the workspace).
void Solve(const planning::IkSolver& ik, const hydraulics::Linkage& linkage,
           const core::JointArray& start, const std::vector<double>& speed, double max_residual_m,
           double max_pitch_miss, PlannedPath* path) {
  core::JointArray seed = start;
  for (std::size_t i = 0; i < path->poses.size(); ++i) {
    PlannedPose& p = path->poses[i];
    const planning::IkResult r = ik.Solve(p.tip, p.pitch, seed, /*require_pitch=*/false);
    p.q = r.q;
    p.residual_m = r.position_residual_m;
    p.pitch_miss = r.pitch_residual_rad;
    const bool pos_ok =
        max_residual_m < 0 ? r.position_reachable : r.position_residual_m <= max_residual_m;
    if (!pos_ok || r.pitch_residual_rad > max_pitch_miss) {
      char b[320];
      std::snprintf(b, sizeof b,
                    "pose %zu '%s' at (%.3f, %.3f, %.3f) pitch %.1f deg: position miss %.3f m, "
                    "pitch miss %.1f deg (%s)",
                    i, p.label.c_str(), p.tip.x(), p.tip.y(), p.tip.z(), core::RadToDeg(p.pitch),
                    r.position_residual_m, core::RadToDeg(r.pitch_residual_rad), r.reason.c_str());
      path->error = b;
      path->ok = false;
      return;
    }
    seed = r.q;
    path->waypoints.push_back(WaypointFromJoints(linkage, r.q, speed[i], p.label));
  }
  path->ok = true;
}

}  // namespace

JointWaypoint WaypointFromJoints(const hydraulics::Linkage& linkage, const core::JointArray& q,
                                 double speed_scale, const std::string& label) {
  JointWaypoint w;
  for (std::size_t a = 0; a < core::kNumCylinders; ++a)
    w.pos[a] = linkage.CylinderFromJoint(core::Axis(a), q[a]);
  w.pos[core::kSwing] = q[core::kSwing];
  w.speed_scale = speed_scale;
  w.label = label;
  return w;
}

namespace {
PlannedPath PlanReferenceDigAt(const ReferenceDigConfig& c, const planning::IkSolver& ik,
                               const hydraulics::Linkage& linkage, const Eigen::Vector2d& target_xy,
                               double surface_z, const core::JointArray& start) {
  const core::Kinematics& kin = ik.kinematics();
  Plane plane;
  plane.axis = kin.swing_axis().head<2>();
  plane.psi = std::atan2(target_xy.y() - plane.axis.y(), target_xy.x() - plane.axis.x());
  const double r_t = (target_xy - plane.axis).norm();
  const Eigen::Vector3d off = BucketTipOffset(kin, start);
  const double a_entry = core::DegToRad(c.entry_pitch_deg);
  const double a_drag = core::DegToRad(c.drag_end_pitch_deg);
  const double a_carry = core::DegToRad(c.carry_pitch_deg);
  const double r_e = r_t + c.entry_offset_m, r_end = r_e - c.drag_m;
  const double z_cut = surface_z - c.depth_m;

  PlannedPath path;
  std::vector<double> speed;
  auto add = [&](const Eigen::Vector3d& tip, double pitch, double s, const char* label) {
    PlannedPose p;
    p.tip = tip;
    p.pitch = pitch;
    p.label = label;
    path.poses.push_back(p);
    speed.push_back(s);
  };
  add(plane.At(r_e, surface_z + c.entry_clearance_m), a_entry, 1.0, "above");
  const double r_p = r_e - 0.02;
  add(plane.At(r_p, z_cut), a_entry, c.penetrate_speed_scale, "penetrate");
  const int n = std::max(1, int(std::ceil((r_p - r_end) / c.spacing_m)));
  for (int k = 1; k <= n; ++k) {
    const double u = double(k) / n;
    add(plane.At(r_p + u * (r_end - r_p), z_cut), a_entry + u * (a_drag - a_entry),
        c.drag_speed_scale, "drag");
  }
  // Curl about the pivot (raised a little): the teeth sweep up through the soil into the mouth.
  const Eigen::Vector3d pivot0 = path.poses.back().tip - TipOffset(plane, off, a_drag);
  const int m =
      std::max(1, int(std::ceil(std::abs(a_carry - a_drag) / core::DegToRad(c.curl_step_deg))));
  for (int k = 1; k <= m; ++k) {
    const double u = double(k) / m;
    const double a = a_drag + u * (a_carry - a_drag);
    const Eigen::Vector3d pivot = pivot0 + Eigen::Vector3d(0, 0, u * c.curl_raise_m);
    add(pivot + TipOffset(plane, off, a), a, c.drag_speed_scale, "curl");
  }
  Eigen::Vector3d lift = path.poses.back().tip;
  lift.z() += c.lift_m;
  add(lift, a_carry, 1.0, "lift");
  Solve(ik, linkage, start, speed, -1.0, core::DegToRad(c.max_pitch_miss_deg), &path);
  return path;
}
}  // namespace

PlannedPath PlanReferenceDig(const ReferenceDigConfig& c, const planning::IkSolver& ik,
                             const hydraulics::Linkage& linkage, const Eigen::Vector2d& target_xy,
                             double surface_z, const core::JointArray& start) {
  // Near the edge of the workspace an operator digs a little closer in (or, near the machine,
  // a little farther out): the whole dig moves radially, nearest offsets first, until every
  // pose is reachable.
  const Eigen::Vector2d axis = ik.kinematics().swing_axis().head<2>();
  const Eigen::Vector2d out = target_xy - axis;
  const double r = out.norm();
  PlannedPath first;
  bool have_first = false;
  for (double drag_scale : {1.0, 2.0 / 3.0, 1.0 / 3.0}) {
    ReferenceDigConfig cc = c;
    cc.drag_m = c.drag_m * drag_scale;
    for (int k = 0;; ++k) {
      // 0, +step, -step, +2 step, ... (positive: toward the axis).
      const double pull = ((k + 1) / 2) * c.pull_in_step_m * (k % 2 ? 1.0 : -1.0);
      if (std::abs(pull) > c.max_pull_in_m + 1e-9) break;
      if (pull >= r) continue;
      const Eigen::Vector2d xy =
          r > 1e-9 ? Eigen::Vector2d(axis + out * ((r - pull) / r)) : target_xy;
      PlannedPath p = PlanReferenceDigAt(cc, ik, linkage, xy, surface_z, start);
      if (p.ok) {
        p.pulled_in_m = pull;
        p.drag_m = cc.drag_m;
        return p;
      }
      if (!have_first) {
        first = std::move(p);
        have_first = true;
      }
      if (!(c.pull_in_step_m > 0)) break;
    }
    if (!(c.drag_m > 0)) break;
  }
  char note[96];
  std::snprintf(note, sizeof note,
                " (also with the dig moved radially by up to %.3f m, and with a third of the "
                "drag)",
                c.max_pull_in_m);
  first.error += note;
  return first;
}

PlannedPath PlanCarry(const CarryConfig& c, const planning::IkSolver& ik,
                      const hydraulics::Linkage& linkage, const core::JointArray& start) {
  const core::Kinematics& kin = ik.kinematics();
  const core::FkResult fk0 = kin.Fk(start);
  const Eigen::Vector3d off = fk0.bucket_rot.transpose() * (fk0.tip - fk0.bucket_pivot);
  const Eigen::Vector2d axis = kin.swing_axis().head<2>();
  const Eigen::Vector3d p1(c.dump_pivot_xyz[0], c.dump_pivot_xyz[1], c.dump_pivot_xyz[2]);
  const double psi0 = start[core::kSwing];
  const double psi1 = std::atan2(p1.y() - axis.y(), p1.x() - axis.x());
  Plane plane0{axis, psi0};
  const double r0 = plane0.Radius(fk0.bucket_pivot), z0 = fk0.bucket_pivot.z();
  const double r1 = (p1.head<2>() - axis).norm(), z1 = p1.z();
  const double a0 = fk0.pitch < 0 ? fk0.pitch + 2 * core::kPi : fk0.pitch;
  const double a1 = core::DegToRad(c.carry_pitch_deg);
  PlannedPath path;
  std::vector<double> speed;
  for (int k = 1; k <= c.steps; ++k) {
    const double u = double(k) / c.steps;
    Plane pl{axis, psi0 + u * (psi1 - psi0)};
    const double a = a0 + u * (a1 - a0);
    PlannedPose p;
    p.tip = pl.At(r0 + u * (r1 - r0), z0 + u * (z1 - z0)) + TipOffset(pl, off, a);
    p.pitch = a;
    p.label = k == c.steps ? "over_truck" : "carry";
    path.poses.push_back(p);
    speed.push_back(c.speed_scale);
  }
  Solve(ik, linkage, start, speed, c.max_residual_m, core::kPi, &path);
  return path;
}

PreDigPose PlanPreDigPose(const Eigen::Vector3d& target, const planning::IkSolver& ik) {
  PreDigPose out;
  const planning::GoalResult g = planning::PreDigGoal(target, ik, planning::DefaultPlannerConfig());
  out.ok = g.ok;
  out.reason = g.reason;
  out.q = g.ik.q;
  out.tip = g.ik.tip;
  return out;
}

}  // namespace autodig::mission
