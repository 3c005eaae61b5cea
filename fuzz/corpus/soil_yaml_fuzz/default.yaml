# Soil model defaults (sim/soil, SOIL-MODEL.md). Units: m, kg, s, Pa; angles in degrees (_deg).
# Machine frame: X forward, Y left, Z up, origin at the swing axis on the base.
pool:
  x_min: 0.35
  x_max: 1.75
  y_min: -0.85
  y_max: 1.35
  floor_z: -1.0
  cell_size: 0.025        # 56 x 88 cells; must match the <hfield> in assets/scene.xml
  height_quantum: 0.0001  # exact integer mass accounting
  max_height: 0.6         # hfield normalisation
material:                 # loose dry sand
  density: 1500.0
  friction_angle_deg: 35.0
  tool_friction_angle_deg: 22.0
  cohesion: 0.0
  adhesion: 0.0
  repose_angle_deg: 35.0
  gravity: 9.81
bucket:
  width: 0.25
  # Side profile in bucket_link (x: pivot -> teeth, z: toward the cavity): T, heel, back,
  # back, rear lip J. The mouth J-T is level at kinematic pitch 135 deg, the real machine's
  # full-curl carry pitch (a guess: the real bucket's geometry is not published).
  profile_x: [0.20, 0.172, 0.120, 0.075, 0.075]
  profile_z: [0.0, 0.156, 0.198, 0.182, 0.125]
  heap_angle_deg: 45.0      # 1:1 heap (ISO 7451): struck 3.03 L, heaped 4.99 L = 7.48 kg
  lip_samples: 10
  spill_time_constant: 0.2
  spill_offset: 0.0375
  engaged_depth: 0.005
fee:
  enabled: true
  velocity_epsilon: 0.004
  min_rake_deg: 10.0
  max_rake_deg: 90.0
  max_depth: 0.2
  max_force: 1500.0
  filter_time_constant: 0.04
  max_force_rate: 2000.0
  surcharge_factor: 0.0     # the pushed heap is in the cutting depth already
  bulldoze_coefficient: 100000.0
relax:
  passes_per_step: 2
  max_cells_per_pass: 256
# Bed of the truck in assets/scene.xml, centred under the unloading target of every catalog of
# the paper's runs, (-0.2, -0.9, 0.1) (MACHINE-FACTS; assets/planning/planner.yaml): the bed
# spans about 0.65-1.16 m from the swing axis. The truck's real pose and bed size are not
# published; the bed size is the scene's.
truck:
  center_x: -0.2
  center_y: -0.9
  length_x: 0.6
  width_y: 0.5
  floor_z: -0.42
  rim_z: -0.22
  tare_mass: 0.0
scale:                      # paper: 500-kg scale, 0.05-kg display division
  capacity: 500.0
  division: 0.05
reset:                      # paper: soil reset to 0.30 m above the pool floor
  level_height: 0.30
  roughness_rms: 0.003
  roughness_smoothing_cells: 2
  central_depression_x: 1.05
  central_depression_y: 0.25
  central_depression_radius: 0.30
  central_depression_depth: 0.12
mass_check_interval: 0
