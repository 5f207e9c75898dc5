// The walking experts' training tasks (OGBench 'online-ant-xy-v0' / 'online-humanoid-xy-v0':
// online_locomotion/{ant,humanoid}.py with wrappers.py GymXYWrapper / DMCHumanoidXYWrapper,
// 1d41409; ../shared/locomotion-reference.md §4): walk along a unit direction z, redrawn at
// reset and every 100 (ant) / 200 (humanoid) steps; the policy sees the robot's maze
// observation without x, y, then z; 1000 steps; no success (a training task).
//   ant-xy:      29 = qpos[2:15] ⊕ qvel ⊕ z; reward (xy′ − xy)·z of qpos[0:2]; terminated when
//                the torso height leaves [0.2, 1.0] or the state is not finite (Gymnasium's
//                healthy test); reset: the ant's reset noise (ant.py reset_model)
//   humanoid-xy: 69 = the 67 maze values after x, y ⊕ z; reward stand·(1 + 100·(xy′ − xy)·z),
//                stand = tol(head z ≥ 1.4, margin 0.35, gaussian 0.1) · tol(torso zz ≥ 0.9,
//                margin 1.9, linear 0); never terminates; reset: the random orientation without
//                qvel noise (online humanoid.py:224-241)
#pragma once

#include "envs/env.h"
#include "envs/locomotion/walker.h"
#include "envs/mujoco_model.h"

namespace otql::locomotion {

// OGBench's tolerance (online humanoid.py:18-82) for the two sigmoids used here.
double tolerance_gaussian(double x, double lower, double margin, double value_at_margin);
double tolerance_linear(double x, double lower, double margin);

class WalkerXYEnv : public Env {
 public:
  explicit WalkerXYEnv(Walker walker);
  std::string name() const override { return walker_ == Walker::Ant ? "ant-xy" : "humanoid-xy"; }
  const BoxSpace& observation_space() const override { return obs_space_; }
  const BoxSpace& action_space() const override { return act_space_; }
  int max_episode_steps() const override { return 1000; }
  double control_hz() const override { return walker_ == Walker::Ant ? 10.0 : 40.0; }
  void reset(uint64_t seed, float* obs) override;
  StepResult step(const float* action, float* obs) override;
  bool success_from_obs(const float*) const override { return false; }
  std::vector<double> get_state() const override;
  void set_state(const std::vector<double>& state) override;
  const mjModel_* mj_model() const override { return model_.get(); }
  const mjData_* mj_data() const override { return data_.get(); }
  const double* direction() const { return z_; }
  int resample_interval() const { return walker_ == Walker::Ant ? 100 : 200; }

 private:
  void draw_direction();  // z for this episode's k-th draw, from (seed, k) alone
  void write_obs(float* obs) const;
  Walker walker_;
  MjModelPtr model_;
  MjDataPtr data_;
  BoxSpace obs_space_, act_space_;
  uint64_t seed_ = 0;
  int64_t draws_ = 0, t_ = 0;
  double z_[2] = {1, 0};
};

}  // namespace otql::locomotion
