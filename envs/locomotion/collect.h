// Navigate data for the ant mazes, by OGBench's recipe (data_gen_scripts/generate_locomaze.py,
// 1d41409; ../shared/locomotion-reference.md §5): each episode starts in a uniformly drawn free
// cell (±1 noise) and walks, under the maze's BFS oracle (pointmaze::MazeExpert: the centre of
// the next cell, the goal cell's centre inside it), to a uniformly drawn vertex cell's goal with
// ±1 noise; a new goal when the state after a step is within 0.5 of it ('post' timing). Each step
// the low-level policy gets obs[2:] ⊕ dir, dir = (subgoal − xy)/(‖subgoal − xy‖ + 1e−6), and the
// stored action is clip(policy + N(0, noise²), −1, 1) (noise 0.2, :24, :160-166). Episodes end
// only at the time limit; no rewards are stored (relabelled per task at load).
#pragma once

#include <functional>
#include <string>

#include "otql/data/dataset.h"

namespace otql::locomotion {

struct AntNavigateOptions {
  int episodes = 1000;       // antmaze-large: 1000 × 1000 transitions; giant: 500 × 2000
  int episode_steps = 1000;
  double noise = 0.2;
  double goal_tolerance = 0.5;
  uint64_t seed = 0;
};
// in: obs[2:] ⊕ dir (29 values); out: the policy's deterministic action (8 values).
using LowLevelPolicy = std::function<void(const float* in, float* out)>;

TransitionData collect_ant_navigate(const std::string& task, const AntNavigateOptions& opt, const LowLevelPolicy& policy);

// The oracle's own success on a task (documented in docs/locomotion.md; OGBench reports none):
// each episode is the task's env (its start ± 1, its goal, 'pre' timing, 1000 steps), the BFS
// oracle heading for the task's goal cell and the walking policy with Gaussian noise σ = noise
// on its action (0: the deterministic expert). Episode k resets with seed + k.
struct OracleResult {
  int episodes = 0, successes = 0;
  double mean_success_steps = 0;  // over the successful episodes
  int unstable = 0;               // episodes the simulator flagged
};
OracleResult oracle_success(const std::string& task, int episodes, uint64_t seed, double noise,
                            const LowLevelPolicy& policy);

// The expert alone on open floor (the plain ant): from its reset, a subgoal at `distance` in a
// uniformly drawn direction; reached when the torso's xy comes within 0.5 of it in at most
// max_steps steps, the policy seeing obs[2:] ⊕ the unit direction as in the navigate data.
// Returns the fraction reached over `trials` (trial k from seed + k).
double subgoal_reach_rate(int trials, uint64_t seed, double distance, int max_steps, const LowLevelPolicy& policy);

}  // namespace otql::locomotion
