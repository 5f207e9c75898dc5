// The closed-loop ('markov') expert of the puzzle: solves Lights Out from the current board
// (puzzle_next_press, puzzle_subtasks.h: re-planned after every press, so a stray press is
// corrected) and presses the nearest button of the plan with the closed gripper (OGBench oracles/markov button phases: 6 cm above the cap ->
// push toward 3 cm below its top, where the cap bottoms out at 2.4 cm -> rise).
#pragma once

#include "envs/manip/puzzle/puzzle_env.h"

namespace otql::manip {

class PuzzleOracle {
 public:
  explicit PuzzleOracle(PuzzleEnv& env);
  void set_goal(const Board& goal);  // solve to this board
  void set_press(int button);        // one press (play data), then done
  // The next action; false once the goal is shown / the press is done (holds still then).
  bool act(double a[5]);

 private:
  PuzzleEnv& env_;
  Board goal_{};
  int single_ = -1;   // a single-press subtask
  int target_ = -1;   // the button being pressed
  int phase_ = 0;     // 0 above, 1 push, 2 rise
  int presses_at_start_ = 0, phase_steps_ = 0;
};

}  // namespace otql::manip
