// A keyframe plan and its sampling (OGBench plan_oracle.py:65-93): keyframes (time, pose with a
// yaw-only rotation, grasp g: 0 open, 1 closed), sampled every dt from t = 0 while t < the last
// keyframe's time (t accumulated by repeated addition, as OGBench's loop): xyz and g linear
// between the two keyframes around t (scipy interp1d), the rotation slerped between them and
// written as its atan2 yaw in (−π, π].
#pragma once

#include <array>
#include <vector>

#include "envs/manip/plan/lie.h"

namespace otql::manip::plan {

struct Keyframe {
  double t;
  Pose pose;
  double grasp;
};

// One plan sample: x, y, z of the pinch, its yaw, the gripper opening target g.
using Sample = std::array<double, 5>;

// The pose and grasp at time t (clamped to the keyframes' span); keyframe times increasing.
Sample sample_at(const std::vector<Keyframe>& k, double t);
// Samples at 0, dt, 2dt, … while t < k.back().t (OGBench's plan, before noise).
std::vector<Sample> sample_plan(const std::vector<Keyframe>& k, double dt);

}  // namespace otql::manip::plan
