# ReBRAC (ColinQiyangLi/qam agents/rebrac.py at f93efd2) at the CPU size of
# the suite's other agents (actor 4x256 without LayerNorm, critic K 2 of 4x256 with LayerNorm;
# qam: 4x512, K 10): actor_noise 0.2, noise clip 0.5, target EMA every 2 steps, output layer at
# 0.01 (rebrac.py:250-256), lr 3e-4 (231), rho 0.5 (244); the task configs set reproduce.py's
# per-domain alpha_actor and actor_noise.
agent:
  name: rebrac
  actor_hidden: [256, 256, 256, 256]
  alpha_actor: 0.0
  actor_noise: 0.2
  actor_noise_clip: 0.5
  actor_freq: 2
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
