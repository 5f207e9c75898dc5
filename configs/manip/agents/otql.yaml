# OTQL with the paper's cube/scene/puzzle setting (its per-environment table): lambda 0.4,
# w_max 10, N 5 (best-of-N), NFE 2; rho 0.5 (paper, these families). CPU-sized networks.
agent:
  name: otql
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  num_samples: 5
  num_value_samples: 4      # K_v (our choice; the paper does not give it)
  flow: {hidden: [256, 256, 256], nfe: 2, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
  coupling: {kind: wcot, lambda: 0.4, w_max: 10.0, alpha: 1.0, eps: 0.05}
