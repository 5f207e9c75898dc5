#include "envs/manip/scene/scene_subtasks.h"

#include <mujoco/mujoco.h>

#include <cmath>

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
// A slide counts as at its goal within 2 cm (half the success radius): the plan oracle drags
// open loop and stops 1-2 cm short of a closed drawer as often as not (scene-task5 was 81/100 with
// 1 cm, every failure a drawer close retried to the time limit).
constexpr double kSlideDone = 0.02;
constexpr double kPlaced = 0.02;     // a table cube counts as placed well inside the 4 cm success radius
}  // namespace

void SceneSampler::random_start(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  double p[3] = {kSceneCubeLow[0] + (kSceneCubeHigh[0] - kSceneCubeLow[0]) * u(rng),
                 kSceneCubeLow[1] + (kSceneCubeHigh[1] - kSceneCubeLow[1]) * u(rng), 0.02};
  env_.set_cube(p, 2 * kPi * u(rng));
  std::array<uint8_t, kLockButtons> b{};
  for (auto& v : b) v = uint8_t(rng() & 1);
  env_.set_slide(0, kDrawerOpen * u(rng));
  env_.set_slide(1, kWindowOpen * u(rng));
  env_.set_buttons(b);
  mj_forward(env_.mj_model(), env_.data());
}

Subtask SceneSampler::sample(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  const double w[4] = {env_.cube_in_drawer() ? 0.0 : 1.0, 1.0, env_.locked(0) ? 0.25 : 1.0, env_.locked(1) ? 0.25 : 1.0};
  double r = u(rng) * (w[0] + w[1] + w[2] + w[3]);
  int pick = 0;
  while (pick < 3 && r >= w[pick]) r -= w[pick], ++pick;
  Subtask s;
  if (pick == 0) {
    std::array<double, 3> target{kSceneCubeLow[0] + (kSceneCubeHigh[0] - kSceneCubeLow[0]) * u(rng),
                                 kSceneCubeLow[1] + (kSceneCubeHigh[1] - kSceneCubeLow[1]) * u(rng), 0.02};
    if (env_.slide(0) < -0.12 && u(rng) < 0.3) {
      // The drawer's middle where it is now (OGBench: a fixed point ± 0.005).
      in_drawer_position(env_.slide(0), target.data());
      target[0] += 0.01 * (u(rng) - 0.5), target[1] += 0.01 * (u(rng) - 0.5);
    }
    s.kind = Subtask::Kind::Cube, s.target = target;
  } else if (pick == 1) {
    s.kind = Subtask::Kind::Button, s.index = int(rng() % kLockButtons);
  } else if (pick == 2) {
    s.kind = Subtask::Kind::Slide, s.index = 0, s.goal = env_.slide(0) >= -0.08 ? kDrawerOpen : 0.0;
  } else {
    s.kind = Subtask::Kind::Slide, s.index = 1, s.goal = env_.slide(1) <= 0.1 ? kWindowOpen : 0.0;
  }
  return s;
}

Subtask SceneSequencer::unlock_or_drag(int slide, double goal) const {
  Subtask s;
  if (env_.locked(slide)) {  // button k locks slide k
    s.kind = Subtask::Kind::Button, s.index = slide;
  } else {
    s.kind = Subtask::Kind::Slide, s.index = slide, s.goal = goal;
  }
  return s;
}

Subtask SceneSequencer::next() const {
  double c[3];
  env_.cube_position(c);
  const bool in_drawer = env_.cube_in_drawer();
  const bool drawer_open = env_.slide(0) < kDrawerOpen + kSlideDone;
  // 1. The cube: into the drawer (opened first), or to its table goal (out of the drawer,
  //    opened first, if it is in there).
  if (goal_in_drawer_ ? !in_drawer
                      : std::hypot(c[0] - goal_.cube[0], c[1] - goal_.cube[1], c[2] - goal_.cube[2]) > kPlaced) {
    if ((goal_in_drawer_ || in_drawer) && !drawer_open) return unlock_or_drag(0, kDrawerOpen);
    Subtask s;
    s.kind = Subtask::Kind::Cube, s.target = goal_.cube;
    if (goal_in_drawer_) in_drawer_position(env_.slide(0), s.target.data());
    return s;
  }
  // 2. The drawer and the window to their goal openings.
  for (int k = 0; k < 2; ++k) {
    const double goal = k == 0 ? goal_.drawer : goal_.window;
    if (std::abs(env_.slide(k) - goal) > kSlideDone) return unlock_or_drag(k, goal);
  }
  // 3. The locks last.
  for (int k = 0; k < kLockButtons; ++k)
    if (env_.buttons()[size_t(k)] != goal_.buttons[size_t(k)]) {
      Subtask s;
      s.kind = Subtask::Kind::Button, s.index = k;
      return s;
    }
  return {};
}

}  // namespace otql::manip
