seed: 0
threads: 1
blas_threads: 0
device: cpu
task: cube-single-task2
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
  path: datasets/cube-single-play.h5
  extra_paths:
    []
agent:
  name: otql
  flow:
    architecture: mlp
    head:
      d_model: 128
      heads: 4
      layers: 4
      mlp_ratio: 4
      causal: true
      prefix_tokens: 1
      token_dim: 0
      backbone: ""
    hidden:
      - 256
      - 256
      - 256
    activation: gelu
    layer_norm: false
    time_features: fourier
    fourier_dim: 16
    nfe: 2
    clip: true
    clip_value: 1
  critic:
    num_critics: 2
    hidden:
      - 256
      - 256
      - 256
      - 256
    activation: gelu
    layer_norm: true
    tau: 0.005
    rho: 0.5
    pessimism: std
  num_samples: 5
  target_samples: 0
  actor_lr: 0.0003
  critic_lr: 0.0003
  fast_sampling: true
  fast_gradients: true
  coupling:
    kind: wcot
    lambda: 0.4
    w_max: 10
    alpha: 1
    eps: 0.05
    eps_mode: mean
    tol: 0.0001
    max_iter: 500
    check_every: 10
    pair_sampling: flat
    max_marginal_error: 0.1
  num_value_samples: 4
  bc_steps: 0
  base_checkpoint: ""
  fast_inference: true
  fast_max_rows: 0
  fast_isa: auto
runner:
  mode: offline
  steps: 10000
  batch: 256
  horizon: 5
  gamma: 0.99
  offline_ratio: 0.5
  sparse_reward: false
  log_every: 500
  eval_every: 2000
  eval_episodes: 50
  eval_envs: 0
  eval_starts: fresh
  checkpoint_every: 2000
  online:
    env_steps: 100000
    warmup_steps: 5000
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
