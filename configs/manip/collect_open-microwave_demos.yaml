# LeRobot-style demonstrations for open-microwave (the paper's ~10 gamepad demos, here the scripted
# expert with small Gaussian noise, only successful episodes kept):
# `otql collect --config configs/manip/collect_open-microwave_demos.yaml` (add obs_mode=pixels for frames).
base: ../base.yaml
task: open-microwave
mode: demos
episodes: 10
demo_noise: 0.02
path: ../../datasets/open-microwave-demos.h5
