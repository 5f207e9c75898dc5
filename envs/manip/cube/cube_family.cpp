// The cube family's glue: its ten tasks and its data-collection expert.
#include <cmath>

#include "envs/manip/cube/cube_oracle.h"
#include "envs/manip/family.h"

namespace otql::manip {

namespace {

constexpr double kPi = 3.14159265358979323846;

class CubeExpert : public Expert {
 public:
  explicit CubeExpert(CubeEnv& env) : env_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 200; }
  // OGBench: cubes ~ U([0.3, 0.55] × [−0.3, 0.3]) apart from each other, yaw U(0, 2π).
  void random_start(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> x(0.3, 0.55), y(-0.3, 0.3), yaw(0, 2 * kPi);
    std::vector<std::array<double, 2>> placed;
    for (int i = 0; i < env_.num_cubes(); ++i) {
      double p[3] = {0, 0, 0.02};
      for (int tries = 0; tries < 100; ++tries) {
        p[0] = x(rng), p[1] = y(rng);
        bool clear = true;
        for (const auto& q : placed) clear = clear && std::hypot(q[0] - p[0], q[1] - p[1]) > 0.07;
        if (clear) break;
      }
      placed.push_back({p[0], p[1]});
      env_.set_cube(i, p, yaw(rng));
    }
    first_ = true;
    mj_forward(env_.mj_model(), env_.data());
  }
  // A random top cube to a random spot, or (p_stack) onto another top cube: OGBench uses
  // p_stack 0.5 for an episode's first target, then U(0, 0.25) for cube-double, 0 for single.
  void new_subtask(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> u(0, 1), x(0.3, 0.55), y(-0.3, 0.3);
    const int n = env_.num_cubes();
    std::vector<int> tops;
    for (int i = 0; i < n; ++i) {
      double p[3];
      env_.cube_position(i, p);
      bool covered = false;
      for (int j = 0; j < n; ++j) {
        double q[3];
        env_.cube_position(j, q);
        covered = covered || (j != i && std::hypot(q[0] - p[0], q[1] - p[1]) < 0.03 && q[2] > p[2] + 0.02);
      }
      if (!covered) tops.push_back(i);
    }
    const int cube = tops[size_t(u(rng) * double(tops.size())) % tops.size()];
    if (first_) p_stack_ = n > 1 ? 0.5 : 0.0;
    std::array<double, 3> target{x(rng), y(rng), 0.02};
    if (n > 1 && u(rng) < p_stack_) {
      for (int j : tops)
        if (j != cube) {
          double q[3];
          env_.cube_position(j, q);
          target = {q[0], q[1], q[2] + 0.04};
          break;
        }
    }
    if (first_ && n > 1) p_stack_ = 0.25 * u(rng);
    first_ = false;
    oracle_.set_subtask(cube, target);
  }
  void solve_task() override { oracle_.set_goals(env_.task().goal); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  CubeEnv& env_;
  CubeOracle oracle_;
  bool first_ = true;
  double p_stack_ = 0;
};

}  // namespace

Family cube_family() {
  Family f;
  f.tasks = [] {
    std::vector<TaskEntry> out;
    for (int cubes : {1, 2}) {
      const std::string family = cubes == 1 ? "cube-single" : "cube-double";
      const int steps = cubes == 1 ? 200 : 500;  // OGBench max_episode_steps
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
  return f;
}

}  // namespace otql::manip
