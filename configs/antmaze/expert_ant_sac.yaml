# The ant's walking expert, as OGBench trains it (data_gen_scripts/commands.sh:4, main_sac.py;
# ../shared/locomotion-reference.md §4): SAC on the goal-direction task (ant-xy = online-ant-xy-v0),
# 400 000 env steps, one update per step, the first 10 000 steps uniform random actions with no
# update (seed_steps, main_sac.py:29), replay 1M, batch 256, gamma 0.99; evaluations every 100 000
# steps of 50 episodes at temperature 0 (main_sac.py:34, 39-40). Resumable: `otql train --config
# configs/antmaze/expert_ant_sac.yaml --out runs/expert-ant --resume` continues a killed run.
# Deviation: checkpoints every 10 000 steps (OGBench saves at the end), so a 2-core session can
# stop and resume.
base: ../base.yaml
task: ant-xy
runner:
  mode: online
  steps: 0
  horizon: 1
  gamma: 0.99
  batch: 256
  log_every: 5000
  eval_every: 100000
  eval_episodes: 50
  checkpoint_every: 10000
  obs_normalization: none   # raw observations, as OGBench's SAC
  online:
    env_steps: 400000
    warmup_steps: 10000
    warmup_policy: uniform
    utd: 1
    capacity: 1000000
    num_envs: 1
agent:
  name: sac
  actor_hidden: [256, 256]
  critic: {num_critics: 2, hidden: [256, 256], layer_norm: false, tau: 0.005}
  min_q: true
  target_entropy_multiplier: 0.5
  lr: 1.0e-4
