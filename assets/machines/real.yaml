# The "real" machine, for the hardware emulator: the training machine (training.yaml) as a real
# unit differs from its model: dead zones and lags 10-20 % off (direction-specific), speed limits
# and stall loads a few % off. Geometry and the STM32's gains are the same machine's.
# SI units (m, s, rad, N); velocity-loop gains in the STM32's units (mm/s, deg/s).
# Command direction: positive boom/stick lengthen their cylinders, positive bucket SHORTENS the
# bucket cylinder, positive swing increases yaw.

linkage:
  # The real machine's sensor maps (MACHINE-FACTS "From sensors to joint angles"): the runtime
  # uses each reported angle [rad] directly as the URDF joint value. Boom and bucket: polynomial
  # fits to the logged sweeps in assets/data/real-machine, joint = c0 + c1 e + c2 e^2 (e encoder
  # [m]), as `autodig calibrate --sweeps assets/data/real-machine` writes them (straight lines:
  # the sweeps do not cover the strokes' lower ends, so a quadratic would be extrapolated).
  # Boom: angle = 0.62118 L - 41.040 deg (L mm; RMS 0.83 deg over 97-198 mm); grows with the
  # cylinder; 80-190 mm (firmware stroke).
  boom:
    coeffs: [-0.7162793, 10.841684, 0.0]
    stroke_min_m: 0.080
    stroke_max_m: 0.190
  # Stick: L = 250 mm + encoder, sides 420/120 mm, arm_joint = 180 deg - theta, 60-220 mm.
  stick:
    a_m: 0.42
    b_m: 0.12
    l0_m: 0.25
    offset_rad: 3.141592653589793
    joint_sign: -1
    stroke_min_m: 0.060
    stroke_max_m: 0.220
  # Bucket: angle = 275.098 - 0.99148 L deg (RMS 2.7 deg over 86-170 mm, ~7 deg of pot
  # hysteresis); falls with the cylinder (short = open, long = curled); 60-160 mm.
  bucket:
    coeffs: [4.8013715, -17.304576, 0.0]
    stroke_min_m: 0.060
    stroke_max_m: 0.160
  # The runtime's normalized cylinder units (n = +1 at the short end): Fixed Dig / Fixed Dump.
  normalized:
    lo_m: [0.070, 0.060, 0.060]
    hi_m: [0.190, 0.210, 0.170]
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
    overtravel: 0.008        # past the firmware limit, as the real sweeps reach
    assist_speedup_max: 1.0
  stick:
    positive: {dead_zone: 0.120, speed_limit: 0.0461, lag_s: 0.092, stall_load: 6500}
    negative: {dead_zone: 0.205, speed_limit: 0.0531, lag_s: 0.105, stall_load: 4100}
    end_stop_min: 0.060
    end_stop_max: 0.220
    overtravel: 0.014        # past the firmware limit, as the real sweeps reach
    assist_speedup_max: 1.0
  bucket:
    positive: {dead_zone: 0.170, speed_limit: 0.0481, lag_s: 0.060, stall_load: 2800}
    negative: {dead_zone: 0.140, speed_limit: 0.0370, lag_s: 0.070, stall_load: 4300}
    end_stop_min: 0.060
    end_stop_max: 0.160
    overtravel: 0.010        # past the firmware limit, as the real sweeps reach
    assist_speedup_max: 1.0
  # Electric swing (see training.yaml): the firmware's 0.34 rad/s reference cap; full drive a
  # few % off the feedforward's 50 deg/s.
  swing:
    positive: {dead_zone: 0.140, speed_limit: 0.34, full_valve_speed: 0.84, lag_s: 0.29, stall_load: 55}
    negative: {dead_zone: 0.160, speed_limit: 0.34, full_valve_speed: 0.90, lag_s: 0.21, stall_load: 63}
    end_stop_min: -1.9198621771937625
    end_stop_max: 1.9198621771937625
    assist_speedup_max: 1.0

controller:
  # [boom, stick, bucket, swing]
  manual_dead_zone: [0.15, 0.15, 0.15, 0.15]
  # Feedforward u = v_ref / ff_full_scale (mm/s, swing deg/s) per COMMAND direction, which is
  # the sign of the firmware's loop target (boom/stick: -1000 x the wire reference, positive
  # lengthening; bucket: +1000 x the reference, positive shortening): boom 1/30 both ways,
  # stick 1/60 lengthening and 1/42.5 shortening, bucket 1/61 shortening and 1/36.5
  # lengthening, swing 1/50 (checked against the firmware's own loop test).
  ff_full_scale_pos: [30, 60, 61, 50]
  ff_full_scale_neg: [30, 42.5, 36.5, 50]
  kp: [0.003, 0.003, 0.003, 0.01]
  ki: [0, 0, 0, 0]
  command_timeout_s: 0.3
  reject_stale_seq: true
  swing_max_percent: 20
  swing_reference_max_radps: 0.34
