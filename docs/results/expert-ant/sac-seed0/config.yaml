seed: 0
threads: 1
blas_threads: 0
device: cpu
task: ant-xy
obs_mode: state
image_size: 64
cameras:
  - front
maze:
  name: ""
  rows:
    []
  tasks:
    []
dataset:
  path: ""
  extra_paths:
    []
agent:
  name: sac
  actor_hidden:
    - 256
    - 256
  critic:
    num_critics: 2
    hidden:
      - 256
      - 256
    activation: gelu
    layer_norm: false
    tau: 0.005
    rho: 0
    pessimism: std
  min_q: true
  target_entropy_multiplier: 0.5
  actor_fc_scale: 0.01
  log_std_min: -5
  lr: 0.0001
runner:
  mode: online
  steps: 0
  batch: 256
  horizon: 1
  gamma: 0.99
  offline_ratio: 0.5
  sparse_reward: false
  log_every: 5000
  eval_every: 100000
  eval_episodes: 50
  eval_envs: 0
  eval_starts: fresh
  obs_normalization: none
  checkpoint_every: 10000
  online:
    env_steps: 400000
    warmup_steps: 10000
    warmup_policy: uniform
    num_envs: 1
    utd: 1
    capacity: 1000000
  rounds:
    source: sim
    episodes_per_round: 10
    steps_per_round: 1000
    total_episodes: 50
    save_rollouts: ""
serve:
  listen: 127.0.0.1:50051
  token_file: ""
  tls_cert: ""
  tls_key: ""
  batch_window_ms: 2
  max_batch: 64
  max_message_mb: 16
  log_every: 1000
  request_log: ""
  episodes: ""
  backend: auto
vla:
  backbone: ""
  instruction: ""
  augment_pad: 4
  cache_features: false
  cache_capacity: 200000
