// The puzzle family's glue: its five tasks and its data-collection expert.
#include "envs/manip/family.h"
#include "envs/manip/puzzle/puzzle_oracle.h"

namespace otql::manip {

namespace {

class PuzzleExpert : public Expert {
 public:
  explicit PuzzleExpert(PuzzleEnv& env) : env_(env), oracle_(env) {}
  double default_random_prob() const override { return 0.2; }
  int subtask_cap() const override { return 100; }
  void random_start(std::mt19937_64& rng) override {  // a random board
    Board b{};
    for (auto& v : b) v = uint8_t(rng() & 1);
    env_.set_board(b);
    mj_forward(env_.mj_model(), env_.data());
  }
  void new_subtask(std::mt19937_64& rng) override { oracle_.set_press(int(rng() % kButtons)); }
  void solve_task() override { oracle_.set_goal(env_.task().goal); }
  bool act(double a[5]) override { return oracle_.act(a); }

 private:
  PuzzleEnv& env_;
  PuzzleOracle oracle_;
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
  return f;
}

}  // namespace otql::manip
