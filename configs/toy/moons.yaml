# The tilted two-moons study (OTQL paper Fig. 2): `otql toy moons --config configs/toy/moons.yaml`.
base: ../base.yaml
flow:
  hidden: [128, 128, 128]
  activation: gelu
  time_features: fourier
  fourier_dim: 16
coupling:
  lambda: 3.0       # tilt: target π(a|c) e^{−λE(a)}
  w_max: 100.0
  alpha: 4.0        # condition weight in the augmented cost
  eps: 0.05         # entropic ε relative to the mean cost
  eps_mode: mean
  tol: 1.0e-4
  max_iter: 500
  pair_sampling: flat
train:
  steps: 5000
  batch: 256
  lr: 1.0e-3
  log_every: 250
moons:
  source_radius: 3.0
  source_std: 0.3
  moon_scale: 1.5
  moon_noise: 0.05
  circles: [1.2, 0.0, 0.8, -1.2, 0.0, 0.8]   # x, y, r triples
  energy: both      # inside | outside | both
eval:
  conditions: 8
  samples: 2000
  ref_samples: 100000
  projections: 256
  nfe: [1, 2, 4, 100]
plot: true
