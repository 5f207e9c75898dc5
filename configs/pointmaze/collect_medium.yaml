# Navigate data for the medium maze: `otql collect --config configs/pointmaze/collect_medium.yaml`
# (OGBench navigate: 1000 episodes x 1001 rows, stored as the transitions between them).
base: ../base.yaml
task: pointmaze-medium-task1   # picks the maze; rewards are relabelled per task at load time
episodes: 1000
episode_steps: 1000
noise: 0.5
path: ../../datasets/pointmaze-medium-navigate.h5
