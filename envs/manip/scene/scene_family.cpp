// The scene family's glue: its five tasks and its data-collection experts (closed-loop and plan).
#include <cmath>

#include "envs/manip/family.h"
#include "envs/manip/plan/skill_plans.h"
#include "envs/manip/plan_expert.h"
#include "envs/manip/scene/scene_oracle.h"
#include "envs/manip/scene/scene_subtasks.h"

namespace otql::manip {

namespace {

constexpr double kPi = 3.14159265358979323846;

// The closed-loop expert ('noisy' data, demos).
class SceneExpert : public Expert {
 public:
  explicit SceneExpert(SceneEnv& env) : env_(env), sampler_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 150; }
  void random_start(std::mt19937_64& rng) override { sampler_.random_start(rng); }
  void new_subtask(std::mt19937_64& rng) override { oracle_.set_subtask(sampler_.sample(rng)); }
  void solve_task() override { oracle_.set_goal(env_.task().goal, env_.task().cube_in_drawer()); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  SceneEnv& env_;
  SceneSampler sampler_;
  SceneOracle oracle_;
};

// Where the plan grasps a slide's handle at opening q, and the grasp's yaw. OGBench's plans go
// to its handle sites (scene_env.py:588-598) and close the 2F-85 on the handle with the fingers
// closing along the slide's axis (drawer site yaw ≈ π, window site yaw π/2, both 2-fold:
// drawer.xml:32,45, window.xml:57). Our hand closes its fingers along its own y axis, so the same
// grasp is yaw 0 (≡ π) for the drawer, which slides along y, and π/2 for the window, along x.
// The points are this model's handles (scene_env.h): the window's slot between its two fins (the
// open fingers straddle both fins and close on them); for the drawer, kDrawerGraspDy past the
// hook point of the markov drag (the gap between front panel and bar).
constexpr double kDrawerGraspDy = 0.029;  // the bar's centre (the 2F-85's open fingers straddle it)
constexpr double kHandleYaw[2] = {0.0, kPi / 2};
void slide_grasp(int slide, double q, double p[3]) {
  if (slide == 0) {
    drawer_handle(q, p);
    p[1] += kDrawerGraspDy;
  } else {
    window_handle(q, p);
  }
}

// The plan-oracle expert ('play' data; OGBench's cube, button, drawer and window plan oracles,
// generate_manipspace.py:67-72).
class ScenePlanExpert : public PlanExpert {
 public:
  ScenePlanExpert(SceneEnv& env, const plan::PlanNoise& noise) : PlanExpert(env, noise), scene_(env), sampler_(env), seq_(env) {}
  void random_start(std::mt19937_64& rng) override { sampler_.random_start(rng); }
  // OGBench's health check of scene episodes (generate_manipspace.py:157-167): the cube never
  // at y ≥ 0.29, nor at y ≤ −0.3 unless it is in the drawer (z in [0.06, 0.08]).
  bool healthy() const override {
    double c[3];
    scene_.cube_position(c);
    return !(c[1] >= 0.29) && !(c[1] <= -0.3 && (c[2] < 0.06 || c[2] > 0.08));
  }

 protected:
  Subtask sample_subtask(std::mt19937_64& rng) override {
    Subtask s = sampler_.sample(rng);
    if (s.kind == Subtask::Kind::Cube) s.target_yaw = std::uniform_real_distribution<double>(0, 2 * kPi)(rng);  // scene_env.py:433
    return s;
  }
  void begin_task() override { seq_.set_goal(scene_.task().goal, scene_.task().cube_in_drawer()); }
  Subtask next_task_subtask() override { return seq_.next(); }
  std::vector<plan::Keyframe> keyframes(const Subtask& s, const plan::Pose& hand, std::mt19937_64& rng) override {
    static const plan::ArmBox box{{0.25, -0.2, 0.20}, {0.6, 0.2, 0.35}};  // scene_env.py:35
    const plan::Pose final = plan::random_final_pose(box, rng);
    if (s.kind == Subtask::Kind::Cube) {
      double p[3];
      scene_.cube_position(p);
      return plan::cube_keyframes({hand, plan::pose_from({p[0], p[1], p[2]}, scene_.cube_yaw()),
                                   plan::pose_from(s.target, s.target_yaw), final},
                                  rng);
    }
    if (s.kind == Subtask::Kind::Button) {
      const std::array<double, 3> top{kLockButtonXY[s.index][0], kLockButtonXY[s.index][1], kLockButtonTop};
      // OGBench passes the top's x coordinate as the press yaw (button_plan.py:56-59); kept. The
      // scene's button oracle opens and closes the gripper (generate_manipspace.py:69).
      return plan::button_keyframes({hand, plan::pose_from(top, top[0]), final, false}, rng);
    }
    double h[3], g[3];
    slide_grasp(s.index, scene_.slide(s.index), h);
    slide_grasp(s.index, s.goal, g);
    plan::SlidePlanInput in;
    in.effector = hand, in.final = final;
    in.handle = plan::pose_from({h[0], h[1], h[2]}, kHandleYaw[s.index]);
    in.goal = plan::pose_from({g[0], g[1], g[2]}, kHandleYaw[s.index]);
    in.approach = s.index == 0 ? plan::kDrawerApproach : plan::kWindowApproach;
    return plan::slide_keyframes(in, rng);
  }

 private:
  SceneEnv& scene_;
  SceneSampler sampler_;
  SceneSequencer seq_;
};

}  // namespace

Family scene_family() {
  Family f;
  f.tasks = [] {
    std::vector<TaskEntry> out;
    for (int k = 0; k < 5; ++k) {
      const std::string name = "scene-task" + std::to_string(k + 1);
      out.push_back({name,
                     "scene: cube, drawer, window, two lock buttons (OGBench-style, 20 Hz, 5-D action), task " +
                         std::to_string(k + 1) + " (" + scene_tasks()[size_t(k)].name + "), 750 steps",
                     [=]() -> std::unique_ptr<ManipEnv> {
                       ManipOptions opt;
                       opt.max_steps = 750;
                       // OGBench's scene arm box: y ±0.2 (z [0.2, 0.35] as the default).
                       opt.arm_low[1] = -0.2, opt.arm_high[1] = 0.2;
                       auto model = shared_scene_model("scene", [] { return scene_mjcf(); });
                       return std::make_unique<SceneEnv>(name, model, scene_tasks()[size_t(k)], opt);
                     }});
    }
    return out;
  };
  f.expert = [](ManipEnv& env) -> std::unique_ptr<Expert> {
    auto* s = dynamic_cast<SceneEnv*>(&env);
    return s ? std::make_unique<SceneExpert>(*s) : nullptr;
  };
  f.plan_expert = [](ManipEnv& env, const plan::PlanNoise& noise) -> std::unique_ptr<Expert> {
    auto* s = dynamic_cast<SceneEnv*>(&env);
    return s ? std::make_unique<ScenePlanExpert>(*s, noise) : nullptr;
  };
  return f;
}

}  // namespace otql::manip
