// The puzzle family's glue: its five tasks and its data-collection experts (closed-loop and plan).
#include "envs/manip/family.h"
#include "envs/manip/plan/skill_plans.h"
#include "envs/manip/plan_expert.h"
#include "envs/manip/puzzle/puzzle_oracle.h"
#include "envs/manip/puzzle/puzzle_subtasks.h"

namespace otql::manip {

namespace {

// The closed-loop expert ('noisy' data, demos).
class PuzzleExpert : public Expert {
 public:
  explicit PuzzleExpert(PuzzleEnv& env) : env_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.2; }
  int subtask_cap() const override { return 100; }
  void random_start(std::mt19937_64& rng) override { puzzle_random_start(env_, rng); }
  void new_subtask(std::mt19937_64& rng) override { oracle_.set_press(puzzle_random_press(rng).index); }
  void solve_task() override { oracle_.set_goal(env_.task().goal); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  PuzzleEnv& env_;
  PuzzleOracle oracle_;
};

// The plan-oracle expert ('play' data; OGBench's ButtonPlanOracle with the gripper always
// closed, generate_manipspace.py:79-86).
class PuzzlePlanExpert : public PlanExpert {
 public:
  PuzzlePlanExpert(PuzzleEnv& env, const plan::PlanNoise& noise) : PlanExpert(env, noise), puzzle_(env) {}
  void random_start(std::mt19937_64& rng) override { puzzle_random_start(puzzle_, rng); }

 protected:
  Subtask sample_subtask(std::mt19937_64& rng) override { return puzzle_random_press(rng); }
  void begin_task() override {}
  Subtask next_task_subtask() override {
    Subtask s;
    const int k = puzzle_next_press(puzzle_, puzzle_.task().goal);
    if (k >= 0) s.kind = Subtask::Kind::Button, s.index = k;
    return s;
  }
  std::vector<plan::Keyframe> keyframes(const Subtask& s, const plan::Pose& hand, std::mt19937_64& rng) override {
    static const plan::ArmBox box{{0.25, -0.2, 0.20}, {0.6, 0.2, 0.25}};  // puzzle_env.py:54
    double top[3];
    button_position(s.index, top);
    // OGBench passes the top's x coordinate as the press yaw (button_plan.py:56-59); kept.
    return plan::button_keyframes({hand, plan::pose_from({top[0], top[1], top[2]}, top[0]),
                                   plan::random_final_pose(box, rng), true},
                                  rng);
  }

 private:
  PuzzleEnv& puzzle_;
};

}  // namespace

Family puzzle_family() {
  Family f;
  f.tasks = [] {
    std::vector<TaskEntry> out;
    for (int k = 0; k < 5; ++k) {
      const std::string name = "puzzle-3x3-task" + std::to_string(k + 1);
      out.push_back({name,
                     "puzzle-3x3 Lights Out (OGBench-style, 20 Hz, 5-D action), task " + std::to_string(k + 1) +
                         ", 500 steps",
                     [=]() -> std::unique_ptr<ManipEnv> {
                       ManipOptions opt;
                       opt.max_steps = 500;
                       // OGBench's puzzle arm box: y ±0.2, z [0.2, 0.25].
                       opt.arm_low[1] = -0.2, opt.arm_high[1] = 0.2, opt.arm_high[2] = 0.25;
                       auto model = shared_scene_model("puzzle-3x3", [] { return puzzle_mjcf(); });
                       return std::make_unique<PuzzleEnv>(name, model, puzzle_tasks()[size_t(k)], opt);
                     }});
    }
    return out;
  };
  f.expert = [](ManipEnv& env) -> std::unique_ptr<Expert> {
    auto* p = dynamic_cast<PuzzleEnv*>(&env);
    return p ? std::make_unique<PuzzleExpert>(*p) : nullptr;
  };
  f.plan_expert = [](ManipEnv& env, const plan::PlanNoise& noise) -> std::unique_ptr<Expert> {
    auto* p = dynamic_cast<PuzzleEnv*>(&env);
    return p ? std::make_unique<PuzzlePlanExpert>(*p, noise) : nullptr;
  };
  return f;
}

}  // namespace otql::manip
