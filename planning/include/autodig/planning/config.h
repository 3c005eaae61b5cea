// Planner configuration (assets/planning/planner.yaml). Plain structs, defaults = the paper's
// values (core/config.h conventions: unknown keys and out-of-range values are errors).
#pragma once

#include <array>
#include <string>

#include "autodig/core/config.h"

namespace autodig::planning {

// Target g -> pre-dig goal: the approach offset, then the execution filters of the integrated
// runs, then reachability (see PreDigGoal()).
struct PreDigConfig {
  // "offline": radial_offset_m outward about the swing axis and vertical_offset_m up (offline
  // target-stability study). "physical": X/Y kept, physical_z_offset_m added (physical runs).
  std::string mode = "physical";
  double radial_offset_m = 0.2723;
  double vertical_offset_m = 0.5957;
  double physical_z_offset_m = 0.6;
  // Execution filters of the integrated runs (applied after the offset, in this order).
  bool apply_execution_filters = true;
  // Pool inner edges in the machine root frame [m], and the margin kept from them.
  std::array<double, 2> pool_x_m{0.35, 1.75};
  std::array<double, 2> pool_y_m{-0.85, 1.35};
  double pool_margin_m = 0.15;
  double min_x_m = 0.9;
  double max_z_m = -0.2;
  // Unreachable goals: clip to the nearest reachable tip position if it lies within
  // max_clip_distance_m, otherwise reject. With clip off every unreachable goal is rejected.
  bool clip_to_reachable = true;
  double max_clip_distance_m = 0.30;

  template <class A>
  void Serialize(A* a) {
    a->Visit("mode", &mode, std::vector<std::string>{"offline", "physical"});
    a->Visit("radial_offset_m", &radial_offset_m, -2.0, 2.0);
    a->Visit("vertical_offset_m", &vertical_offset_m, -2.0, 2.0);
    a->Visit("physical_z_offset_m", &physical_z_offset_m, -2.0, 2.0);
    a->Visit("apply_execution_filters", &apply_execution_filters);
    a->Visit("pool_x_m", &pool_x_m, -5.0, 5.0);
    a->Visit("pool_y_m", &pool_y_m, -5.0, 5.0);
    a->Visit("pool_margin_m", &pool_margin_m, 0.0, 1.0);
    a->Visit("min_x_m", &min_x_m, -5.0, 5.0);
    a->Visit("max_z_m", &max_z_m, -5.0, 5.0);
    a->Visit("clip_to_reachable", &clip_to_reachable);
    a->Visit("max_clip_distance_m", &max_clip_distance_m, 0.0, 5.0);
  }
};

// Three-point references and the per-mode pitch and tolerances.
struct WaypointConfig {
  // Target bucket pitch [deg] per task mode (signed bucket-axis angle, see core::MachineState).
  double approach_pitch_deg = 70.0;
  double transport_pitch_deg = 180.0;
  // Arrival tolerances on the tooth-tip distance [m].
  double intermediate_tolerance_m = 0.40;
  double endpoint_tolerance_m = 0.25;
  // Unloading location in the machine root frame [m] and its radius [m].
  std::array<double, 3> unload_xyz_m{-0.2, -0.9, 0.1};
  double unload_radius_m = 0.25;

  template <class A>
  void Serialize(A* a) {
    a->Visit("approach_pitch_deg", &approach_pitch_deg, -180.0, 180.0);
    a->Visit("transport_pitch_deg", &transport_pitch_deg, -180.0, 180.0);
    a->Visit("intermediate_tolerance_m", &intermediate_tolerance_m, 1e-4, 5.0);
    a->Visit("endpoint_tolerance_m", &endpoint_tolerance_m, 1e-4, 5.0);
    a->Visit("unload_xyz_m", &unload_xyz_m, -5.0, 5.0);
    a->Visit("unload_radius_m", &unload_radius_m, 0.0, 5.0);
  }
};

// Inverse kinematics (NLopt SLSQP on the URDF Jacobian, box bounds = joint ranges).
struct IkConfig {
  // Swing limit [deg] (MACHINE-FACTS: +-110 deg).
  double swing_limit_deg = 110.0;
  // Joint-range shrink [rad] kept from the stroke-derived limits, so that solutions are not
  // exactly at the end stops.
  double joint_margin_rad = 0.0;
  // A target counts as reachable when the position residual is at most this [m] ...
  double position_tolerance_m = 1e-3;
  // ... and (only where a pitch is required) the pitch residual at most this [deg].
  double pitch_tolerance_deg = 1.0;
  // Random restarts besides the warm start and the analytic seeds; their seed.
  int restarts = 6;
  long long seed = 1;
  int max_evaluations = 400;
  double xtol_rad = 1e-9;

  template <class A>
  void Serialize(A* a) {
    a->Visit("swing_limit_deg", &swing_limit_deg, 0.0, 180.0);
    a->Visit("joint_margin_rad", &joint_margin_rad, 0.0, 0.5);
    a->Visit("position_tolerance_m", &position_tolerance_m, 1e-6, 0.1);
    a->Visit("pitch_tolerance_deg", &pitch_tolerance_deg, 1e-4, 90.0);
    a->Visit("restarts", &restarts, 0, 100);
    a->Visit("seed", &seed, 0LL);
    a->Visit("max_evaluations", &max_evaluations, 10, 100000);
    a->Visit("xtol_rad", &xtol_rad, 0.0, 1e-2);
  }
};

// Damped-least-squares tooth-tip controller (the paper's Table II baseline).
struct DlsConfig {
  // Tip velocity reference = position_gain * error, capped at max_tip_speed_mps. Not given by
  // the paper; chosen so that a 10-cm move takes about the paper's 1.93 s.
  double position_gain_per_s = 1.0;
  double max_tip_speed_mps = 0.10;
  // Damping lambda of J^T (J J^T + lambda^2 I)^-1 on the position rows [m/rad].
  double damping = 0.05;
  // Pitch held in the position task's null space (never at the cost of position), toward the
  // reference given to Step() (the initial pitch in the Table II protocol).
  bool hold_pitch = true;
  double pitch_gain_per_s = 1.0;
  // Damping of the null-space pitch task [rad/rad].
  double pitch_damping = 0.1;
  // Zero command once the tip is this close to the target [m].
  double stop_radius_m = 0.005;
  // Velocity-mode dead zone handling (normalized units a = command / limit of its direction,
  // D = min(dead_zone_margin * d_dz, 1) as in the tracker's reward):
  //  "compensate": a -> sign(a) (D + |a| (1 - D)), the inverse of a dead zone followed by a
  //                linear valve, so that small corrections still move the tip;
  //  "lift":       |a| < D -> sign(a) D (other commands unchanged);
  //  "off":        commands as the DLS law gives them (they stall in the dead zone).
  // Axes whose |a| is below lift_floor * max |a| are zeroed instead, so that tiny components do
  // not all jump to the dead-zone edge.
  std::string dead_zone = "compensate";
  double dead_zone_margin = 1.1;
  double lift_floor = 0.1;

  template <class A>
  void Serialize(A* a) {
    a->Visit("position_gain_per_s", &position_gain_per_s, 0.0, 100.0);
    a->Visit("max_tip_speed_mps", &max_tip_speed_mps, 1e-4, 5.0);
    a->Visit("damping", &damping, 0.0, 10.0);
    a->Visit("hold_pitch", &hold_pitch);
    a->Visit("pitch_gain_per_s", &pitch_gain_per_s, 0.0, 100.0);
    a->Visit("pitch_damping", &pitch_damping, 0.0, 10.0);
    a->Visit("stop_radius_m", &stop_radius_m, 0.0, 1.0);
    a->Visit("dead_zone", &dead_zone, std::vector<std::string>{"compensate", "lift", "off"});
    a->Visit("dead_zone_margin", &dead_zone_margin, 1.0, 10.0);
    a->Visit("lift_floor", &lift_floor, 0.0, 1.0);
  }
};

struct PlannerConfig {
  PreDigConfig pre_dig;
  WaypointConfig waypoints;
  IkConfig ik;
  DlsConfig dls;

  template <class A>
  void Serialize(A* a) {
    a->Visit("pre_dig", &pre_dig);
    a->Visit("waypoints", &waypoints);
    a->Visit("ik", &ik);
    a->Visit("dls", &dls);
  }
};

// assets/planning/planner.yaml.
PlannerConfig LoadPlannerConfig(const std::string& path);
// Same from YAML text; `name` stands for the file in errors.
PlannerConfig LoadPlannerConfigFromString(const std::string& yaml, const std::string& name);
PlannerConfig DefaultPlannerConfig();

}  // namespace autodig::planning
