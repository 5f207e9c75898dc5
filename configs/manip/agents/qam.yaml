# QAM (ColinQiyangLi/qam agents/qam.py at f93efd2) at the CPU size of the
# suite's other agents (flow 3x256, critic K 2 of 4x256 with LayerNorm; qam: 4x512, K 10):
# flow_steps 10 (qam.py:429), best_of_n 1 (431), inv_temp 0.3 (get_config, 434; the task
# configs set reproduce.py's per-domain value), target_actor / clip_adj / use_target_grad true (439-443), global
# gradient-norm clip 1.0 (442), lr 3e-4 (412), rho 0.5 (425).
agent:
  name: qam
  num_samples: 1
  inv_temp: 0.3
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  bc_lr: 3.0e-4
  grad_clip: 1.0
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
