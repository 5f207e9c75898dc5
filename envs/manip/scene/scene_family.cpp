// The scene family's glue: its five tasks and its data-collection expert.
#include <cmath>

#include "envs/manip/family.h"
#include "envs/manip/scene/scene_oracle.h"

namespace otql::manip {

namespace {

constexpr double kPi = 3.14159265358979323846;
// OGBench scene_env.py: object (and cube target) sampling box.
constexpr double kCubeLow[2] = {0.3, -0.07}, kCubeHigh[2] = {0.45, 0.18};

class SceneExpert : public Expert {
 public:
  explicit SceneExpert(SceneEnv& env) : env_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 150; }
  // OGBench data collection: the cube ~ U(box), yaw U(0, 2π); random button states; drawer
  // U(−0.16, 0), window U(0, 0.2); each lock holds its slide where it is.
  void random_start(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> u(0, 1);
    double p[3] = {kCubeLow[0] + (kCubeHigh[0] - kCubeLow[0]) * u(rng), kCubeLow[1] + (kCubeHigh[1] - kCubeLow[1]) * u(rng),
                   0.02};
    env_.set_cube(p, 2 * kPi * u(rng));
    std::array<uint8_t, kLockButtons> b{};
    for (auto& v : b) v = uint8_t(rng() & 1);
    env_.set_slide(0, kDrawerOpen * u(rng));
    env_.set_slide(1, kWindowOpen * u(rng));
    env_.set_buttons(b);
    mj_forward(env_.mj_model(), env_.data());
  }
  // OGBench's set_new_target: a subtask drawn with weights cube 1 (0 while it is in the drawer),
  // buttons 1, drawer and window 1 each (0.25 while locked: the attempt fails, as in OGBench's
  // data); the cube goes to a random spot, or w.p. 0.3 into the drawer when it is open
  // (q < −0.12); a button is pressed; a slide goes to its other end.
  void new_subtask(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> u(0, 1);
    const double w[4] = {env_.cube_in_drawer() ? 0.0 : 1.0, 1.0, env_.locked(0) ? 0.25 : 1.0,
                         env_.locked(1) ? 0.25 : 1.0};
    double r = u(rng) * (w[0] + w[1] + w[2] + w[3]);
    int pick = 0;
    while (pick < 3 && r >= w[pick]) r -= w[pick], ++pick;
    if (pick == 0) {
      std::array<double, 3> target{kCubeLow[0] + (kCubeHigh[0] - kCubeLow[0]) * u(rng),
                                   kCubeLow[1] + (kCubeHigh[1] - kCubeLow[1]) * u(rng), 0.02};
      if (env_.slide(0) < -0.12 && u(rng) < 0.3) {
        // The drawer's middle where it is now (OGBench: a fixed point ± 0.005).
        in_drawer_position(env_.slide(0), target.data());
        target[0] += 0.01 * (u(rng) - 0.5), target[1] += 0.01 * (u(rng) - 0.5);
      }
      oracle_.set_cube_target(target);
    } else if (pick == 1) {
      oracle_.set_press(int(rng() % kLockButtons));
    } else if (pick == 2) {
      oracle_.set_drag(0, env_.slide(0) >= -0.08 ? kDrawerOpen : 0.0);
    } else {
      oracle_.set_drag(1, env_.slide(1) <= 0.1 ? kWindowOpen : 0.0);
    }
  }
  void solve_task() override { oracle_.set_goal(env_.task().goal, env_.task().cube_in_drawer()); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  SceneEnv& env_;
  SceneOracle oracle_;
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
  return f;
}

}  // namespace otql::manip
