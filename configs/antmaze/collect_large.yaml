# Navigate data for antmaze-large by OGBench's recipe (data_gen_scripts/generate_locomaze.py,
# commands.sh; ../shared/locomotion-reference.md §5): 1000 episodes × 1000 transitions, noise 0.2 on the
# walking expert's deterministic action, the BFS oracle's subgoals. Needs the expert first:
#   otql train --config configs/antmaze/expert_ant_sac.yaml --out runs/expert-ant/sac-seed0
#   otql collect --config configs/antmaze/collect_large.yaml
# Validation split (OGBench: 100 more episodes): episodes=100 seed=1 path=datasets/antmaze-large-navigate-val.h5
base: ../base.yaml
task: antmaze-large-task1   # picks the maze; rewards are relabelled per task at load time
mode: navigate
episodes: 1000
episode_steps: 1000
noise: 0.2
expert: ../../runs/expert-ant/sac-seed0
path: ../../datasets/antmaze-large-navigate.h5
