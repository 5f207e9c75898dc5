# dsrl on puzzle-3x3 at the paper's offline scale; written by scripts/paper_configs.py (do not edit).
# Protocol (qam experiments/reproduce.py:251-297 and main.py; the paper's offline settings):
# 1M gradient steps, batch 256, chunks of 5 on manipulation and none on the mazes, gamma 0.99
# (0.995 on giant and humanoid mazes), rho 0.5 (0 on humanoidmaze), K = 10, 4x512 MLPs,
# evaluations every 50k steps of 50 episodes (main.py:28, 34). Any task of the
# family: task=puzzle-3x3-taskK. Not run on the 2-core CPU machine (the CPU-sized configs are
# configs/manip/puzzle-3x3-task1_<agent>.yaml where they exist).
base: [../train_base.yaml, ../agents/dsrl.yaml]
task: puzzle-3x3-task1
dataset:
  path: ../../../datasets/puzzle-3x3-play.h5  # relative to this file
runner:
  steps: 1000000          # reproduce.py:251 offline_steps
  batch: 256              # reproduce.py:296
  horizon: 5              # reproduce.py:283: chunks of 5 for all manipulation tasks
  gamma: 0.99             # reproduce.py:292 (0.995 on giant / humanoid mazes)
  eval_every: 50000       # reproduce.py:251 eval_interval
  eval_episodes: 50       # qam main.py:34
  checkpoint_every: 50000 # reproduce.py:251 save_interval
  log_every: 5000         # qam main.py:27
  sparse_reward: true     # reproduce.py:290: --sparse on the *-sparse domains
agent:
  # networks: 4x512, K = 10, rho 0.5 (reproduce.py:288, 294-297; the paper's settings)
  flow: {hidden: [512, 512, 512, 512]}
  actor_hidden: [512, 512, 512, 512]
  critic: {num_critics: 10, hidden: [512, 512, 512, 512], layer_norm: true, tau: 0.005, rho: 0.5}
  noise_critic: {num_critics: 10, hidden: [512, 512, 512, 512], layer_norm: true, tau: 0.005, rho: 0.5}
  noise_bound: 1.0  # qam reproduce.py:76-88, puzzle-3x3-play-sparse
