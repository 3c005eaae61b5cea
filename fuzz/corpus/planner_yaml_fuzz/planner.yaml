# Planner defaults (planning::PlannerConfig): pre-dig goal, three-point references, IK, and the
# DLS baseline controller. Values are the paper's unless marked as this implementation's choice.
pre_dig:
  # physical: keep X/Y, add physical_z_offset_m (physical runs); offline: radial + vertical offset
  mode: physical
  radial_offset_m: 0.2723
  vertical_offset_m: 0.5957
  physical_z_offset_m: 0.6
  apply_execution_filters: true
  pool_x_m: [0.35, 1.75]
  pool_y_m: [-0.85, 1.35]
  pool_margin_m: 0.15
  min_x_m: 0.9
  max_z_m: -0.2
  clip_to_reachable: true
  max_clip_distance_m: 0.30        # implementation choice
waypoints:
  approach_pitch_deg: 70.0
  transport_pitch_deg: 180.0
  intermediate_tolerance_m: 0.40
  endpoint_tolerance_m: 0.25
  unload_xyz_m: [-0.2, -0.9, 0.1]
  unload_radius_m: 0.25
ik:
  swing_limit_deg: 110.0
  joint_margin_rad: 0.0
  position_tolerance_m: 0.001
  pitch_tolerance_deg: 1.0
  restarts: 6
  seed: 1
  max_evaluations: 400
  xtol_rad: 1.0e-9
dls:                               # gains: implementation choices (the paper gives none)
  position_gain_per_s: 1.0
  max_tip_speed_mps: 0.10
  damping: 0.05
  hold_pitch: true
  pitch_gain_per_s: 1.0
  pitch_damping: 0.1
  stop_radius_m: 0.005
  dead_zone: compensate            # compensate | lift | off
  dead_zone_margin: 1.1
  lift_floor: 0.1
