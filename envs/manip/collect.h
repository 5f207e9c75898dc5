// Datasets for the manipulation tasks, written by `otql collect` in the point maze's HDF5 layout
// (otql/data/dataset.h, docs/datasets.md): play and noisy data carry no rewards/terminals
// (relabelled at load time for the chosen task); demos carry their task's. The two data recipes
// are OGBench's (data_gen_scripts/generate_manipspace.py, commands.sh):
//
// play  (OGBench "play": the plan oracle, oracles/plan/): from a random start each subtask (the
//       family's random target: a random cube to a random spot or onto another cube with
//       OGBench's p_stack; a random button press; the drawer or the window to its other end) is
//       run by a keyframe plan (envs/manip/plan_expert.h) with temporally correlated noise
//       (level 0.1, Gaussian-smoothed σ 0.5 steps) and no other noise or random actions; when a
//       plan's last sample has been used, a new target is drawn and planned from the state after
//       that step (generate_manipspace.py:117-155). Scene episodes that OGBench's health check
//       rejects (the cube at y ≥ 0.29, or y ≤ −0.3 outside the drawer) are redone, as are
//       episodes in which an object leaves the workspace. Families: cube, scene, puzzle.
// noisy (OGBench "noisy": the markov oracle): the family's closed-loop expert on the same random
//       subtasks, with a per-episode noise level ξ ~ U(0, 0.1): Gaussian action noise
//       σ = [ξ, ξ, ξ, 3ξ, 10ξ] on (Δxyz, Δyaw, Δgrip) and, with probability 0.1 (cubes, scene,
//       boxes, microwave) / 0.2 (puzzle), a uniformly random action. Every family.
// Both: episodes end only on the time limit (OGBench: 1000 episodes of 1001 states, i.e. 1000
//       transitions, plus 100 validation episodes: see docs/datasets.md).
// demos (LeRobot-style demonstrations): the expert solves the task itself from the task's reset
//       (solve_task), markov with small action noise or plan with its plan noise; only
//       successful episodes are kept, each up to its success step.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "envs/manip/family.h"
#include "envs/manip/plan/plan_follower.h"
#include "otql/data/dataset.h"

namespace otql::manip {

// obs_mode pixels: frames of these cameras at size×size stored next to the states.
struct PixelOptions {
  int size = 0;  // 0: state observations only
  std::vector<std::string> cameras = {"front"};
};

struct PlayOptions {
  int episodes = 1000;       // generate_manipspace.py:29 (--num_episodes), commands.sh
  int episode_steps = 1000;  // transitions per episode (OGBench: 1001 states, the last dropped at load)
  plan::PlanNoise noise;     // level 0.1, smoothing 0.5 (generate_manipspace.py:25-26)
  uint64_t seed = 0;
  PixelOptions pixels;
  // Analysis only: when set, receives each row's action without the recipe's noise (the plan
  // without its noise at the same state), act_dim values per row.
  std::vector<float>* noiseless_actions = nullptr;
};
TransitionData collect_play(const std::string& task, const PlayOptions& opt);

struct NoisyOptions {
  int episodes = 1000;
  int episode_steps = 1000;
  double max_noise = 0.1;          // ξ ~ U(0, max_noise) per episode
  double random_action_prob = -1;  // < 0: the family's default (0.1 cubes, 0.2 puzzle)
  uint64_t seed = 0;
  PixelOptions pixels;
  // Analysis only: when set, receive each row's expert action before the noise and the random
  // actions (clipped as the env applies it; act_dim values per row), and a 1 for each row whose
  // action is a uniformly random one.
  std::vector<float>* noiseless_actions = nullptr;
  std::vector<uint8_t>* random_actions = nullptr;
};
TransitionData collect_noisy(const std::string& task, const NoisyOptions& opt);

struct DemoOptions {
  int episodes = 10;     // successful episodes to keep
  double noise = 0.02;   // markov: ξ of the Gaussian action noise (no random actions); plan: the plan's noise level
  Oracle oracle = Oracle::Markov;
  int max_attempts = 0;  // 0: 10 × episodes
  uint64_t seed = 0;
  PixelOptions pixels;
  int* attempts_used = nullptr;  // if set: how many episodes were run to keep `episodes` successes
};
TransitionData collect_demos(const std::string& task, const DemoOptions& opt);

// True for a manipulation task whose family has a plan oracle (cube, scene, puzzle).
bool has_plan_oracle(const std::string& task);

}  // namespace otql::manip
