# OGBench 'noisy' data for the cube-double tasks: `otql collect --config configs/manip/collect_cube-double_noisy.yaml`.
# The closed-loop (markov) expert on random subtasks, xi ~ U(0, 0.1) per episode, Gaussian action
# noise sigma = [xi, xi, xi, 3xi, 10xi] and random actions with the family's probability (0.1;
# puzzle 0.2); 1000 episodes of 1000 transitions, no goal termination (OGBench commands.sh).
# Validation split: a second collect, e.g.
#   otql collect --config configs/manip/collect_cube-double_noisy.yaml episodes=100 seed=1 path=datasets/cube-double-noisy-val.h5
base: ../base.yaml
task: cube-double-task1     # picks the family; any of its tasks trains on the same data
mode: noisy
episodes: 1000
episode_steps: 1000
max_noise: 0.1
path: ../../datasets/cube-double-noisy.h5
