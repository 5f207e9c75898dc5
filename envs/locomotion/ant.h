// OGBench's ant (ogbench/locomaze/assets/ant.xml and online_locomotion/assets/ant.xml, 1d41409;
// facts in ../shared/locomotion-reference.md §2), as our own MJCF built in code.
//
// Model: timestep 0.02 with RK4, 5 physics steps per action (10 Hz); joint defaults limited,
// armature 1, damping 1; geom defaults condim 3, conaffinity 0, margin 0.01, friction
// (1, 0.5, 0.5), solref (0.02, 1), solimp (0.8, 0.8, 0.01), density 5; a sphere torso (r 0.25)
// at z 0.75 on a free joint; four legs of three capsules (r 0.08), hips about z (±30°), ankles
// as listed in ant_mjcf(); 8 motors of gear 30, ctrlrange ±1, in OGBench's order hip_4, ankle_4,
// hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3.
// The training task ant-xy is envs/locomotion/walker_xy.h.
#pragma once

#include <random>

#include "envs/env.h"
#include "envs/mujoco_model.h"

namespace otql::locomotion {

// The ant's MJCF: a floor plane at (floor_x, floor_y) of half-size (half_x, half_y), the ant,
// and `extra_worldbody` (e.g. maze walls).
struct Floor {
  double x = 0, y = 0, half_x = 40, half_y = 40;
};
std::string ant_mjcf(const Floor& floor = {}, const std::string& extra_worldbody = "");
const MjModelPtr& ant_model();  // the plain ant (one shared model)

constexpr int kAntQpos = 15, kAntQvel = 14, kAntAct = 8;

// Gymnasium's reset of the ant (ant.py reset_model): mj_resetData, qpos = qpos0 + U(−0.1, 0.1)
// on all 15 entries, qvel = 0.1·N(0, 1), mj_forward.
void ant_reset(const mjModel* m, mjData* d, std::mt19937_64& rng);
// One control step of the ant: ctrl ← clip(action), 5 × mj_step; false if MuJoCo flagged bad
// accelerations or the state is not finite.
bool ant_physics_step(const mjModel* m, mjData* d, const float* action);

}  // namespace otql::locomotion
