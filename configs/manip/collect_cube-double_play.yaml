# OGBench-style play data for the cube-double tasks: `otql collect --config configs/manip/collect_cube-double_play.yaml`.
# The noisy scripted expert on random subtasks (xi ~ U(0, 0.1) per episode, sigma = [xi, xi, xi, 3xi,
# 10xi], random actions with the family's probability), 1000-step episodes, no goal termination.
# OGBench's datasets hold 1000 such episodes (1M transitions); 100 here (100k) to fit this
# machine (1-2 min); raise `episodes` for the full size. Rewards are relabelled per task at load.
base: ../base.yaml
task: cube-double-task1     # picks the family; any of its tasks trains on the same data
mode: play
episodes: 100
episode_steps: 1000
max_noise: 0.1
path: datasets/cube-double-play.h5
