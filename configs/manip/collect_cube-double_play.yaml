# OGBench 'play' data for the cube-double tasks: `otql collect --config configs/manip/collect_cube-double_play.yaml`.
# OGBench's plan oracle (envs/manip/plan_expert.h; ogbench oracles/plan/) on random subtasks:
# keyframe plans with noise 0.1 smoothed over sigma 0.5 steps, no other noise, no random actions;
# 1000 episodes of 1000 transitions (OGBench: 1001 states each), no goal termination, as
# OGBench's commands.sh. Validation split (OGBench: 100 more episodes, *-val.npz): a second
# collect with another seed, e.g.
#   otql collect --config configs/manip/collect_cube-double_play.yaml episodes=100 seed=1 path=datasets/cube-double-play-val.h5
# Rewards are relabelled per task at load. The closed-loop recipe: collect_cube-double_noisy.yaml.
base: ../base.yaml
task: cube-double-task1     # picks the family; any of its tasks trains on the same data
mode: play
episodes: 1000
episode_steps: 1000
plan_noise: 0.1
noise_smoothing: 0.5
path: ../../datasets/cube-double-play.h5
