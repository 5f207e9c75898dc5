// Pick and place (OGBench oracles/plan/cube_plan.py:15-76).
#include "envs/manip/plan/poses.h"
#include "envs/manip/plan/skill_plans.h"

namespace otql::manip::plan {

std::vector<Keyframe> cube_keyframes(const CubePlanInput& in, std::mt19937_64& rng, double dt) {
  std::uniform_real_distribution<double> u(0.0, 1.0), pm(-1.0, 1.0);
  // Grasp yaw: the cube's 4-fold symmetry nearest to the hand's yaw (cube_plan.py:20-24).
  const Pose block = shortest_yaw(yaw_0_2pi(in.effector), yaw_0_2pi(in.block), in.block.pos, 4);
  const Pose pick = above(block, 0.1 + 0.1 * u(rng));  // cube_plan.py:26: 0.1 + U(0, 0.1)
  // Place yaw: the goal's symmetry nearest to the yaw the cube was picked with (cube_plan.py:32-36).
  const Pose goal = shortest_yaw(yaw_0_2pi(pick), yaw_0_2pi(in.goal), in.goal.pos, 4);
  const Pose place = above(goal, 0.1 + 0.1 * u(rng));  // cube_plan.py:37, its own draw
  // Clearance (cube_plan.py:44-49): the rotation and xy of the SE(3) midpoint of postpick and
  // place, z of the initial pinch, plus U([−0.1, −0.1, 0], [0.1, 0.1, 0.2]).
  const Pose mid = interpolate(pick, place, 0.5);
  Pose clearance = mid;
  clearance.pos = {mid.pos[0] + 0.1 * pm(rng), mid.pos[1] + 0.1 * pm(rng), in.effector.pos[2] + 0.2 * u(rng)};
  // Nominal times in segments (cube_plan.py:52-63): 0, 1, 2.5, 3.5, 4.5, 5.5, 6.5, 8, 9, 10, 11;
  // grasp 0 until pick_start, 1 from pick_end to place_start, 0 from place_end (:69-74).
  struct Key {
    double segments;
    Pose pose;
    double grasp;
  };
  const Key keys[] = {{0.0, in.effector, 0}, {1.0, pick, 0},      {2.5, block, 0}, {3.5, block, 1},
                      {4.5, pick, 1},        {5.5, clearance, 1}, {6.5, place, 1}, {8.0, goal, 1},
                      {9.0, goal, 0},        {10.0, place, 0},    {11.0, in.final, 0}};
  std::vector<Keyframe> k;
  for (const auto& key : keys) {
    double t = key.segments * dt;
    if (!k.empty()) t += pm(rng) * dt * 0.2;  // cube_plan.py:64-66: ±20 % of a segment, each independent
    k.push_back({t, key.pose, key.grasp});
  }
  return k;
}

}  // namespace otql::manip::plan
