// The open-microwave family's glue: the task and its expert (grasp the handle bar, pull it
// along the door's arc, let go).
#include <algorithm>
#include <cmath>

#include "envs/manip/family.h"
#include "envs/manip/microwave/microwave_env.h"
#include "envs/manip/pick_place.h"

namespace otql::manip {

namespace {

// The pads close on the bar's upper half: centred on the bar, the 2F-85's pads (3.75 cm tall) reach
// down to its foot, which turns into them as the door swings.
constexpr double kGraspAbove = 0.02;

class MicrowaveExpert : public Expert {
 public:
  explicit MicrowaveExpert(MicrowaveEnv& env) : env_(env) {}
  double default_random_prob() const override { return 0.1; }
  int subtask_cap() const override { return 60; }
  void random_start(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> q(0.0, 1.6);
    env_.set_door(q(rng));
    mj_forward(env_.mj_model(), env_.data());
  }
  // Play data: the door to a random angle (opening or closing it).
  void new_subtask(std::mt19937_64& rng) override {
    std::uniform_real_distribution<double> q(0.0, 1.6);
    start(q(rng));
  }
  void solve_task() override { start(1.4); }
  bool act(double a[5]) override {
    const RobotState s = env_.robot_state();
    const double q = env_.door_angle();
    double h[3];
    env_.handle_at(q, h);
    h[2] += kGraspAbove;
    double tgt[3] = {h[0], h[1], h[2] + 0.12};
    double grip = -1;
    ++phase_steps_;
    const bool touching = finger_touches(env_.mj_model(), env_.mj_data(), env_.robot(), handle_body());
    switch (phase_) {
      case 0:  // above the bar, open
        if (std::hypot(s.pos[0] - h[0], s.pos[1] - h[1]) < 0.006 && s.opening < 0.15) next(1);
        break;
      case 1:  // down around it
        tgt[2] = h[2];
        if (std::abs(s.pos[2] - h[2]) < 0.008) next(2);
        break;
      case 2:  // close
        tgt[2] = h[2], grip = 1;
        if (phase_steps_ >= 3 && touching && std::abs(s.opening_vel) < 0.2) next(3);
        else if (phase_steps_ > 12) next(0);
        break;
      case 3: {  // drag the bar along the arc toward the target angle, 0.25 rad ahead at most
        grip = 1;
        const double step = std::clamp(goal_ - q, -0.1, 0.1);
        env_.handle_at(q + step, tgt);
        tgt[2] += kGraspAbove;
        if (!touching) next(0);
        else if (std::abs(goal_ - q) < 0.03) next(4);
        break;
      }
      case 4:  // let go and rise
        tgt[0] = s.pos[0], tgt[1] = s.pos[1], tgt[2] = s.opening < 0.15 ? h[2] + 0.12 : s.pos[2];
        if (s.opening < 0.15 && s.pos[2] > h[2] + 0.08) {
          hold_still(env_.control_state(), -1, a);
          return false;
        }
        break;
    }
    servo_action(env_.control_state(), tgt, s.yaw, a);
    a[4] = grip;
    return true;
  }

 private:
  void start(double goal) { goal_ = goal, phase_ = 0, phase_steps_ = 0; }
  void next(int p) { phase_ = p, phase_steps_ = 0; }
  int handle_body() const { return mj_name2id(env_.mj_model(), mjOBJ_BODY, "handle"); }
  MicrowaveEnv& env_;
  double goal_ = 1.4;
  int phase_ = 0, phase_steps_ = 0;
};

}  // namespace

Family microwave_family() {
  Family f;
  f.tasks = [] {
    return std::vector<TaskEntry>{
        {"open-microwave", "open-microwave: pull the door open past 60 degrees (LeRobot-style, 10 Hz, 4-D action), 150 steps",
         []() -> std::unique_ptr<ManipEnv> {
           ManipOptions opt;
           opt.control_hz = 10, opt.max_steps = 150, opt.yaw_action = false, opt.random_arm = false;
           opt.control = ManipOptions::Control::GymHil;
           return std::make_unique<MicrowaveEnv>("open-microwave", shared_scene_model("open-microwave", microwave_mjcf),
                                                 opt);
         }}};
  };
  f.expert = [](ManipEnv& env) -> std::unique_ptr<Expert> {
    auto* m = dynamic_cast<MicrowaveEnv*>(&env);
    return m ? std::make_unique<MicrowaveExpert>(*m) : nullptr;
  };
  return f;
}

}  // namespace otql::manip
