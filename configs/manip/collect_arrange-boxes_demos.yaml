# LeRobot-style demonstrations for arrange-boxes (the paper's ~10 gamepad demos, here the scripted
# expert with small Gaussian noise, only successful episodes kept):
# `otql collect --config configs/manip/collect_arrange-boxes_demos.yaml` (add obs_mode=pixels for frames).
base: ../base.yaml
task: arrange-boxes
mode: demos
episodes: 10
demo_noise: 0.02
path: ../../datasets/arrange-boxes-demos.h5
