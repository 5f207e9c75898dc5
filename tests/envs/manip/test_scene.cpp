// The scene family: locks that hold against the gripper and release after a press, one toggle
// per press, the observation layout, exact state round trips, the single-task reward timing,
// play subtasks, and the scripted expert on the five tasks.
#include <catch2/catch.hpp>

#include <mujoco/mujoco.h>

#include <cmath>
#include <random>
#include <vector>

#include "envs/manip/family.h"
#include "envs/manip/scene/scene_oracle.h"

using namespace otql;
using namespace otql::manip;

namespace {

// Task k (1..5) straight from the family (whether or not the registry lists it yet).
std::unique_ptr<ManipEnv> make_scene(int k) { return scene_family().tasks()[size_t(k - 1)].make(); }

std::vector<float> to_float(const double a[5]) { return {float(a[0]), float(a[1]), float(a[2]), float(a[3]), float(a[4])}; }

// Runs `skill` until it is done or `cap` steps have passed; the steps taken.
template <class Skill>
int run_skill(SceneEnv& env, Skill& skill, int cap) {
  int t = 0;
  for (double a[5]; t < cap && !skill.done(); ++t) {
    skill.act(a);
    REQUIRE(env.control_step(a));
  }
  return t;
}

}  // namespace

TEST_CASE("scene: a locked drawer or window holds against a hard pull and moves once unlocked", "[manip][scene]") {
  for (int slide = 0; slide < 2; ++slide) {
    INFO("slide " << slide);
    auto owned = make_scene(4);  // both locked, both closed
    auto& env = dynamic_cast<SceneEnv&>(*owned);
    std::vector<float> obs(40);
    env.reset(7, obs.data());
    REQUIRE(env.locked(slide));
    const double q0 = env.slide(slide), open = slide == 0 ? kDrawerOpen : kWindowOpen;
    // Hook the handle with the closed fingers, then pull toward "open" at full action for 2 s.
    DragSkill drag(env);
    drag.start(slide, open);
    double a[5];
    for (int t = 0; t < 100 && drag.phase() != DragSkill::Phase::Drag; ++t) {
      drag.act(a);
      REQUIRE(env.control_step(a));
    }
    REQUIRE(drag.phase() == DragSkill::Phase::Drag);
    double h[3];
    for (int k = 0; k < 40; ++k) {
      double pull[5] = {0, 0, 0, 0, 1};
      pull[slide == 0 ? 1 : 0] = 1;  // the drawer opens toward +y, the window toward +x
      REQUIRE(env.control_step(pull));
      // Held to < 5 mm by the lock against the UR5e's full pull (servo kp 4500: several hundred N
      // at the hand; the gantry's 100 N were held to < 2 mm).
      CHECK(std::abs(env.slide(slide) - q0) < 0.005);
    }
    // The hand did pull: it pressed against the handle, ahead of the hook point.
    if (slide == 0) drawer_handle(env.slide(0), h);
    else window_handle(env.slide(1), h);
    const RobotState s = env.robot_state();
    CHECK(s.pos[slide == 0 ? 1 : 0] - h[slide == 0 ? 1 : 0] > 0.005);
    // Unlock with the button, then the same drag opens it.
    PressSkill press(env);
    press.start(slide);
    CHECK(run_skill(env, press, 100) < 100);
    CHECK_FALSE(env.locked(slide));
    drag.start(slide, open);
    CHECK(run_skill(env, drag, 150) < 150);
    CHECK(env.slide(slide) == Approx(open).margin(0.01));
  }
}

TEST_CASE("scene: a press toggles exactly its own lock, once", "[manip][scene]") {
  auto owned = make_scene(1);  // both free
  auto& env = dynamic_cast<SceneEnv&>(*owned);
  std::vector<float> obs(40);
  env.reset(2, obs.data());
  REQUIRE(env.buttons() == std::array<uint8_t, 2>{1, 1});
  PressSkill press(env);
  press.start(1);
  CHECK(run_skill(env, press, 100) < 100);
  CHECK(env.presses() == 1);
  CHECK(env.buttons() == std::array<uint8_t, 2>{1, 0});
  env.observe(obs.data());
  CHECK(obs[kRobotObs + 9 + 4 * 1 + 0] == 1.f);  // button 1 shows "locked"
  CHECK(obs[kRobotObs + 9 + 4 * 0 + 1] == 1.f);  // button 0 still "free"
  press.start(1);
  run_skill(env, press, 100);
  CHECK(env.presses() == 2);
  CHECK(env.buttons() == std::array<uint8_t, 2>{1, 1});
  press.start(0);
  run_skill(env, press, 100);
  CHECK(env.buttons() == std::array<uint8_t, 2>{0, 1});
}

TEST_CASE("scene: observation layout and task starts", "[manip][scene]") {
  // 19 robot + cube 9 + 2 buttons × 4 + drawer q·18, q̇ + window q·15, q̇.
  const double start_reward[5] = {-2, -2, -4, -2, -2};
  for (int k = 1; k <= 5; ++k) {
    INFO("task " << k);
    auto env = make_scene(k);
    REQUIRE(env->observation_space().dim == 40);
    REQUIRE(env->action_space().dim == 5);
    CHECK(env->max_episode_steps() == 750);
    std::vector<float> obs(40);
    env->reset(k, obs.data());
    const auto& task = dynamic_cast<SceneEnv&>(*env).task();
    for (int b = 0; b < 2; ++b) CHECK(obs[size_t(kRobotObs + 9 + 4 * b + 1)] == float(task.start.buttons[size_t(b)]));
    CHECK(obs[kRobotObs + 17] / 18 == Approx(task.start.drawer).margin(0.0101));
    CHECK(obs[kRobotObs + 19] / 15 == Approx(task.start.window).margin(0.0101));
    double cube[3];
    read_obs_position(obs.data() + kRobotObs, cube);
    CHECK(std::hypot(cube[0] - task.start.cube[0], cube[1] - task.start.cube[1]) < 0.0142);
    CHECK(env->reward_from_obs(obs.data()) == start_reward[k - 1]);
  }
}

TEST_CASE("scene: state round trip continues bit for bit (buttons and lock anchors included)", "[manip][scene]") {
  auto a = make_scene(2), b = make_scene(2);
  auto& sa = dynamic_cast<SceneEnv&>(*a);
  std::vector<float> oa(40), ob(40), act(5);
  a->reset(11, oa.data());
  b->reset(12, ob.data());
  // Mid-episode: the expert has unlocked the drawer and is closing it; the window stays locked.
  auto expert = scene_family().expert(sa);
  expert->solve_task();
  for (int t = 0; t < 45; ++t) {
    double x[5];
    expert->act(x);
    a->step(to_float(x).data(), oa.data());
  }
  REQUIRE(sa.presses() >= 1);
  b->set_state(a->get_state());
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1, 1);
  for (int k = 0; k < 20; ++k) {
    for (auto& v : act) v = u(rng);
    const auto ra = a->step(act.data(), oa.data());
    const auto rb = b->step(act.data(), ob.data());
    REQUIRE(oa == ob);
    REQUIRE(ra.reward == rb.reward);
  }
  CHECK(a->get_state() == b->get_state());
  auto bad = a->get_state();
  bad.pop_back();
  CHECK_THROWS_WITH(b->set_state(bad), Catch::Contains("scene-task2"));
  bad = a->get_state();
  bad[bad.size() - 5] = 0.5;  // a button state must be 0 or 1
  CHECK_THROWS(b->set_state(bad));
}

TEST_CASE("scene: rewards count subtasks with 'pre' timing", "[manip][scene]") {
  auto owned = make_scene(1);
  auto& env = dynamic_cast<SceneEnv&>(*owned);
  std::vector<float> obs(40), prev;
  env.reset(4, obs.data());
  CHECK(env.reward_from_obs(obs.data()) == -2.0);  // drawer and window still closed
  auto expert = scene_family().expert(env);
  expert->solve_task();
  bool done = false;
  double best = -5;
  for (int t = 0; t < 750 && !done; ++t) {
    double a[5];
    expert->act(a);
    prev = obs;
    const auto r = env.step(to_float(a).data(), obs.data());
    // The reward is the one of the observation the action was taken in.
    REQUIRE(r.reward == env.reward_from_obs(prev.data()));
    REQUIRE(r.success == env.success_from_obs(prev.data()));
    best = std::max(best, r.reward);
    done = r.terminated;
    if (done) CHECK(r.reward == 0.0);
  }
  CHECK(done);
  CHECK(best == 0.0);
}

TEST_CASE("scene: play subtasks from random starts stay on the table and stable", "[manip][scene]") {
  auto owned = make_scene(1);
  auto& env = dynamic_cast<SceneEnv&>(*owned);
  auto expert = scene_family().expert(env);
  REQUIRE(expert);
  CHECK(expert->default_random_prob() == 0.1);
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(-1, 1), p(0, 1);
  std::vector<float> obs(40);
  int subtasks = 0;
  for (int ep = 0; ep < 2; ++ep) {
    env.reset_dynamics(rng);
    expert->random_start(rng);
    expert->new_subtask(rng);
    int steps = 0;
    for (int t = 0; t < 300; ++t) {
      double a[5];
      if (!expert->act(a) || ++steps > expert->subtask_cap()) {
        expert->new_subtask(rng), expert->act(a), steps = 0, ++subtasks;
      }
      if (p(rng) < 0.1)
        for (double& v : a) v = u(rng);
      const auto r = env.step(to_float(a).data(), obs.data());
      REQUIRE_FALSE(r.unstable);
      REQUIRE_FALSE(env.last_step_out_of_bounds());
    }
  }
  CHECK(subtasks >= 4);
}

TEST_CASE("scene: the scripted expert solves every scene task (>= 95 of 100 episodes, no noise)", "[manip][scene][slow]") {
  for (int k = 1; k <= 5; ++k) {
    auto owned = make_scene(k);
    INFO(owned->name());
    auto& env = dynamic_cast<SceneEnv&>(*owned);
    auto expert = scene_family().expert(env);
    int solved = 0;
    std::vector<float> obs(40);
    for (uint64_t seed = 0; seed < 100; ++seed) {
      env.reset(1000 + seed, obs.data());
      expert->solve_task();
      for (int t = 0; t < env.max_episode_steps(); ++t) {
        double a[5];
        expert->act(a);
        const auto r = env.step(to_float(a).data(), obs.data());
        if (r.terminated || r.truncated) {
          solved += r.success;
          break;
        }
      }
    }
    CHECK(solved >= 95);
  }
}
