# PPO for the RL Tracker; the paper's settings (Sec. IV). Unknown keys are errors.
num_envs: 16
total_steps: 2000000
buffer_size: 10240        # rollout: 640 steps per env with 16 envs
minibatch_size: 1024
epochs: 3
learning_rate: 1.0e-4
clip_range: 0.2
gae_lambda: 0.95
gamma: 0.99
horizon: 128              # env episode cap (policy steps at 20 Hz)
hidden_layers: 2
hidden_units: 256
# Not given by the paper:
ent_coef: 0.0
vf_coef: 0.5
max_grad_norm: 0.5
log_std_init: -0.5
adam_eps: 1.0e-5
normalize_advantage: true
normalize_observations: true
obs_clip: 10.0
