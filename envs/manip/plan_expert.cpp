#include "envs/manip/plan_expert.h"

#include <mujoco/mujoco.h>

#include <algorithm>

namespace otql::manip {

plan::Effector PlanExpert::effector() const {
  const RobotState s = env_.robot_state();
  // OGBench's oracle reads the opening as the observation gives it, clipped to [0, 1]
  // (manipspace_env.py:434-436); ours can leave that range when a finger is pushed open.
  return {{s.pos[0], s.pos[1], s.pos[2]}, s.yaw, std::clamp(s.opening, 0.0, 1.0)};
}

void PlanExpert::begin(const Subtask& s, std::mt19937_64& rng) {
  current_ = s;
  const plan::Effector e = effector();
  const plan::Pose hand = plan::pose_from({e.pos[0], e.pos[1], e.pos[2]}, e.yaw);
  // The plan starts now (t_init = info['time'] at the oracle's reset, cube_plan.py:104).
  auto clean = plan::sample_plan(keyframes(s, hand, rng), plan::kControlDt);
  auto noisy = clean;
  plan::add_plan_noise(noisy, noise_.level, noise_.smoothing, rng);
  follower_.start(std::move(noisy), env_.mj_data()->time, std::move(clean));
}

void PlanExpert::new_subtask(std::mt19937_64& rng) {
  task_ = false;
  begin(sample_subtask(rng), rng);
}

void PlanExpert::solve_task() {
  task_ = true;
  follower_ = {};
  current_ = {};
  begin_task();
}

bool PlanExpert::act(double a[5]) {
  if (task_ && (!follower_.active() || follower_.done())) {
    const Subtask next = next_task_subtask();
    if (next.kind != Subtask::Kind::None) begin(next, rng_);
  }
  if (!follower_.active()) {  // nothing to do from the start: hold still
    for (int k = 0; k < 5; ++k) a[k] = clean_action_[k] = 0;
    return false;
  }
  const bool was_done = follower_.done();
  const plan::Effector e = effector();
  follower_.action(e, env_.mj_data()->time, a);
  follower_.noiseless_action(e, env_.mj_data()->time, clean_action_);
  if (task_) return !was_done;  // done and nothing new: the task is finished
  return !follower_.done();
}

}  // namespace otql::manip
