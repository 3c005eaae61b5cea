# The training machine: the scaled excavator of MACHINE-FACTS.md with the paper's identified
# speed limits. SI units (m, s, rad, N); velocity-loop gains in the STM32's units (mm/s, deg/s).
# Loaded by hydraulics::LoadMachineParams: unknown keys and out-of-range values are errors.
# Command direction (sign of actions, valves, v_ref and of `positive`/`negative` below):
# positive boom/stick lengthen their cylinders, positive bucket SHORTENS the bucket cylinder,
# positive swing increases yaw. Positions and end stops are encoder readings / yaw.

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
  # Speed limits: the paper's magnitudes (boom 35.1/18.5, stick 44.4/35.7, bucket 34.2/41.9
  # mm/s, sign unstated), each put on the direction the evidence says: the real sweeps
  # (data/real-machine) are faster shortening than lengthening on all three cylinders (boom
  # 29.7/25.8, stick 52.3/44.2, bucket 44.7/36.8 mm/s), and so is the firmware's velocity-loop
  # feedforward (full scale stick 60 shortening / 42.5 lengthening, bucket 61 / 36.5). So the
  # larger limit is the shortening one everywhere: boom 35.1 shortening / 18.5 lengthening,
  # stick 44.4 / 35.7, bucket 41.9 / 34.2. For boom and stick this is the paper's sign read in
  # the velocity schema (positive shortens); for the bucket it is not (read in either schema,
  # its +34.2 would be shortening, the slower direction of the sweeps): the data win there.
  # `positive` / `negative` are COMMAND directions: boom/stick + lengthens, bucket + shortens.
  boom:
    positive: {dead_zone: 0.16, speed_limit: 0.0185, lag_s: 0.10, stall_load: 9000}
    negative: {dead_zone: 0.13, speed_limit: 0.0351, lag_s: 0.12, stall_load: 6500}
    end_stop_min: 0.080
    end_stop_max: 0.190
    overtravel: 0.008        # past the firmware limit, as the real sweeps reach
    assist_speedup_max: 1.0
  stick:
    positive: {dead_zone: 0.14, speed_limit: 0.0357, lag_s: 0.08, stall_load: 6000}
    negative: {dead_zone: 0.18, speed_limit: 0.0444, lag_s: 0.09, stall_load: 4400}
    end_stop_min: 0.060
    end_stop_max: 0.220
    overtravel: 0.014        # past the firmware limit, as the real sweeps reach
    assist_speedup_max: 1.0
  bucket:
    positive: {dead_zone: 0.15, speed_limit: 0.0419, lag_s: 0.07, stall_load: 3000}
    negative: {dead_zone: 0.12, speed_limit: 0.0342, lag_s: 0.06, stall_load: 4000}
    end_stop_min: 0.060
    end_stop_max: 0.160
    overtravel: 0.010        # past the firmware limit, as the real sweeps reach
    assist_speedup_max: 1.0
  # Electric swing, u = +-1 at the STM32's 20 % drive limit. speed_limit: the firmware's cap on
  # the swing reference (SWING_REFERENCE_MAX_RAD_S, 0.34 rad/s), the fastest it is commanded.
  # full_valve_speed: 50 deg/s at u = 1, what the firmware's loop feedforward (1/50 per deg/s)
  # is calibrated to, as its cylinder feedforwards match the cylinders' full-valve speeds in the
  # real sweeps (no swing sweep is published; this is the evidence). At 0.35 rad/s full drive
  # (the earlier reading) the P loop settled at about half its reference: 0.15 rad/s.
  swing:
    positive: {dead_zone: 0.12, speed_limit: 0.34, full_valve_speed: 0.873, lag_s: 0.25, stall_load: 60}
    negative: {dead_zone: 0.14, speed_limit: 0.34, full_valve_speed: 0.873, lag_s: 0.25, stall_load: 60}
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
