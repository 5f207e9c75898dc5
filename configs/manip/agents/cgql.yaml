# CGQL (ColinQiyangLi/qam agents/cgql.py at f93efd2, mode simple) at the CPU size of the suite's
# other agents (flow 3x256, critic K 2 of 4x256 with LayerNorm; qam: 4x512, K 10): flow_steps 10
# (cgql.py:310), best_of_n 1 (312), target_guidance true (325), lr 3e-4 (293), rho 0.5 (306);
# inv_temp 10 and guidance_coef 0.1 are reproduce.py:37-49's (mode simple) on puzzle-3x3, scene
# and cube-triple (cube-double: 0.01, set by its task config).
agent:
  name: cgql
  num_samples: 1
  inv_temp: 10.0
  guidance_coef: 0.1
  target_guidance: true
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
