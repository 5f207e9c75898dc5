// What the puzzle's experts share, whichever skills press the buttons (the markov press of
// puzzle_oracle.h, or the plan skill of plan_expert.h): data episodes' random boards and random
// presses (OGBench puzzle_env.py set_new_target), and the task's next press: the Lights-Out
// solution from the board as it is now (fewest presses), its button nearest to the hand.
#pragma once

#include <random>

#include "envs/manip/puzzle/puzzle_env.h"
#include "envs/manip/subtask.h"

namespace otql::manip {

void puzzle_random_start(PuzzleEnv& env, std::mt19937_64& rng);  // a random board
Subtask puzzle_random_press(std::mt19937_64& rng);                // a random button
// The next button toward `goal`; −1 when the board shows it.
int puzzle_next_press(const PuzzleEnv& env, const Board& goal);

}  // namespace otql::manip
