// The ant (envs/locomotion/ant.h): the compiled model against OGBench's facts (sizes, masses,
// actuator order), the ant-xy task's observation, reward, direction redraws and termination,
// determinism per seed and a set_state round trip mid-episode.
#include <catch2/catch.hpp>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstring>
#include <algorithm>
#include <random>

#include "envs/locomotion/ant.h"
#include "envs/locomotion/locomaze.h"
#include "envs/locomotion/collect.h"
#include "envs/locomotion/humanoid.h"
#include "envs/locomotion/walker_xy.h"
#include "envs/pointmaze/maze.h"
#include "envs/registry.h"

using namespace otql;
using namespace otql::locomotion;

TEST_CASE("ant: the model compiles to OGBench's sizes, masses and actuator order", "[envs][ant]") {
  const auto& m = ant_model();
  CHECK(m->nq == 15);
  CHECK(m->nv == 14);
  CHECK(m->nu == 8);
  CHECK(m->opt.timestep == 0.02);
  CHECK(m->opt.integrator == mjINT_RK4);
  double total = 0;
  for (int b = 1; b < m->nbody; ++b) total += m->body_mass[b];
  CHECK(total == Approx(0.9109).margin(5e-4));  // locomotion-reference.md §2
  CHECK(m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, "torso")] == Approx(0.3272).margin(1e-4));
  CHECK(m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, "ankle_body_1")] == Approx(0.06759).margin(1e-4));
  CHECK(m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, "leg_1")] == Approx(0.03916).margin(1e-4));
  CHECK(m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, "hip_body_1")] == Approx(0.03916).margin(1e-4));
  // Motors: hip_4, ankle_4, hip_1, ankle_1, hip_2, ankle_2, hip_3, ankle_3, gear 30.
  const char* order[8] = {"hip_4", "ankle_4", "hip_1", "ankle_1", "hip_2", "ankle_2", "hip_3", "ankle_3"};
  for (int a = 0; a < 8; ++a) {
    CHECK(m->actuator_trnid[2 * a] == mj_name2id(m.get(), mjOBJ_JOINT, order[a]));
    CHECK(m->actuator_gear[6 * a] == 30.0);
  }
  // qpos order hip_1, ankle_1, … after the free joint; ankle 1's range 30…70°.
  CHECK(m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "hip_1")] == 7);
  CHECK(m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "ankle_4")] == 14);
  const int a1 = mj_name2id(m.get(), mjOBJ_JOINT, "ankle_1");
  CHECK(m->jnt_range[2 * a1] == Approx(30 * M_PI / 180));
  CHECK(m->jnt_range[2 * a1 + 1] == Approx(70 * M_PI / 180));
}

TEST_CASE("ant-xy: observation, reward along the direction, redraws, determinism, set_state", "[envs][ant]") {
  auto env = make_task("ant-xy");
  REQUIRE(env->observation_space().dim == 29);
  REQUIRE(env->action_space().dim == 8);
  auto& ant = dynamic_cast<locomotion::WalkerXYEnv&>(*env);
  std::vector<float> obs(29), obs2(29);
  env->reset(7, obs.data());
  const auto* d = static_cast<const mjData*>(env->mj_data());
  CHECK(obs[0] == float(d->qpos[2]));  // qpos[2:] first
  CHECK(std::hypot(obs[27], obs[28]) == Approx(1.0).epsilon(1e-6));
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1, 1);
  std::vector<std::vector<float>> actions(300, std::vector<float>(8));
  for (auto& a : actions)
    for (auto& x : a) x = u(rng);
  double z0[2] = {ant.direction()[0], ant.direction()[1]};
  std::vector<double> rewards;
  std::vector<double> mid_state;
  int steps = 0;
  for (int t = 0; t < 300; ++t) {
    const double x = d->qpos[0], y = d->qpos[1], zx = ant.direction()[0], zy = ant.direction()[1];
    const auto r = env->step(actions[size_t(t)].data(), obs.data());
    CHECK(!r.unstable);
    CHECK(r.reward == Approx((d->qpos[0] - x) * zx + (d->qpos[1] - y) * zy).margin(1e-12));
    rewards.push_back(r.reward);
    ++steps;
    if (t == 98) CHECK(ant.direction()[0] == z0[0]);
    if (t == 99) CHECK(ant.direction()[0] != z0[0]);  // redrawn after step 100
    if (t == 149) mid_state = env->get_state();
    if (r.terminated || r.truncated) break;
  }
  // The same seed and actions give the same episode; set_state mid-episode continues it exactly.
  auto again = make_task("ant-xy");
  again->reset(7, obs2.data());
  for (int t = 0; t < steps; ++t) CHECK(again->step(actions[size_t(t)].data(), obs2.data()).reward == rewards[size_t(t)]);
  CHECK(obs2 == obs);
  if (!mid_state.empty()) {
    auto resumed = make_task("ant-xy");
    resumed->reset(123, obs2.data());
    resumed->set_state(mid_state);
    for (int t = 150; t < steps; ++t) CHECK(resumed->step(actions[size_t(t)].data(), obs2.data()).reward == rewards[size_t(t)]);
    CHECK(obs2 == obs);
  }
  CHECK_THROWS_WITH(env->set_state({1, 2}), Catch::Contains("ant-xy: set_state"));
}

TEST_CASE("ant-xy: standing still stays healthy; falling over terminates", "[envs][ant]") {
  auto env = make_task("ant-xy");
  std::vector<float> obs(29), zero(8, 0.f);
  env->reset(3, obs.data());
  for (int t = 0; t < 100; ++t) {
    const auto r = env->step(zero.data(), obs.data());
    REQUIRE(!r.terminated);
  }
  const auto* d = static_cast<const mjData*>(env->mj_data());
  CHECK(d->qpos[2] > 0.2);
  CHECK(d->qpos[2] < 1.0);
  // Lifted above 1.0: unhealthy, terminated at the next step.
  auto s = env->get_state();
  s[2] = 1.5;
  env->set_state(s);
  CHECK(env->step(zero.data(), obs.data()).terminated);
}

TEST_CASE("antmaze: the maze around the ant, starts, pre-timing success, walls, set_state", "[envs][ant]") {
  for (const std::string task : {"antmaze-medium-task1", "antmaze-large-task1", "antmaze-giant-task5"}) {
    INFO(task);
    auto env = make_task(task);
    REQUIRE(env->observation_space().dim == 29);
    REQUIRE(env->action_space().dim == 8);
    CHECK(env->max_episode_steps() == 1000);
    auto& am = dynamic_cast<locomotion::LocoMazeEnv&>(*env);
    const auto* m = static_cast<const mjModel*>(env->mj_model());
    int walls = 0;
    for (const auto& row : am.maze().rows()) walls += int(std::count(row.begin(), row.end(), '1'));
    CHECK(m->ngeom == 1 + walls + 13);  // floor, the wall boxes, the ant's 13 geoms
    std::vector<float> obs(29), zero(8, 0.f);
    env->reset(5, obs.data());
    double gx, gy;
    pointmaze::Maze::center(am.goal_cell(), gx, gy);
    CHECK(!env->success_from_obs(obs.data()));
    auto r = env->step(zero.data(), obs.data());
    CHECK(r.reward == -1.0);
    CHECK(!r.terminated);
    // At the goal: the next step succeeds (judged before it) and ends the episode.
    auto s = env->get_state();
    s[0] = gx + 0.3, s[1] = gy - 0.3;
    env->set_state(s);
    r = env->step(zero.data(), obs.data());
    CHECK(r.success);
    CHECK(r.reward == 0.0);
    CHECK(r.terminated);
    float at_goal[29] = {float(gx), float(gy)};
    CHECK(env->success_from_obs(at_goal));
    at_goal[0] += 0.6f;
    CHECK(!env->success_from_obs(at_goal));
  }
  // A wall stops the ant: dropped into a wall cell's neighbour and shoved at it, it stays out.
  auto env = make_task("antmaze-medium-task1");
  std::vector<float> obs(29);
  env->reset(1, obs.data());
  auto s = env->get_state();
  // Cell (1, 1) is free and (0, 1) is a wall in every reference maze (the border): its face at y = 4·1 − 4 − 2 = −2.
  s[0] = 0.0, s[1] = -1.2, s[15] = 0, s[16] = -5.0;  // x, y; vx, vy toward the wall
  env->set_state(s);
  std::vector<float> zero(8, 0.f);
  double min_y = 1e9;
  for (int t = 0; t < 20; ++t) {
    env->step(zero.data(), obs.data());
    min_y = std::min(min_y, double(obs[1]));
  }
  CHECK(min_y > -2.0 + 0.25 - 0.05);  // the torso sphere (r 0.25) never enters the wall
}

TEST_CASE("ant navigate collection: layout, the policy's input, continuity, determinism", "[envs][ant]") {
  locomotion::AntNavigateOptions o;
  o.episodes = 2, o.episode_steps = 60, o.seed = 4;
  int calls = 0;
  bool input_ok = true;
  std::vector<float> last_in;
  const auto policy = [&](const float* in, float* out) {
    ++calls;
    input_ok &= std::abs(std::hypot(double(in[27]), double(in[28])) - 1.0) < 1e-5;  // a unit direction
    last_in.assign(in, in + 29);
    for (int k = 0; k < 8; ++k) out[k] = 0.3f * float((k % 2) ? 1 : -1);
  };
  const auto d = locomotion::collect_ant_navigate("antmaze-medium-task1", o, policy);
  CHECK(calls == 120);
  CHECK(input_ok);
  REQUIRE(d.n == 120);
  CHECK(d.obs_dim == 29);
  CHECK(d.act_dim == 8);
  CHECK(d.nq == 15);
  CHECK(d.nv == 14);
  CHECK(d.rewards.empty());
  CHECK(d.timeouts[59] == 1);
  CHECK(d.episode_ends[119] == 1);
  CHECK(std::count(d.timeouts.begin(), d.timeouts.end(), 1) == 2);
  // The last input is the last stored observation's obs[2:].
  for (int k = 0; k < 27; ++k) CHECK(last_in[size_t(k)] == d.observations[size_t(119 * 29 + 2 + k)]);
  for (int64_t t = 0; t + 1 < d.n; ++t) {
    if (d.episode_ends[size_t(t)]) continue;
    for (int k = 0; k < 29; ++k) REQUIRE(d.next_observations[size_t(t * 29 + k)] == d.observations[size_t((t + 1) * 29 + k)]);
  }
  for (float a : d.actions) CHECK(std::abs(a) <= 1.0f);
  // Observation = qpos ⊕ qvel.
  for (int k = 0; k < 15; ++k) CHECK(d.observations[size_t(k)] == d.qpos[size_t(k)]);
  const auto again = locomotion::collect_ant_navigate("antmaze-medium-task1", o, policy);
  CHECK(again.observations == d.observations);
  CHECK(again.actions == d.actions);
  CHECK_THROWS_WITH(locomotion::collect_ant_navigate("pointmaze-medium-task1", o, policy), Catch::Contains("needs an antmaze task"));
}

TEST_CASE("humanoid: the model compiles to OGBench's sizes, masses, body ids and motors", "[envs][humanoid]") {
  const auto& m = locomotion::humanoid_model();
  CHECK(m->nq == 28);
  CHECK(m->nv == 27);
  CHECK(m->nu == 21);
  CHECK(m->opt.timestep == 0.005);
  CHECK(m->opt.integrator == mjINT_EULER);
  double total = 0;
  for (int b = 1; b < m->nbody; ++b) total += m->body_mass[b];
  CHECK(total == Approx(40.84).margin(0.01));  // locomotion-reference.md §3
  const auto mass = [&](const char* b) { return m->body_mass[mj_name2id(m.get(), mjOBJ_BODY, b)]; };
  CHECK(mass("torso") == Approx(5.854).margin(1e-3));
  CHECK(mass("head") == Approx(3.054).margin(1e-3));
  CHECK(mass("lower_waist") == Approx(2.262).margin(1e-3));
  CHECK(mass("pelvis") == Approx(6.616).margin(1e-3));
  CHECK(mass("right_thigh") == Approx(4.752).margin(1e-3));
  CHECK(mass("right_shin") == Approx(2.756).margin(1e-3));
  CHECK(mass("left_foot") == Approx(1.131).margin(1e-3));
  CHECK(mass("right_upper_arm") == Approx(1.661).margin(1e-3));
  CHECK(mass("left_lower_arm") == Approx(0.961).margin(1e-3));
  CHECK(mass("right_hand") == Approx(0.268).margin(1e-3));
  // Body ids the observation reads: torso 1, head 2, right_foot 7, left_foot 10, right_hand 13, left_hand 16.
  CHECK(mj_name2id(m.get(), mjOBJ_BODY, "torso") == 1);
  CHECK(mj_name2id(m.get(), mjOBJ_BODY, "head") == 2);
  CHECK(mj_name2id(m.get(), mjOBJ_BODY, "right_foot") == 7);
  CHECK(mj_name2id(m.get(), mjOBJ_BODY, "left_foot") == 10);
  CHECK(mj_name2id(m.get(), mjOBJ_BODY, "right_hand") == 13);
  CHECK(mj_name2id(m.get(), mjOBJ_BODY, "left_hand") == 16);
  // qpos[7:28]: abdomen_z, _y, _x; right hip_x, hip_z, hip_y, knee, ankle_y, ankle_x; left the same; arms.
  CHECK(m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "abdomen_z")] == 7);
  CHECK(m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "right_ankle_x")] == 15);
  CHECK(m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "left_hip_x")] == 16);
  CHECK(m->jnt_qposadr[mj_name2id(m.get(), mjOBJ_JOINT, "left_elbow")] == 27);
  // Motors: abdomen_y first, gears as OGBench's; the big classes' damping and stiffness.
  CHECK(m->actuator_trnid[0] == mj_name2id(m.get(), mjOBJ_JOINT, "abdomen_y"));
  CHECK(m->actuator_gear[6 * 5] == 120.0);   // right_hip_y
  CHECK(m->actuator_gear[6 * 20] == 40.0);   // left_elbow
  const int hy = mj_name2id(m.get(), mjOBJ_JOINT, "right_hip_y"), kn = mj_name2id(m.get(), mjOBJ_JOINT, "right_knee");
  CHECK(m->jnt_stiffness[hy] == 20.0);
  CHECK(m->dof_damping[m->jnt_dofadr[hy]] == 5.0);
  CHECK(m->jnt_stiffness[kn] == 1.0);
  CHECK(m->dof_damping[m->jnt_dofadr[kn]] == 0.2);
  CHECK(m->nsensordata == 3);  // the torso's subtree linear velocity
  // A few seconds of zero action: the simulation stays finite (it falls, as a limp body does).
  auto d = make_data(m.get());
  mj_forward(m.get(), d.get());
  for (int t = 0; t < 400; ++t) mj_step(m.get(), d.get());
  CHECK(d->warning[mjWARN_BADQACC].number == 0);
  for (int k = 0; k < m->nq; ++k) CHECK(std::isfinite(d->qpos[k]));
}

TEST_CASE("humanoidmaze: observation layout, reset without contact, stepping, success", "[envs][humanoid]") {
  CHECK_THROWS(make_task("humanoidmaze-giant-task1"));  // OGBench has no humanoid giant maze here
  for (const std::string task : {"humanoidmaze-medium-task1", "humanoidmaze-large-task3"}) {
    INFO(task);
    auto env = make_task(task);
    REQUIRE(env->observation_space().dim == 69);
    REQUIRE(env->action_space().dim == 21);
    CHECK(env->max_episode_steps() == 2000);
    CHECK(env->control_hz() == 40.0);
    std::vector<float> obs(69), zero(21, 0.f);
    env->reset(2, obs.data());
    const auto* m = static_cast<const mjModel*>(env->mj_model());
    const auto* d = static_cast<const mjData*>(env->mj_data());
    CHECK(obs[0] == float(d->qpos[0]));
    CHECK(obs[2] == float(d->qpos[7]));
    CHECK(obs[22] == float(d->qpos[27]));
    CHECK(obs[23] == float(d->xpos[3 * 2 + 2]));
    CHECK(obs[42] == float(d->qvel[0]));
    CHECK(obs[68] == float(d->qvel[26]));
    // The torso's world-z row is a unit vector; the left hand sits within an arm's reach.
    CHECK(std::hypot(double(obs[36]), double(obs[37]), double(obs[38])) == Approx(1.0).epsilon(1e-5));
    CHECK(std::hypot(double(obs[24]), double(obs[25]), double(obs[26])) < 0.8);
    const double q = std::hypot(std::hypot(d->qpos[3], d->qpos[4]), std::hypot(d->qpos[5], d->qpos[6]));
    CHECK(q == Approx(1.0).epsilon(1e-9));
    for (int t = 0; t < 40; ++t) {
      const auto r = env->step(zero.data(), obs.data());
      REQUIRE(!r.unstable);
      CHECK(r.reward == -1.0);
    }
    CHECK(d->time == Approx(40 / 40.0).epsilon(1e-9));
    // The humanoid's control step ends in mj_step1 (humanoid_physics_step), so the observed
    // body positions are those of the current qpos: a fresh mj_forward gives the same head height.
    {
      mjData* fresh = mj_makeData(m);
      std::copy(d->qpos, d->qpos + m->nq, fresh->qpos);
      std::copy(d->qvel, d->qvel + m->nv, fresh->qvel);
      mj_forward(m, fresh);
      CHECK(obs[23] == Approx(fresh->xpos[3 * 2 + 2]).margin(1e-6));
      mj_deleteData(fresh);
    }
    CHECK(m->nu == 21);
    auto& lm = dynamic_cast<locomotion::LocoMazeEnv&>(*env);
    double gx, gy;
    pointmaze::Maze::center(lm.goal_cell(), gx, gy);
    auto s = env->get_state();
    s[0] = gx, s[1] = gy;
    env->set_state(s);
    CHECK(env->step(zero.data(), obs.data()).terminated);
  }
}

TEST_CASE("humanoid-xy: observation, the stand-times-progress reward, no termination, redraws", "[envs][humanoid]") {
  // OGBench's tolerance: 1 inside the bound, gaussian 0.1 at the margin, linear 0 at the margin.
  CHECK(locomotion::tolerance_gaussian(1.5, 1.4, 0.35, 0.1) == 1.0);
  CHECK(locomotion::tolerance_gaussian(1.05, 1.4, 0.35, 0.1) == Approx(0.1));
  CHECK(locomotion::tolerance_linear(0.9 - 0.95, 0.9, 1.9) == Approx(0.5));
  CHECK(locomotion::tolerance_linear(-1.5, 0.9, 1.9) == 0.0);
  auto env = make_task("humanoid-xy");
  REQUIRE(env->observation_space().dim == 69);
  REQUIRE(env->action_space().dim == 21);
  auto& xy = dynamic_cast<locomotion::WalkerXYEnv&>(*env);
  CHECK(xy.resample_interval() == 200);
  std::vector<float> obs(69), zero(21, 0.f);
  env->reset(4, obs.data());
  const auto* d = static_cast<const mjData*>(env->mj_data());
  for (int k = 0; k < 27; ++k) CHECK(d->qvel[k] == 0.0);  // the online reset: no velocity noise
  CHECK(obs[0] == float(d->qpos[7]));                      // no x, y: the hinges first
  CHECK(obs[67] == float(xy.direction()[0]));
  for (int t = 0; t < 250; ++t) {
    const double x = d->qpos[0], y = d->qpos[1], zx = xy.direction()[0], zy = xy.direction()[1];
    const auto r = env->step(zero.data(), obs.data());
    REQUIRE(!r.terminated);  // never terminates
    const double stand = locomotion::tolerance_gaussian(d->xpos[8], 1.4, 0.35, 0.1) *
                         locomotion::tolerance_linear(d->xmat[17], 0.9, 1.9);
    CHECK(r.reward == Approx(stand * (1 + 100 * ((d->qpos[0] - x) * zx + (d->qpos[1] - y) * zy))).margin(1e-12));
  }
}
