// OGBench-style Lights-Out puzzle (puzzle-3x3-task1..5; OGBench ogbench/manipspace/envs/
// puzzle_env.py): a 3×3 board of push buttons; a press (the cap crossing 2 cm down within a
// control step) flips that button and its 4-neighbours. Success: the board shows the task's
// target pattern; reward = #buttons in their target state − 9; 500 steps.
//
// Object observation, 4 values per button (index 3·row + col, rows along x, cols along y):
// one-hot state (off, on), cap height·120, cap velocity. 7 + 36 = 43 values. Button states live
// outside qpos and are part of get_state/set_state.
#pragma once

#include <array>
#include <string>

#include "envs/manip/manip_env.h"

namespace otql::manip {

constexpr int kButtons = 9;
constexpr double kButtonTop = 0.048;     // cap top at rest (OGBench button z)
constexpr double kButtonTravel = 0.024;  // cap range [−travel, 0]
constexpr double kButtonPress = -0.02;   // a press: the cap crosses this height downward

using Board = std::array<uint8_t, kButtons>;
struct PuzzleTask {
  Board start, goal;
};
const std::vector<PuzzleTask>& puzzle_tasks();
std::string puzzle_mjcf();
// Lights Out: pressing button k flips k and its 4-neighbours.
void press(Board& b, int k);
// The presses (a subset; order free) that turn `from` into `to`, fewest first; the 3×3 game
// is always solvable.
std::vector<int> solve_lights_out(const Board& from, const Board& to);
// Centre of button k's cap top.
void button_position(int k, double pos[3]);

class PuzzleEnv : public ManipEnv {
 public:
  PuzzleEnv(std::string name, MjModelPtr model, PuzzleTask task, ManipOptions opt = {});

  int num_subtasks() const override { return kButtons; }
  int solved_from_obs(const float* obs) const override;
  const PuzzleTask& task() const { return task_; }
  const Board& board() const { return board_; }
  void set_board(const Board& b) { board_ = b; }
  double cap_height(int k) const;
  int presses() const { return presses_; }  // presses counted since reset
  std::string instruction() const override { return "press the buttons until the lights show the target pattern"; }

 protected:
  void place_objects(std::mt19937_64& rng) override;
  void write_objects(float* out) const override;
  void before_control_step() override;
  void after_control_step() override;
  std::vector<double> extra_state() const override;
  void set_extra_state(const double* s, size_t n) override;
  void decorate(mjvScene& scn) const override;  // lit buttons yellow, dark ones grey

 private:
  PuzzleTask task_;
  Board board_{};
  std::array<int, kButtons> qpos_{}, dof_{}, geom_{};
  std::array<double, kButtons> pre_{};
  int presses_ = 0;
};

}  // namespace otql::manip
