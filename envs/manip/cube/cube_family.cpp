// The cube family's glue: its ten tasks and its data-collection experts (closed-loop and plan).
#include <cmath>

#include "envs/manip/cube/cube_oracle.h"
#include "envs/manip/cube/cube_subtasks.h"
#include "envs/manip/family.h"
#include "envs/manip/plan/skill_plans.h"
#include "envs/manip/plan_expert.h"

namespace otql::manip {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The closed-loop expert ('noisy' data, demos).
class CubeExpert : public Expert {
 public:
  explicit CubeExpert(CubeEnv& env) : env_(env), sampler_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 200; }
  void random_start(std::mt19937_64& rng) override { sampler_.random_start(rng); }
  void new_subtask(std::mt19937_64& rng) override {
    const Subtask s = sampler_.sample(rng);
    oracle_.set_subtask(s.index, s.target);
  }
  void solve_task() override { oracle_.set_goals(env_.task().goal); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  CubeEnv& env_;
  CubeSampler sampler_;
  CubeOracle oracle_;
};

// The plan-oracle expert ('play' data; OGBench CubePlanOracle, cube_plan.py:78-107).
class CubePlanExpert : public PlanExpert {
 public:
  CubePlanExpert(CubeEnv& env, const plan::PlanNoise& noise) : PlanExpert(env, noise), cube_(env), sampler_(env), seq_(env) {}
  void random_start(std::mt19937_64& rng) override { sampler_.random_start(rng); }

 protected:
  Subtask sample_subtask(std::mt19937_64& rng) override {
    Subtask s = sampler_.sample(rng);
    s.target_yaw = std::uniform_real_distribution<double>(0, 2 * kPi)(rng);  // cube_env.py:683
    return s;
  }
  void begin_task() override { seq_.set_goals(cube_.task().goal); }
  Subtask next_task_subtask() override { return seq_.next(); }  // task goals: identity quaternion, yaw 0 (cube_env.py:637-638)
  std::vector<plan::Keyframe> keyframes(const Subtask& s, const plan::Pose& hand, std::mt19937_64& rng) override {
    // The arm box of the final pose (manipspace_env.py:68, kept by cube_env.py).
    static const plan::ArmBox box{{0.25, -0.35, 0.20}, {0.6, 0.35, 0.35}};
    plan::CubePlanInput in;
    in.effector = hand;
    in.final = plan::random_final_pose(box, rng);
    double p[3];
    cube_.cube_position(s.index, p);
    in.block = plan::pose_from({p[0], p[1], p[2]}, cube_.cube_yaw(s.index));
    in.goal = plan::pose_from(s.target, s.target_yaw);
    return plan::cube_keyframes(in, rng);
  }

 private:
  CubeEnv& cube_;
  CubeSampler sampler_;
  CubeSequencer seq_;
};

}  // namespace

Family cube_family() {
  Family f;
  f.tasks = [] {
    std::vector<TaskEntry> out;
    for (int cubes : {1, 2, 3}) {
      const std::string family = cubes == 1 ? "cube-single" : cubes == 2 ? "cube-double" : "cube-triple";
      const int steps = cubes == 1 ? 200 : cubes == 2 ? 500 : 1000;  // OGBench max_episode_steps (__init__.py)
      for (int k = 0; k < 5; ++k) {
        const std::string name = family + "-task" + std::to_string(k + 1);
        out.push_back({name,
                       family + " (OGBench-style, 20 Hz, 5-D action), task " + std::to_string(k + 1) + ", " +
                           std::to_string(steps) + " steps",
                       [=]() -> std::unique_ptr<ManipEnv> {
                         ManipOptions opt;
                         opt.max_steps = steps;
                         auto model = shared_scene_model(family, [=] { return cube_mjcf(cubes); });
                         return std::make_unique<CubeEnv>(name, model, cube_tasks(cubes)[size_t(k)], opt);
                       }});
      }
    }
    return out;
  };
  f.expert = [](ManipEnv& env) -> std::unique_ptr<Expert> {
    auto* c = dynamic_cast<CubeEnv*>(&env);
    return c ? std::make_unique<CubeExpert>(*c) : nullptr;
  };
  f.plan_expert = [](ManipEnv& env, const plan::PlanNoise& noise) -> std::unique_ptr<Expert> {
    auto* c = dynamic_cast<CubeEnv*>(&env);
    return c ? std::make_unique<CubePlanExpert>(*c, noise) : nullptr;
  };
  return f;
}

}  // namespace otql::manip
