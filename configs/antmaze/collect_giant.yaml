# Navigate data for antmaze-giant by OGBench's recipe (data_gen_scripts/generate_locomaze.py,
# commands.sh; ../shared/locomotion-reference.md §5): 500 episodes × 2000 transitions, noise 0.2 on the
# walking expert's deterministic action, the BFS oracle's subgoals. Needs the expert first:
#   otql train --config configs/antmaze/expert_ant_sac.yaml --out runs/expert-ant/sac-seed0
#   otql collect --config configs/antmaze/collect_giant.yaml
# Validation split (OGBench: 50 more episodes): episodes=50 seed=1 path=datasets/antmaze-giant-navigate-val.h5
base: ../base.yaml
task: antmaze-giant-task1   # picks the maze; rewards are relabelled per task at load time
mode: navigate
episodes: 500
episode_steps: 2000
noise: 0.2
expert: ../../runs/expert-ant/sac-seed0
path: ../../datasets/antmaze-giant-navigate.h5
