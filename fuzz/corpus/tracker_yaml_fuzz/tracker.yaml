# RL Tracker training: the paper's defaults ("Motion policy"). `autodig train tracker` saves the
# effective version of this file as config.yaml beside every run.
threads: 2
ppo:
  num_envs: 80          # 80 envs x horizon 128 = the 10240-sample buffer
  total_steps: 2000000
  buffer_size: 10240
  minibatch_size: 1024
  epochs: 3
  learning_rate: 1.0e-4
  clip_range: 0.2
  gae_lambda: 0.95
  gamma: 0.99
  horizon: 128
  hidden_layers: 2
  hidden_units: 256
env:
  machine: machines/training.yaml
  episode_time_s: 20.0
  action_smoothing: 0.6
  sim:
    timestep_s: 0.01
    control_period_s: 0.05
  reward:
    progress: 5.0
    distance: 0.3
    distance_norm_m: 1.13
    path: 0.05          # paper: 0.5; see envs/tracker_env.h (RewardConfig::path)
    path_tube_m: 0.04
    pitch: 0.2
    action_change: 0.05
    action_magnitude: 0.01
    step_cost: 0.001
    dead_zone: 0.03
    dead_zone_margin: 1.1
    arrival_bonus: 1.0
    completion_bonus: 10.0
  randomization:
    dead_zone: 0.15
    speed_limit: 0.10
    lag: 0.25
  tasks:
    transport_probability: 0.5
    approach_pitch_deg: 70.0
    # An approach's target pitch is drawn within +-30 deg of 70 (Table II holds the initial
    # pitch); without it the policy had never seen a pitch target other than 70 and 180.
    approach_pitch_spread_deg: 30.0
    transport_pitch_deg: 180.0
    intermediate_tol_m: 0.40
    endpoint_tol_m: 0.25
    # Both tolerances scaled per episode by U(0.25, 1): trained only at 40/25 cm the tracker cut
    # the corners a 10/5-cm task needs (held-out 10/5 cm: 59-79 % before, 93-96 % after).
    tolerance_scale_min: 0.25
    precise_probability: 0.45
    precise_tol_m: 0.02
    precise_min_distance_m: 0.05
    precise_max_distance_m: 0.25
    # The mission's own legs (pile <-> unloading point) as a share of episodes: off, because at
    # 0.2 it cost Table II precision (seeds 1, 3: 5/5 and 5/5 -> 3/5 and 1/5) while P01-P10
    # stayed 10/10 without it.
    site_probability: 0.0
