# DSRL as ColinQiyangLi/qam agents/dsrl.py (the paper's DSRL column): BC flow trained every
# step, decoded through its EMA; noise scale 0.8 (qam's antmaze-large value, the nearest
# navigation task), initial temperature 1.0, target entropy -0.5 dim(w), NFE 10, rho 0.5.
agent:
  name: dsrl
  base_mode: joint
  noise_bound: 0.8
  init_temperature: 1.0
  target_entropy_scale: -0.5
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  alpha_lr: 3.0e-4
  bc_lr: 3.0e-4
  actor_hidden: [256, 256, 256]
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
  noise_critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true}
