# QSM (ColinQiyangLi/qam agents/dcgql.py at f93efd2, actor_loss_type qsm) at the CPU size of the
# suite's other agents (actor 3x256 as the flows, critic K 2 of 4x256 with LayerNorm; qam: 4x512,
# K 10): diffusion_steps 10 (dcgql.py:296), time_dim 64 (297), beta_schedule vp (298),
# use_target_critic_grad true (311), clip_grad_norm 1 (312), lr 3e-4 (278), rho 0.5 (292);
# clip_sampler_before false / after true as reproduce.py:193-205 sets for every QSM run; inv_temp
# and alpha per domain there (the task configs set them).
agent:
  name: qsm
  actor_loss: qsm
  diffusion_steps: 10
  time_dim: 64
  beta_schedule: vp
  actor_hidden: [256, 256, 256]
  inv_temp: 1.0
  alpha: 10.0
  clip_sampler_before: false
  clip_sampler_after: true
  grad_clip: 1.0
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
