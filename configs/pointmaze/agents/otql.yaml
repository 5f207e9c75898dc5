# OTQL with the paper's maze setting (antmaze-large/giant row of its hyperparameter table):
# lambda 2, w_max 3, N 1 (no best-of-N), NFE 2; rho 0.5 (paper, all agents). CPU-sized
# networks (3x256 flow, 2 x 4x256 critics; the paper: 4x512, K = 10 -> configs/pointmaze/paper/).
agent:
  name: otql
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  num_samples: 1
  num_value_samples: 4      # K_v (our choice; the paper does not give it)
  flow: {hidden: [256, 256, 256], nfe: 2, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
  coupling: {kind: wcot, lambda: 2.0, w_max: 3.0, alpha: 1.0, eps: 0.05}
