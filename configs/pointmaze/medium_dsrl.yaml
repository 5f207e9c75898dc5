# DSRL-NA on pointmaze-medium-task1: the base flow is CFM-trained for bc_steps in the run,
# then frozen; SAC in its noise space.
base: train_base.yaml
task: pointmaze-medium-task1
dataset:
  path: datasets/pointmaze-medium-navigate.h5
agent:
  name: dsrl
  bc_steps: 5000
  noise_bound: 1.5
  init_temperature: 0.01
  target_entropy_scale: -0.5
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  alpha_lr: 3.0e-4
  actor_hidden: [256, 256, 256]
  flow:
    hidden: [256, 256, 256]
    nfe: 10
    clip: true
  critic:
    num_critics: 2
    hidden: [256, 256, 256, 256]
    layer_norm: true
    tau: 0.005
    rho: 0.0
  noise_critic:
    num_critics: 2
    hidden: [256, 256, 256, 256]
    layer_norm: true
runner:
  steps: 12000
