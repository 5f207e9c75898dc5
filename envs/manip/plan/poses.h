// The pose helpers of OGBench's PlanOracle (plan_oracle.py:35-63) and the random final pose
// every skill plan ends in (cube_plan.py:85-88, button_plan.py:52-55, drawer_plan.py:64-67).
#pragma once

#include <array>
#include <random>

#include "envs/manip/plan/lie.h"

namespace otql::manip::plan {

// The pose h higher in world z, rotation kept (above, plan_oracle.py:35-42).
Pose above(const Pose& p, double h);
// The yaw of a pose in [0, 2π) (get_yaw, plan_oracle.py:50-54).
double yaw_0_2pi(const Pose& p);
// The object's yaw among obj_yaw + k·2π/n, k = −n…n, nearest to eff_yaw (the first of equals),
// as a pose at `pos` (shortest_yaw, plan_oracle.py:56-63). Both yaws as yaw_0_2pi gives them.
Pose shortest_yaw(double eff_yaw, double obj_yaw, const std::array<double, 3>& pos, int n);

// A box of pinch positions (OGBench's _arm_sampling_bounds).
struct ArmBox {
  std::array<double, 3> low, high;
};
// Uniform position in the box, yaw ~ U(−π, π).
Pose random_final_pose(const ArmBox& box, std::mt19937_64& rng);

}  // namespace otql::manip::plan
