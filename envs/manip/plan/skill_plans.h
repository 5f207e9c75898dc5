// The keyframes of OGBench's plan skills (oracles/plan/{cube,button,drawer,window}_plan.py),
// from plain inputs (poses in the world frame; no env): each returns the keyframes in time
// order, starting at the effector's pose at t = 0 and ending at `final` (a random pose in the
// arm box, poses.h). `dt` is the segment duration (PlanOracle segment_dt 0.4,
// plan_oracle.py:15); the random draws (heights, clearance, time jitter) come from `rng`.
#pragma once

#include <array>
#include <random>
#include <vector>

#include "envs/manip/plan/keyframes.h"
#include "envs/manip/plan/lie.h"

namespace otql::manip::plan {

constexpr double kSegmentDt = 0.4;  // plan_oracle.py:15

// Pick the block at `block` (its pose: centre and yaw) and place it at `goal` (cube_plan.py).
struct CubePlanInput {
  Pose effector, block, goal, final;
};
std::vector<Keyframe> cube_keyframes(const CubePlanInput& in, std::mt19937_64& rng, double dt = kSegmentDt);

// Press the button whose top is at `top` (button_plan.py). `always_closed`: the puzzle's
// gripper stays closed throughout (generate_manipspace.py:80-85).
struct ButtonPlanInput {
  Pose effector, button, final;
  bool always_closed = false;
};
std::vector<Keyframe> button_keyframes(const ButtonPlanInput& in, std::mt19937_64& rng, double dt = kSegmentDt);

// Grasp a slide's handle at `handle` and move it to `goal` (the handle where the slide is at its
// goal opening), approaching and leaving `approach` above (drawer_plan.py: 0.12, window_plan.py:
// 0.06). The handle's yaw (with its π symmetry) sets the grasp's yaw at both ends.
struct SlidePlanInput {
  Pose effector, handle, goal, final;
  double approach = 0.12;
};
std::vector<Keyframe> slide_keyframes(const SlidePlanInput& in, std::mt19937_64& rng, double dt = kSegmentDt);
constexpr double kDrawerApproach = 0.12;  // drawer_plan.py:26,31
constexpr double kWindowApproach = 0.06;  // window_plan.py:26,31

}  // namespace otql::manip::plan
