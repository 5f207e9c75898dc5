// OGBench's ant (ogbench/locomaze/assets/ant.xml and online_locomotion/assets/ant.xml, 1d41409;
// facts in ../shared/locomotion-reference.md §2), as our own MJCF built in code, and its
// goal-direction training task ('online-ant-xy-v0': online_locomotion/ant.py + wrappers.py
// GymXYWrapper; §4), on which the SAC walking expert is trained.
//
// Model: timestep 0.02 with RK4, 5 physics steps per action (10 Hz); joint defaults limited,
// armature 1, damping 1; geom defaults condim 3, conaffinity 0, margin 0.01, friction
// (1, 0.5, 0.5), solref (0.02, 1), solimp (0.8, 0.8, 0.01), density 5; a sphere torso (r 0.25)
// at z 0.75 on a free joint; four legs of three capsules (r 0.08), hips about z (±30°), ankles
// as listed in ant_mjcf(); 8 motors of gear 30, ctrlrange ±1, in OGBench's order hip_4, ankle_4,
// hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3.
//
// ant-xy: observation qpos[2:15] ⊕ qvel (14) ⊕ z (2) = 29, z a unit direction redrawn at reset
// and every 100 steps; reward (xy′ − xy)·z of qpos[0:2]; terminated when the torso height leaves
// [0.2, 1.0] or the state is not finite (Gymnasium's healthy test); 1000 steps. Reset: qpos0 +
// U(−0.1, 0.1) on all 15 entries (the quaternion not renormalized), qvel 0.1·N(0, 1) (ant.py
// reset_model, reset_noise_scale 0.1). No success: it is a training task.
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

class AntXYEnv : public Env {
 public:
  AntXYEnv();
  std::string name() const override { return "ant-xy"; }
  const BoxSpace& observation_space() const override { return obs_space_; }
  const BoxSpace& action_space() const override { return act_space_; }
  int max_episode_steps() const override { return 1000; }
  double control_hz() const override { return 10.0; }
  void reset(uint64_t seed, float* obs) override;
  StepResult step(const float* action, float* obs) override;
  bool success_from_obs(const float*) const override { return false; }
  std::vector<double> get_state() const override;
  void set_state(const std::vector<double>& state) override;
  const mjModel_* mj_model() const override { return model_.get(); }
  const mjData_* mj_data() const override { return data_.get(); }
  const double* direction() const { return z_; }

  static constexpr int kResample = 100;  // wrappers.py GymXYWrapper resample_interval (ant)

 private:
  void draw_direction();  // z for this episode's k-th draw, from (seed, k) alone
  void write_obs(float* obs) const;
  MjModelPtr model_;
  MjDataPtr data_;
  BoxSpace obs_space_, act_space_;
  uint64_t seed_ = 0;
  int64_t draws_ = 0, t_ = 0;
  double z_[2] = {1, 0};
};

// Gymnasium's reset of the ant (ant.py reset_model): mj_resetData, qpos = qpos0 + U(−0.1, 0.1)
// on all 15 entries, qvel = 0.1·N(0, 1), mj_forward.
void ant_reset(const mjModel* m, mjData* d, std::mt19937_64& rng);
// One control step of the ant: ctrl ← clip(action), 5 × mj_step; false if MuJoCo flagged bad
// accelerations or the state is not finite.
bool ant_physics_step(const mjModel* m, mjData* d, const float* action);

}  // namespace otql::locomotion
