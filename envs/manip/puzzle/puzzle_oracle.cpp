#include "envs/manip/puzzle/puzzle_oracle.h"

#include <cmath>

#include "envs/manip/pick_place.h"
#include "envs/manip/puzzle/puzzle_subtasks.h"

namespace otql::manip {

namespace {
constexpr double kHover = 0.06;   // pinch above the cap top while moving
constexpr double kDepth = 0.03;  // fingertips aimed this far below the cap top (it bottoms out at 0.024)
}  // namespace

PuzzleOracle::PuzzleOracle(PuzzleEnv& env) : env_(env) {}

void PuzzleOracle::set_goal(const Board& goal) {
  goal_ = goal, single_ = -1, target_ = -1, phase_ = 0;
}

void PuzzleOracle::set_press(int button) { single_ = button, target_ = button, phase_ = 0, phase_steps_ = 0; }

bool PuzzleOracle::act(double a[5]) {
  const RobotState s = env_.robot_state();
  if (target_ < 0 && single_ < 0) {
    target_ = puzzle_next_press(env_, goal_);
    phase_ = 0, phase_steps_ = 0;
  }
  if (target_ < 0) {  // solved: hold still
    hold_still(s, 1, a);
    return false;
  }
  double p[3];
  button_position(target_, p);
  double tgt[3] = {p[0], p[1], p[2] + kHover};
  ++phase_steps_;
  if (phase_ == 0) {
    if (std::hypot(s.pos[0] - p[0], s.pos[1] - p[1]) < 0.006 && s.opening > 0.9) {
      phase_ = 1, phase_steps_ = 0;
      presses_at_start_ = env_.presses();
    }
  }
  if (phase_ == 1) {
    tgt[2] = p[2] - kDepth + kFingerReach;
    if (env_.presses() != presses_at_start_ || phase_steps_ > 20) phase_ = 2, phase_steps_ = 0;
  }
  if (phase_ == 2) {
    tgt[2] = p[2] + kHover;
    if (s.pos[2] > p[2] + 0.045) {
      if (single_ >= 0) {
        single_ = -1, target_ = -1;
        goal_ = env_.board();  // done: nothing more to press
        hold_still(s, 1, a);
        return false;
      }
      target_ = -1;  // re-plan from the board as it is now
    }
  }
  servo_action(s, tgt, s.yaw, a);
  a[4] = 1;  // pressed with the closed gripper
  return true;
}

}  // namespace otql::manip
