# The "real" machine, for the hardware emulator: the training machine (training.yaml) as a real
# unit differs from its model: dead zones and lags 10-20 % off (direction-specific), speed limits
# and stall loads a few % off. Geometry and the STM32's gains are the same machine's.
# SI units (m, s, rad, N); velocity-loop gains in the STM32's units (mm/s, deg/s).
# Command direction: positive boom/stick lengthen their cylinders, positive bucket SHORTENS the
# bucket cylinder, positive swing increases yaw.

linkage:
  # Triangle: L = l0 + encoder, L^2 = a^2 + b^2 - 2ab cos(theta), joint = offset + sign*theta.
  # Boom: lengthening lowers the boom, +1.13 rad at 80 mm to -0.17 rad at 190 mm.
  boom:
    a_m: 0.30
    b_m: 0.10
    l0_m: 0.18978553
    offset_rad: 2.23
    joint_sign: -1
    stroke_min_m: 0.080
    stroke_max_m: 0.190
  # Stick (MACHINE-FACTS): L = 250 mm + encoder, sides 420/120 mm, arm_joint = theta + 0.55.
  stick:
    a_m: 0.42
    b_m: 0.12
    l0_m: 0.25
    offset_rad: 0.55
    joint_sign: 1
    stroke_min_m: 0.060
    stroke_max_m: 0.220
  # Bucket four-bar in the arm_link x-z plane: lengthening opens the bucket,
  # 1.70 rad (curled) at 60 mm to ~4.30 rad (open) at 160 mm; transmission angles >= 45 deg.
  bucket:
    bucket_pivot_x_m: 0.35
    bucket_pivot_z_m: 0.0
    cylinder_base_x_m: 0.035
    cylinder_base_z_m: -0.020
    rocker_pivot_x_m: 0.326
    rocker_pivot_z_m: 0.036
    rocker_length_m: 0.084
    coupler_length_m: 0.048
    crank_length_m: 0.042
    crank_angle_offset_rad: -4.0758
    l0_m: 0.1769
    stroke_min_m: 0.060
    stroke_max_m: 0.160
    rocker_branch: -1
    crank_branch: -1
  swing_limit_rad: 1.9198621771937625   # 110 deg

hydraulics:
  # dead_zone: valve units; speed_limit: m/s (swing rad/s) at full valve, no load;
  # lag_s: first-order time constant; stall_load: opposing load that stops the motion
  # (N along the cylinder; swing N m).
  # Speed limits: fitted to the real machine's manual-mode sweeps (data/real-machine) by
  # `autodig identify --log assets/data/real-machine --base assets/machines/real.yaml`
  # (hold slopes, least squares per COMMAND direction: boom/stick + lengthens, bucket +
  # shortens), mm/s: boom 27.0 / 30.1, stick 46.1 / 53.1, bucket 48.1 shortening / 37.0
  # lengthening. The sweeps hold |joystick| >= 0.5, so they do not show the dead zones: those
  # are kept as they were (this emulator's design values, not measured) and enter the fit as
  # such. Lags and stall loads are not determined by the sweeps either and are unchanged.
  # `autodig sim --replay` of each sweep on this file matches the logged speeds at
  # |joystick| >= 0.9 within 15 % per axis and direction (tests/apps/replay_test.cc).
  boom:
    positive: {dead_zone: 0.185, speed_limit: 0.0270, lag_s: 0.115, stall_load: 8400}
    negative: {dead_zone: 0.150, speed_limit: 0.0301, lag_s: 0.140, stall_load: 6100}
    end_stop_min: 0.080
    end_stop_max: 0.190
    assist_speedup_max: 1.0
  stick:
    positive: {dead_zone: 0.120, speed_limit: 0.0461, lag_s: 0.092, stall_load: 6500}
    negative: {dead_zone: 0.205, speed_limit: 0.0531, lag_s: 0.105, stall_load: 4100}
    end_stop_min: 0.060
    end_stop_max: 0.220
    assist_speedup_max: 1.0
  bucket:
    positive: {dead_zone: 0.170, speed_limit: 0.0481, lag_s: 0.060, stall_load: 2800}
    negative: {dead_zone: 0.140, speed_limit: 0.0370, lag_s: 0.070, stall_load: 4300}
    end_stop_min: 0.060
    end_stop_max: 0.160
    assist_speedup_max: 1.0
  # Electric swing: u = +-1 (the STM32's 20 % drive limit) gives the rate limit.
  swing:
    positive: {dead_zone: 0.140, speed_limit: 0.33, lag_s: 0.29, stall_load: 55}
    negative: {dead_zone: 0.160, speed_limit: 0.36, lag_s: 0.21, stall_load: 63}
    end_stop_min: -1.9198621771937625
    end_stop_max: 1.9198621771937625
    assist_speedup_max: 1.0

controller:
  # [boom, stick, bucket, swing]
  manual_dead_zone: [0.15, 0.15, 0.15, 0.15]
  # Feedforward u = v_ref / ff_full_scale (mm/s, swing deg/s): gains 1/30, 1/60, 1/61, 1/50 (+)
  # and 1/30, 1/42.5, 1/36.5, 1/50 (-).
  ff_full_scale_pos: [30, 60, 61, 50]
  ff_full_scale_neg: [30, 42.5, 36.5, 50]
  kp: [0.003, 0.003, 0.003, 0.01]
  ki: [0, 0, 0, 0]
  command_timeout_s: 0.3
  reject_stale_seq: true
  swing_max_percent: 20
