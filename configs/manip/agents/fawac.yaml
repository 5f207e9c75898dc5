# FAWAC (ColinQiyangLi/qam agents/fawac.py at f93efd2) at the CPU size of the
# suite's other agents (flow 3x256, critic K 2 of 4x256 with LayerNorm, value 4x256 with
# LayerNorm; qam: 4x512, K 10): flow_steps 10 (fawac.py:238), one flow sample (no best-of-N),
# inv_temp 10 (243; the task configs set reproduce.py's per-domain value), weights clipped at 100
# (65), lr 3e-4 (221), rho 0.5 (234).
agent:
  name: fawac
  num_samples: 1
  inv_temp: 10.0
  w_max: 100.0
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  value_lr: 3.0e-4
  value_hidden: [256, 256, 256, 256]
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
