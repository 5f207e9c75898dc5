// The scripted expert of the scene tasks (OGBench oracles/markov: cube, button, drawer and
// window skills). Three closed-loop skills, each reading the simulator state every step:
//   - pick and place of the cube (envs/manip/pick_place.h),
//   - a press of a lock button with the closed gripper (as the puzzle's: 6 cm above the cap ->
//     push toward 3 cm below its top -> rise),
//   - a drag of the drawer or the window: the closed fingers (a 2 cm thick probe) go down into
//     the handle's gap (0.12 above the drawer's handle, 0.06 above the window's, as OGBench),
//     move along the slide until its opening is within 1 cm of the goal, then rise; a locked
//     slide does not follow, and the drag gives up after 40 steps of pulling (as OGBench's
//     oracle, whose play data holds such failed attempts).
// Press and drag first let go of the cube if the fingers hold it (a play subtask can start
// while the previous one, cut off by the step cap, still grasps it).
// The task's subtasks come from SceneSequencer (scene_subtasks.h), asked again after every
// skill.
#pragma once

#include "envs/manip/pick_place.h"
#include "envs/manip/scene/scene_env.h"
#include "envs/manip/scene/scene_subtasks.h"

namespace otql::manip {

class PressSkill {
 public:
  explicit PressSkill(SceneEnv& env) : env_(env) {}
  void start(int button);
  bool done() const { return phase_ == Phase::Done; }
  void act(double a[5]);
  enum class Phase { Release, Above, Push, Rise, Done };
  Phase phase() const { return phase_; }

 private:
  SceneEnv& env_;
  int button_ = 0, presses_at_push_ = 0, phase_steps_ = 0;
  Phase phase_ = Phase::Done;
};

class DragSkill {
 public:
  explicit DragSkill(SceneEnv& env) : env_(env) {}
  void start(int slide, double goal);  // slide 0 drawer, 1 window
  bool done() const { return phase_ == Phase::Done; }
  void act(double a[5]);
  enum class Phase { Release, Above, Descend, Drag, Leave, Done };
  Phase phase() const { return phase_; }

 private:
  void hook(double p[3]) const;  // the handle's hook point now
  SceneEnv& env_;
  int slide_ = 0, phase_steps_ = 0, drag_steps_ = 0;  // drag_steps_: in Drag, over re-tries
  double goal_ = 0;
  Phase phase_ = Phase::Done;
};

class SceneOracle {
 public:
  explicit SceneOracle(SceneEnv& env);
  // The whole task: reach `goal` (cube_in_drawer: the cube's goal is inside the drawer).
  void set_goal(const SceneState& goal, bool cube_in_drawer);
  // Single subtasks (play data), each done after its one skill.
  void set_cube_target(const std::array<double, 3>& target);
  void set_press(int button);
  void set_drag(int slide, double goal);
  void set_subtask(const Subtask& s);  // one of the three above, as a sampler draws it
  // The next action; false once the goal is reached / the subtask is done (holds still then).
  bool act(double a[5]);

 private:
  enum class Skill { None, Cube, Press, Drag };
  void begin(const Subtask& s);  // starts the skill of `s` (Skill::None for kind None)
  SceneEnv& env_;
  SceneSequencer seq_;
  PickPlace pick_;
  PressSkill press_;
  DragSkill drag_;
  Skill skill_ = Skill::None;
  bool task_ = false;  // sequencing toward the task's goal (else a single subtask)
};

}  // namespace otql::manip
