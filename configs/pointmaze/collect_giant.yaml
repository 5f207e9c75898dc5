# Navigate data for the giant maze: `otql collect --config configs/pointmaze/collect_giant.yaml`
# (OGBench navigate: 500 episodes x 2001 rows, stored as the transitions between them).
base: ../base.yaml
task: pointmaze-giant-task1   # picks the maze; rewards are relabelled per task at load time
episodes: 500
episode_steps: 2000
noise: 0.5
path: ../../datasets/pointmaze-giant-navigate.h5
