# OGBench 'play' data for the cube-triple tasks: `otql collect --config configs/manip/collect_cube-triple_play.yaml`.
# OGBench's plan oracle (envs/manip/plan_expert.h; ogbench oracles/plan/) on random subtasks:
# keyframe plans with noise 0.1 smoothed over sigma 0.5 steps, no other noise, no random actions;
# 3000 episodes of 1000 transitions (OGBench commands.sh:116: 3000 + 300 validation episodes for cube-triple; 1001 states each), no goal termination, as
# OGBench's commands.sh. Validation split (OGBench: 300 more episodes, *-val.npz): a second
# collect with another seed, e.g.
#   otql collect --config configs/manip/collect_cube-triple_play.yaml episodes=300 seed=1 path=datasets/cube-triple-play-val.h5
# Rewards are relabelled per task at load. The closed-loop recipe: collect_cube-triple_noisy.yaml.
base: ../base.yaml
task: cube-triple-task1     # picks the family; any of its tasks trains on the same data
mode: play
episodes: 3000
episode_steps: 1000
plan_noise: 0.1
noise_smoothing: 0.5
chunk_episodes: 100   # resumable (≈ 1.6 h of one core in all): rerun the same command with --overwrite to continue
path: ../../datasets/cube-triple-play.h5
