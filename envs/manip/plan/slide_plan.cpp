// Drawer and window (OGBench oracles/plan/drawer_plan.py:10-56, window_plan.py:10-56: the same
// plan with approach heights 0.12 and 0.06).
#include "envs/manip/plan/poses.h"
#include "envs/manip/plan/skill_plans.h"

namespace otql::manip::plan {

std::vector<Keyframe> slide_keyframes(const SlidePlanInput& in, std::mt19937_64& rng, double dt) {
  std::uniform_real_distribution<double> pm(-1.0, 1.0);
  // Both grasp yaws: the handle's yaw (2-fold) nearest to the hand's initial yaw (drawer_plan.py:13-24;
  // the goal uses the initial handle's yaw too).
  const double eff = yaw_0_2pi(in.effector), obj = yaw_0_2pi(in.handle);
  const Pose grasp = shortest_yaw(eff, obj, in.handle.pos, 2);
  const Pose goal = shortest_yaw(eff, obj, in.goal.pos, 2);
  // Times (:36-46): 0, dt, +0.5 dt ×5, +dt, each non-initial ±10 % of a segment; grasps (:49-54):
  // closed at grasp_end and move, open again at release.
  struct Key {
    double segments;
    Pose pose;
    double grasp;
  };
  const Key keys[] = {{0.0, in.effector, 0},          {1.0, above(grasp, in.approach), 0}, {1.5, grasp, 0},
                      {2.0, grasp, 1},                {2.5, goal, 1},                      {3.0, goal, 0},
                      {3.5, above(goal, in.approach), 0}, {4.5, in.final, 0}};
  std::vector<Keyframe> k;
  for (const auto& key : keys) {
    double t = key.segments * dt;
    if (!k.empty()) t += pm(rng) * dt * 0.1;
    k.push_back({t, key.pose, key.grasp});
  }
  return k;
}

}  // namespace otql::manip::plan
