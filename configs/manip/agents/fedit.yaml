# FEdit (ColinQiyangLi/qam agents/fedit.py at f93efd2) at the CPU size of the suite's other agents
# (flow 3x256, critic K 2 of 4x256 with LayerNorm, edit policy 3x256; qam: 4x512, K 10):
# flow_steps 10 (fedit.py:286), best_of_n 1 (288), lr 3e-4 (269), rho 0.5 (282), target entropy
# −0.5·D (295); edit.scale 0.2 is reproduce.py:89-101's value on puzzle-3x3, cube-double and scene.
agent:
  name: fedit
  num_samples: 1
  actor_lr: 3.0e-4
  critic_lr: 3.0e-4
  edit: {scale: 0.2, hidden: [256, 256, 256], target_entropy_multiplier: 0.5, lr: 3.0e-4}
  flow: {hidden: [256, 256, 256], nfe: 10, clip: true}
  critic: {num_critics: 2, hidden: [256, 256, 256, 256], layer_norm: true, tau: 0.005, rho: 0.5}
