# IFQL (ColinQiyangLi/qam agents/ifql.py at f93efd2) at the CPU size of the
# suite's other agents (flow 3x256, critic K 2 of 4x256 with LayerNorm, value 4x256 with
# LayerNorm; qam: 4x512, K 10): flow_steps 10, num_samples 32 (ifql.py:256-262), kappa 0.9
# (259; the task configs set reproduce.py's per-domain value), lr 3e-4 (239), rho 0.5 (252).
agent:
  name: ifql
  num_samples: 32
  kappa: 0.9
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  value_lr: 3.0e-4
  value_hidden: [256, 256, 256, 256]
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
