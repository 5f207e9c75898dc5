// One subtask of a manipulation family, as its play-data sampler draws it (OGBench's
// set_new_target) and its task sequencer orders them (solve_task): the markov skills
// (pick_place.h and the families' oracles) and the plan skills (plan_expert.h) both run it.
#pragma once

#include <array>

namespace otql::manip {

struct Subtask {
  enum class Kind { None, Cube, Button, Slide };
  Kind kind = Kind::None;
  int index = 0;                   // the cube, the button, or the slide (0 drawer, 1 window)
  std::array<double, 3> target{};  // Cube: where the cube's centre goes
  double target_yaw = 0;           // Cube: the target's yaw (plan skills only; OGBench task goals: 0)
  double goal = 0;                 // Slide: the goal opening
};

}  // namespace otql::manip
