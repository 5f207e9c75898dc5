// The plan-oracle expert of a family (OGBench's 'play' recipe, oracles/plan/): each subtask is
// run by a keyframe plan built when it starts (plan/skill_plans.h), sampled every control step,
// noised (plan/plan_follower.h) and followed open loop in sim time. A family supplies three
// things and shares the rest: its subtask sampler (play data: OGBench's set_new_target rules, the
// same sampler as its markov expert), its task sequencer (solve_task: the same ordering as its
// markov oracle) and the plan inputs of a subtask (object poses, the arm box of the final pose).
//
// Play (new_subtask): the plan's random draws (heights, clearance, time jitter, the target's
// yaw, the final pose, the noise) come from the collection's generator. Task (solve_task): the
// sequencer picks the next subtask whenever a plan has ended, until it returns none; then the
// hand holds the last plan sample. The task's draws come from set_seed's generator.
#pragma once

#include <random>
#include <vector>

#include "envs/manip/family.h"
#include "envs/manip/plan/keyframes.h"
#include "envs/manip/plan/plan_follower.h"
#include "envs/manip/plan/poses.h"
#include "envs/manip/subtask.h"

namespace otql::manip {

class PlanExpert : public Expert {
 public:
  PlanExpert(ManipEnv& env, const plan::PlanNoise& noise) : env_(env), noise_(noise) {}
  double default_random_prob() const override { return 0.0; }  // 'play': no random actions (commands.sh play lines)
  int subtask_cap() const override { return 1 << 30; }         // a plan ends by itself
  void new_subtask(std::mt19937_64& rng) override;
  void solve_task() override;
  bool act(double a[5]) override;
  void set_seed(uint64_t seed) override { rng_.seed(seed); }

  const plan::PlanFollower& follower() const { return follower_; }
  // The action of the last act() without the plan's noise (for analysis: play vs noisy data).
  const double* noiseless_action() const { return clean_action_; }
  const Subtask& subtask() const { return current_; }
  void set_noise(const plan::PlanNoise& noise) { noise_ = noise; }

 protected:
  // The family's parts.
  virtual Subtask sample_subtask(std::mt19937_64& rng) = 0;  // play data (set_new_target)
  virtual void begin_task() = 0;                             // the sequencer takes the task's goal
  virtual Subtask next_task_subtask() = 0;                   // kind None: the task is done
  // Keyframes for `s` from the hand's pose now (the final pose drawn inside, from `rng`).
  virtual std::vector<plan::Keyframe> keyframes(const Subtask& s, const plan::Pose& hand, std::mt19937_64& rng) = 0;

  plan::Effector effector() const;
  ManipEnv& env_;

 private:
  void begin(const Subtask& s, std::mt19937_64& rng);
  plan::PlanNoise noise_;
  plan::PlanFollower follower_;
  Subtask current_;
  std::mt19937_64 rng_{0};
  bool task_ = false;
  double clean_action_[5] = {0, 0, 0, 0, 0};
};

}  // namespace otql::manip
