# Stage 0 of the VLA protocol (issue 16): the vision-language backbone, pretrained with an action
# head by CFM on pixel demos/play data of several tasks with their instructions (the "community
# data"); open-microwave is held out (its words "microwave", "door" are not in the vocabulary:
# they read as UNK). Collect the data first (32x32 front camera):
#   scripts/vla_protocol.sh data
#   otql pretrain --config configs/vla/pretrain.yaml
base: ../base.yaml
threads: 1
obs_mode: pixels
image_size: 32
cameras: [front]
datasets:
  - ../../datasets/vla-arrange-boxes-demos.h5
  - ../../datasets/vla-cube-single-task1-demos.h5
  - ../../datasets/vla-cube-single-task2-demos.h5
  - ../../datasets/vla-cube-single-task3-demos.h5
  - ../../datasets/vla-scene-task1-demos.h5
  - ../../datasets/vla-scene-task2-demos.h5
  - ../../datasets/vla-cube-single-play.h5
patch: 8          # 16 image tokens per camera
d_model: 64
heads: 4
layers: 2
max_words: 16
state_dim: 64     # the largest state here is puzzle-3x3's 55 (UR5e robot: 19 values)
head: {d_model: 64, heads: 4, layers: 4}
horizon: 10
act_dim: 5        # 4-D tasks (arrange-boxes) zero-padded
steps: 3000
batch: 63         # 9 chunks from each of the 7 datasets
lr: 3.0e-4
augment_pad: 2    # DrQ's 4 px at 84 px, scaled to 32 px
log_every: 100
output: ../../backbones/vla-backbone.pt
