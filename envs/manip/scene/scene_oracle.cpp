#include "envs/manip/scene/scene_oracle.h"

#include <algorithm>
#include <cmath>

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kHover = 0.06;        // pinch above a cap top while moving (OGBench button skill)
constexpr double kPressDepth = 0.03;   // fingertips aimed this far below the cap top (it bottoms out at 0.024)
constexpr double kApproach[2] = {0.12, 0.06};  // above the drawer's / the window's hook (OGBench)
constexpr double kXyTol = 0.006;       // aligned above a target before going down
constexpr double kSlideDone = 0.01;    // a drag ends within 1 cm of its goal (OGBench drag: < 0.01)
constexpr int kDragCap = 40;           // steps of dragging before giving up (a locked slide)
// How far the probe may stray across the slide's axis and still be in the handle's gap: the
// drawer bar's posts are ±0.049 apart (probe ±0.015), the window's fins ±0.015 wide.
constexpr double kAcross[2] = {0.03, 0.015};
constexpr int kPushCap = 20;

// The hand yaw nearest to `current` among base + k·π (a two-finger probe looks the same turned
// by π), within the yaw servo's ±π.
double probe_yaw(double base, double current) {
  double best = base, best_d = 1e9;
  for (int k = -2; k <= 2; ++k) {
    const double y = base + k * kPi;
    if (std::abs(y) > kPi - 0.02) continue;
    if (std::abs(y - current) < best_d) best_d = std::abs(y - current), best = y;
  }
  return best;
}

// The fingers hold (or touch) the cube: open them where the hand is, until they are clear.
bool holding(SceneEnv& env) { return finger_touches(env.mj_model(), env.mj_data(), env.robot(), env.cube_body()); }

// Travel to (x, y, z) without sweeping low through the scene: far from the target in xy, the hand
// keeps rising (2 cm a step, up to the workspace top) while it moves, which also lifts the closed
// fingers out of a handle's slot; below the target's height it rises in place first.
void travel_target(const RobotState& s, const double goal[3], double tgt[3]) {
  const bool far = std::hypot(s.pos[0] - goal[0], s.pos[1] - goal[1]) > 0.02;
  const bool low = s.pos[2] < goal[2] - 0.02;
  tgt[0] = far && low ? s.pos[0] : goal[0];
  tgt[1] = far && low ? s.pos[1] : goal[1];
  tgt[2] = far ? std::max(goal[2], std::min(s.pos[2] + 0.02, kWorkHigh[2])) : goal[2];
}
}  // namespace

void PressSkill::start(int button) {
  button_ = button, phase_ = holding(env_) ? Phase::Release : Phase::Above, phase_steps_ = 0;
}

void PressSkill::act(double a[5]) {
  const RobotState s = env_.robot_state();
  const double bx = kLockButtonXY[button_][0], by = kLockButtonXY[button_][1];
  const double above[3] = {bx, by, kLockButtonTop + kHover};
  double tgt[3];
  travel_target(s, above, tgt);
  ++phase_steps_;
  if (phase_ == Phase::Release) {
    hold_still(s, -1, a);
    if (!holding(env_) && s.opening < 0.2) phase_ = Phase::Above, phase_steps_ = 0;
    return;
  }
  if (phase_ == Phase::Above && std::hypot(s.pos[0] - bx, s.pos[1] - by) < kXyTol && s.opening > 0.9 &&
      std::abs(s.pos[2] - above[2]) < 0.03) {
    phase_ = Phase::Push, phase_steps_ = 0;
    presses_at_push_ = env_.presses();
  }
  if (phase_ == Phase::Push) {
    tgt[0] = bx, tgt[1] = by, tgt[2] = kLockButtonTop - kPressDepth + kFingerReach;
    if (env_.presses() != presses_at_push_ || phase_steps_ > kPushCap) phase_ = Phase::Rise, phase_steps_ = 0;
  }
  if (phase_ == Phase::Rise) {
    tgt[0] = bx, tgt[1] = by, tgt[2] = above[2];
    if (s.pos[2] > kLockButtonTop + 0.045) phase_ = Phase::Done;
  }
  if (phase_ == Phase::Done) tgt[0] = s.pos[0], tgt[1] = s.pos[1], tgt[2] = s.pos[2];
  servo_action(s, tgt, s.yaw, a);
  a[4] = 1;  // pressed with the closed gripper
}

void DragSkill::start(int slide, double goal) {
  slide_ = slide, goal_ = std::clamp(goal, kSlideLow[slide], kSlideHigh[slide]);
  phase_ = holding(env_) ? Phase::Release : Phase::Above, phase_steps_ = 0, drag_steps_ = 0;
}

// The pinch above the hook point: the closed 2F-85's pad tips reach kClosedFingerReach below it, and
// the hooks are placed for tips 1 cm below.
void DragSkill::hook(double p[3]) const {
  if (slide_ == 0) drawer_handle(env_.slide(0), p);
  else window_handle(env_.slide(1), p);
  p[2] += kClosedFingerReach - 0.01;
}

void DragSkill::act(double a[5]) {
  const RobotState s = env_.robot_state();
  double h[3];
  hook(h);
  // The probe is 2 cm thick across its fingers' width: that side faces the slide's axis
  // (fingers along x for the drawer, which slides along y; along y for the window).
  const double yaw = probe_yaw(slide_ == 0 ? kPi / 2 : 0.0, s.yaw);
  const double above[3] = {h[0], h[1], h[2] + kApproach[slide_]};
  const int along = slide_ == 0 ? 1 : 0, across = 1 - along;
  const double axis = slide_ == 0 ? -1.0 : 1.0;  // world direction of +q along `along`
  double tgt[3] = {s.pos[0], s.pos[1], s.pos[2]};
  const auto next = [&](Phase p) { phase_ = p, phase_steps_ = 0; };
  ++phase_steps_;
  switch (phase_) {
    case Phase::Release:
      hold_still(s, -1, a);
      if (!holding(env_) && s.opening < 0.2) next(Phase::Above);
      return;
    case Phase::Above:
      travel_target(s, above, tgt);
      if (std::hypot(s.pos[0] - h[0], s.pos[1] - h[1]) < kXyTol && std::abs(s.yaw - yaw) < 0.05 &&
          s.opening > 0.9 && std::abs(s.pos[2] - above[2]) < 0.03)
        next(Phase::Descend);
      break;
    case Phase::Descend:
      tgt[0] = h[0], tgt[1] = h[1], tgt[2] = h[2];
      if (std::hypot(s.pos[0] - h[0], s.pos[1] - h[1]) > 2.5 * kXyTol) next(Phase::Above);
      else if (std::abs(s.pos[2] - h[2]) < 0.008) next(Phase::Drag);
      break;
    case Phase::Drag: {
      const double q = env_.slide(slide_), err = goal_ - q;
      ++drag_steps_;
      // Out of the handle's gap (pushed sideways past the drawer's posts or the window's fins,
      // or lifted above the bar / fins): start over.
      if (std::abs(s.pos[across] - h[across]) > kAcross[slide_] || std::abs(s.pos[along] - h[along]) > 0.03 ||
          std::abs(s.pos[2] - h[2]) > 0.025) {
        next(Phase::Above);
        break;
      }
      // Move the hand by the opening still missing: it closes the probe's free play in the gap,
      // then carries the slide, and stops as the slide reaches its goal.
      tgt[across] = h[across], tgt[2] = h[2];
      tgt[along] = s.pos[along] + axis * err;
      if ((std::abs(err) < kSlideDone && std::abs(env_.slide_velocity(slide_)) < 0.05) || drag_steps_ > kDragCap)
        next(Phase::Leave);
      break;
    }
    case Phase::Leave:
      tgt[2] = above[2];
      if (s.pos[2] > above[2] - 0.02) next(Phase::Done);
      break;
    case Phase::Done:
      break;
  }
  servo_action(s, tgt, phase_ == Phase::Done || phase_ == Phase::Leave ? s.yaw : yaw, a);
  a[4] = 1;  // the closed fingers are the probe
}

SceneOracle::SceneOracle(SceneEnv& env)
    : env_(env), seq_(env), pick_(env, env.cube_qpos(), env.cube_body()), press_(env), drag_(env) {}

void SceneOracle::set_goal(const SceneState& goal, bool cube_in_drawer) {
  seq_.set_goal(goal, cube_in_drawer), task_ = true, skill_ = Skill::None;
}

void SceneOracle::set_cube_target(const std::array<double, 3>& target) {
  task_ = false, skill_ = Skill::Cube;
  pick_.start(target);
}

void SceneOracle::set_press(int button) {
  task_ = false, skill_ = Skill::Press;
  press_.start(button);
}

void SceneOracle::set_drag(int slide, double goal) {
  task_ = false, skill_ = Skill::Drag;
  drag_.start(slide, goal);
}

void SceneOracle::set_subtask(const Subtask& s) {
  task_ = false;
  begin(s);
}

void SceneOracle::begin(const Subtask& s) {
  switch (s.kind) {
    case Subtask::Kind::Cube: skill_ = Skill::Cube, pick_.start(s.target); break;
    case Subtask::Kind::Button: skill_ = Skill::Press, press_.start(s.index); break;
    case Subtask::Kind::Slide: skill_ = Skill::Drag, drag_.start(s.index, s.goal); break;
    case Subtask::Kind::None: skill_ = Skill::None; break;
  }
}

bool SceneOracle::act(double a[5]) {
  const bool finished = (skill_ == Skill::Cube && pick_.done()) || (skill_ == Skill::Press && press_.done()) ||
                        (skill_ == Skill::Drag && drag_.done());
  if (finished) skill_ = Skill::None;
  if (skill_ == Skill::None && task_) begin(seq_.next());
  switch (skill_) {
    case Skill::Cube: pick_.act(a); return true;
    case Skill::Press: press_.act(a); return true;
    case Skill::Drag: drag_.act(a); return true;
    case Skill::None: break;
  }
  const RobotState s = env_.robot_state();  // done: hold still
  servo_action(s, s.pos, s.yaw, a);
  a[4] = 0;
  return false;
}

}  // namespace otql::manip
