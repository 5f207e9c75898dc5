seed: 0
threads: 0
blas_threads: 0
device: cpu
task: open-microwave
maze:
  name: ""
  rows:
    []
  tasks:
    []
episodes: 10
episode_steps: 1000
mode: demos
noise: 0.5
plan_noise: 0.1
noise_smoothing: 0.5
max_noise: 0.1
random_action_prob: -1
demo_noise: 0.02
demo_oracle: markov
obs_mode: state
image_size: 64
cameras:
  - front
path: datasets/open-microwave-demos.h5
