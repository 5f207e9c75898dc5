#include "envs/manip/puzzle/puzzle_subtasks.h"

#include <mujoco/mujoco.h>

#include <cmath>

namespace otql::manip {

void puzzle_random_start(PuzzleEnv& env, std::mt19937_64& rng) {
  Board b{};
  for (auto& v : b) v = uint8_t(rng() & 1);
  env.set_board(b);
  mj_forward(env.mj_model(), env.data());
}

Subtask puzzle_random_press(std::mt19937_64& rng) {
  Subtask s;
  s.kind = Subtask::Kind::Button, s.index = int(rng() % kButtons);
  return s;
}

int puzzle_next_press(const PuzzleEnv& env, const Board& goal) {
  const auto plan = solve_lights_out(env.board(), goal);
  const RobotState s = env.robot_state();
  int best = -1;
  double best_d = 1e9;
  for (int k : plan) {
    double p[3];
    button_position(k, p);
    const double d = std::hypot(p[0] - s.pos[0], p[1] - s.pos[1]);
    if (d < best_d) best_d = d, best = k;
  }
  return best;
}

}  // namespace otql::manip
