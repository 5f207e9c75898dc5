// The arrange-boxes family's glue: the task and its expert (pick each box, place it on its pad).
#include <cmath>

#include "envs/manip/boxes/arrange_boxes_env.h"
#include "envs/manip/family.h"
#include "envs/manip/pick_place.h"

namespace otql::manip {

namespace {

// A box resting on its pad: the pad's centre, 2 cm up.
std::array<double, 3> on_pad(int box) {
  auto p = pad_centre(box);
  p[2] = 0.02;
  return p;
}

class ArrangeBoxesExpert : public Expert {
 public:
  explicit ArrangeBoxesExpert(ArrangeBoxesEnv& env) : env_(env) {
    // Low carries: 100 steps of at most 2.5 cm hold two pick-and-places only if the hand travels
    // 8 cm above the table (over a 4 cm box) and stops 6 cm above a box.
    for (int i = 0; i < kArrangeBoxes; ++i) {
      skills_.emplace_back(env, env.box_qpos(i), env.box_body(i));
      skills_.back().set_heights(0.08, 0.06);
    }
  }
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 60; }
  void random_start(std::mt19937_64&) override {}  // the task's own random reset
  // Play data: a random box to a random spot or to its pad.
  void new_subtask(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> u(0, 1), x(0.28, 0.55), y(-0.25, 0.25);
    active_ = int(rng() % kArrangeBoxes);
    solving_ = false;
    skills_[size_t(active_)].start(u(rng) < 0.5 ? on_pad(active_) : std::array<double, 3>{x(rng), y(rng), 0.02});
  }
  void solve_task() override { solving_ = true, active_ = -1; }
  bool act(double a[5]) override {
    if (solving_ && (active_ < 0 || skills_[size_t(active_)].done())) {
      active_ = next_box();
      if (active_ >= 0) skills_[size_t(active_)].start(on_pad(active_));
    }
    if (active_ < 0 || skills_[size_t(active_)].done()) {
      hold_still(env_.control_state(), -1, a);
      return false;
    }
    skills_[size_t(active_)].act(a);
    return true;
  }

 private:
  // The box to place next: the first of the shorter tour (hand → box → its pad → the other box →
  // its pad, in xy) over the boxes not yet on their pads; −1 when none is left. 100 steps of at
  // most 2.5 cm leave no time for the longer tour (gym-hil's slots reach y ±0.3).
  int next_box() const {
    const RobotState c = env_.control_state();
    std::array<std::array<double, 3>, kArrangeBoxes> box;
    for (int i = 0; i < kArrangeBoxes; ++i) env_.box_position(i, box[size_t(i)].data());
    const auto dist = [](const double* a, const double* b) { return std::hypot(a[0] - b[0], a[1] - b[1]); };
    int best = -1;
    double best_cost = 0;
    for (int i = 0; i < kArrangeBoxes; ++i) {
      if (resting_on_pad(i)) continue;
      const auto pad = on_pad(i);
      double cost = dist(c.pos, box[size_t(i)].data()) + dist(box[size_t(i)].data(), pad.data());
      for (int j = 0; j < kArrangeBoxes; ++j)
        if (j != i && !resting_on_pad(j))
          cost += dist(pad.data(), box[size_t(j)].data()) + dist(box[size_t(j)].data(), on_pad(j).data());
      if (best < 0 || cost < best_cost) best = i, best_cost = cost;
    }
    return best;
  }
  // Placed well inside the success radius (the expert never stops on its edge).
  bool resting_on_pad(int i) const {
    double p[3];
    env_.box_position(i, p);
    const auto t = on_pad(i);
    return std::hypot(p[0] - t[0], p[1] - t[1], p[2] - t[2]) < 0.012;
  }
  ArrangeBoxesEnv& env_;
  std::vector<PickPlace> skills_;
  int active_ = -1;
  bool solving_ = false;
};

}  // namespace

Family boxes_family() {
  Family f;
  f.tasks = [] {
    return std::vector<TaskEntry>{
        {"arrange-boxes", "arrange-boxes: two boxes onto the pads of their colour (LeRobot-style, 10 Hz, 4-D action), 100 steps",
         []() -> std::unique_ptr<ManipEnv> {
           ManipOptions opt;
           opt.control_hz = 10, opt.max_steps = 100, opt.yaw_action = false, opt.random_arm = false;
           opt.control = ManipOptions::Control::GymHil;
           return std::make_unique<ArrangeBoxesEnv>("arrange-boxes", shared_scene_model("arrange-boxes", arrange_boxes_mjcf),
                                                    opt);
         }}};
  };
  f.expert = [](ManipEnv& env) -> std::unique_ptr<Expert> {
    auto* b = dynamic_cast<ArrangeBoxesEnv*>(&env);
    return b ? std::make_unique<ArrangeBoxesExpert>(*b) : nullptr;
  };
  return f;
}

}  // namespace otql::manip
