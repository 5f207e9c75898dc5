// The task layer: registry smoke test, reset/step contracts, determinism, walls, the expert.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <random>
#include <vector>

#include "envs/mujoco_model.h"
#include "envs/pointmaze/pointmaze_env.h"
#include "envs/registry.h"

using namespace otql;

TEST_CASE("every registered task resets and steps (smoke test over the registry)", "[envs]") {
  const auto tasks = registered_tasks();
  REQUIRE(tasks.size() >= 10);
  std::mt19937 rng(0);
  std::uniform_real_distribution<float> u(-1.f, 1.f);
  for (const auto& t : tasks) {
    INFO(t.name);
    auto env = make_task(t.name);
    REQUIRE(env->name() == t.name);
    const int od = env->observation_space().dim, ad = env->action_space().dim;
    REQUIRE(od >= 2);
    REQUIRE(ad >= 2);
    std::vector<float> obs(static_cast<size_t>(od)), act(static_cast<size_t>(ad));
    env->reset(1, obs.data());
    for (int k = 0; k < 30; ++k) {
      for (auto& a : act) a = u(rng);
      const auto r = env->step(act.data(), obs.data());
      for (float o : obs) REQUIRE(std::isfinite(o));
      // Rewards are −(unsolved subtasks): whole numbers ≤ 0 (binary tasks: −1 or 0); the walking
      // experts' training tasks (*-xy) have dense rewards instead.
      CHECK(std::isfinite(r.reward));
      if (t.name.size() < 3 || t.name.compare(t.name.size() - 3, 3, "-xy") != 0) {
        CHECK(r.reward <= 0.0);
        CHECK(r.reward == std::round(r.reward));
      }
      CHECK_FALSE(r.unstable);
      if (r.terminated || r.truncated) break;
    }
  }
}

TEST_CASE("unknown task names fail with the list of known names", "[envs]") {
  CHECK_THROWS_WITH(make_task("pointmaze-tiny-task9"), Catch::Contains("known: pointmaze-medium-task1"));
}

TEST_CASE("same seed, same trajectory", "[envs]") {
  auto a = make_task("pointmaze-medium-task1"), b = make_task("pointmaze-medium-task1");
  float oa[2], ob[2];
  a->reset(42, oa);
  b->reset(42, ob);
  CHECK(oa[0] == ob[0]);
  CHECK(oa[1] == ob[1]);
  for (int k = 0; k < 40; ++k) {
    const float act[2] = {std::sin(0.3f * k), std::cos(0.7f * k)};
    a->step(act, oa);
    b->step(act, ob);
    REQUIRE(oa[0] == ob[0]);
    REQUIRE(oa[1] == ob[1]);
  }
  float oc[2];
  b->reset(43, oc);
  a->reset(42, oa);
  CHECK((oc[0] != oa[0] || oc[1] != oa[1]));
}

TEST_CASE("walls stop the point", "[envs]") {
  // medium task 1 starts in cell (1,1); cell (0,1) above... row 0 is all wall, so pushing in
  // −y for many steps must leave the point inside row 1.
  auto env = make_task("pointmaze-medium-task1");
  auto& pm = dynamic_cast<pointmaze::PointMazeEnv&>(*env);
  float obs[2];
  env->reset(3, obs);
  const float push[2] = {0.f, -1.f};
  for (int k = 0; k < 60; ++k) env->step(push, obs);
  const auto cell = pm.maze().cell_at(obs[0], obs[1]);
  CHECK(cell.i == 1);
  CHECK(cell.j == 1);
  // The wall's face is at y = 4·1 − 4 − 2 = −2; the point (radius 0.7) rests near y = −1.3.
  CHECK(obs[1] > -2.0f);
  CHECK(obs[1] < -1.2f);
}

TEST_CASE("the BFS expert solves every task without noise", "[envs]") {
  for (const auto& t : registered_tasks()) {
    if (t.name.rfind("pointmaze-", 0) != 0) continue;  // the manipulation experts: tests/envs/manip/
    INFO(t.name);
    auto env = make_task(t.name);
    auto& pm = dynamic_cast<pointmaze::PointMazeEnv&>(*env);
    pointmaze::MazeExpert expert(std::shared_ptr<const pointmaze::Maze>(&pm.maze(), [](const pointmaze::Maze*) {}));
    expert.set_goal(pm.goal_cell());
    float obs[2], act[2];
    env->reset(7, obs);
    bool success = false;
    for (int k = 0; k < env->max_episode_steps() && !success; ++k) {
      expert.act(obs[0], obs[1], act);
      const auto r = env->step(act, obs);
      success = r.success;
      CHECK((r.terminated == r.success));
    }
    CHECK(success);
  }
}

TEST_CASE("action chunks return the discounted reward and stop at the episode end", "[envs]") {
  auto env = make_task("pointmaze-medium-task3");  // (5,3) -> (4,2): short
  float obs[2];
  env->reset(0, obs);
  const float zero[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  const auto r = run_chunk(*env, zero, 4, 0.5, obs);
  CHECK(r.steps == 4);
  CHECK(r.discounted_reward == Approx(-(1 + 0.5 + 0.25 + 0.125)));
}

TEST_CASE("a broken MJCF reports MuJoCo's error and the model name", "[envs]") {
  CHECK_THROWS_WITH(load_model_from_xml("<mujoco><worldbody><geom type='nonsense'/></worldbody></mujoco>", "broken"),
                    Catch::Contains("broken: MuJoCo:"));
  CHECK_THROWS_WITH(pointmaze::Maze("bad", {"111", "10"}), Catch::Contains("bad: maze row 1"));
}

TEST_CASE("skipping mj_step away from walls gives the same trajectory to the bit", "[envs]") {
  // Drifting random walks in both mazes: many steps in free space (skipped) and many against
  // walls (simulated); every state variable must match the always-simulate run.
  for (const char* name : {"medium", "large"}) {
    const auto& specs = pointmaze::reference_mazes();
    const auto spec = *std::find_if(specs.begin(), specs.end(), [&](const auto& s) { return s.name == name; });
    auto maze = std::make_shared<const pointmaze::Maze>(spec.name, spec.rows);
    pointmaze::PointMazeOptions opt;
    auto model = load_model_from_xml(maze->mjcf(opt.point_radius), std::string("skip-test-") + name);
    pointmaze::PointMazeOptions off = opt;
    off.skip_contact_free = false;
    const auto& task = spec.tasks.front();
    pointmaze::PointMazeEnv fast("fast", maze, model, task.first, task.second, opt);
    pointmaze::PointMazeEnv full("full", maze, model, task.first, task.second, off);
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-1.f, 1.f);
    int64_t mismatches = 0;
    const int64_t steps = 20000;
    float dir[2] = {0, 0};
    for (int64_t k = 0; k < steps; ++k) {
      if (k % 1000 == 0) fast.reset_to(0, 0), full.reset_to(0, 0);  // (0, 0) is cell (1, 1)'s centre
      if (k % 25 == 0) dir[0] = u(rng), dir[1] = u(rng);  // drift: runs into walls and slides
      const float a[2] = {std::clamp(dir[0] + 0.5f * u(rng), -1.f, 1.f), std::clamp(dir[1] + 0.5f * u(rng), -1.f, 1.f)};
      REQUIRE(fast.physics_step(a) == full.physics_step(a));
      const mjData *f = fast.data(), *g = full.data();
      for (int i = 0; i < 2; ++i)
        mismatches += f->qpos[i] != g->qpos[i] || f->qvel[i] != g->qvel[i] ||
                      f->qacc_warmstart[i] != g->qacc_warmstart[i];
      mismatches += f->time != g->time;
    }
    INFO(name << ": " << fast.skipped_steps() << " of " << steps << " steps skipped");
    CHECK(mismatches == 0);
    CHECK(full.skipped_steps() == 0);
    CHECK(fast.skipped_steps() > steps / 10);      // the shortcut is exercised...
    CHECK(fast.skipped_steps() < steps * 9 / 10);  // ...and so are the walls
  }
}

TEST_CASE("the point-maze model is OGBench's: RK4, radius 0.7, density 100, an inert floor", "[envs]") {
  const auto& spec = pointmaze::reference_mazes().front();
  pointmaze::Maze maze(spec.name, spec.rows);
  auto model = load_model_from_xml(maze.mjcf(0.7), "fidelity");
  CHECK(model->opt.integrator == mjINT_RK4);
  CHECK(model->opt.timestep == 0.02);
  const int point = mj_name2id(model.get(), mjOBJ_GEOM, "point");
  REQUIRE(point >= 0);
  CHECK(model->geom_size[3 * point] == 0.7);
  CHECK(model->geom_friction[3 * point] == 1.0);
  CHECK(model->geom_friction[3 * point + 1] == 0.5);
  CHECK(model->body_mass[model->geom_bodyid[point]] == Approx(100 * 4.0 / 3.0 * M_PI * 0.343).epsilon(1e-9));  // ≈ 143.7
  CHECK(mj_name2id(model.get(), mjOBJ_GEOM, "floor") >= 0);
  // At rest in free space the floor contact exists at distance 0 and is excluded: no
  // constraint row, so nothing acts in the plane (what the contact-free shortcut relies on).
  auto data = make_data(model.get());
  data->qpos[0] = 0, data->qpos[1] = 0;  // cell (1, 1)'s centre, clear of walls
  mj_forward(model.get(), data.get());
  CHECK(data->ncon == 1);
  CHECK(data->nefc == 0);
  CHECK(data->qacc[0] == 0.0);
  CHECK(data->qacc[1] == 0.0);
}

TEST_CASE("single-task success is judged on the state before the step ('pre' timing), goal without noise", "[envs]") {
  auto env = make_task("pointmaze-medium-task1");  // goal cell (6, 6): centre (20, 20)
  auto& pm = dynamic_cast<pointmaze::PointMazeEnv&>(*env);
  float obs[2];
  for (uint64_t seed = 0; seed < 5; ++seed) {  // no goal noise: every episode's goal is the centre
    env->reset(seed, obs);
    double gx, gy;
    pm.goal_position(gx, gy);
    CHECK(gx == 20.0);
    CHECK(gy == 20.0);
  }
  // Enter the goal region: the step INTO it is not yet a success, the next one (taken in it) is.
  pm.reset_to(18.9, 20.0);  // 1.1 from the goal; a step moves 0.2·action
  const float right[2] = {1.f, 0.f};
  auto r = env->step(right, obs);  // moves to x = 19.1, inside the radius
  CHECK(std::hypot(obs[0] - 20.0, obs[1] - 20.0) <= 1.0);
  CHECK_FALSE(r.success);
  CHECK(r.reward == -1.0);
  CHECK_FALSE(r.terminated);
  r = env->step(right, obs);
  CHECK(r.success);
  CHECK(r.reward == 0.0);
  CHECK(r.terminated);
  // Leaving it: a step taken inside counts even when it ends outside.
  pm.reset_to(20.9, 20.0);
  r = env->step(right, obs);  // ends at x = 21.1, outside
  CHECK(std::hypot(obs[0] - 20.0, obs[1] - 20.0) > 1.0);
  CHECK(r.success);
  // Online and offline agree: the relabelling's test on the stored state gives the same.
  const float before[2] = {20.9f, 20.f};
  CHECK(env->success_from_obs(before));
}

TEST_CASE("vertex cells are the free cells that are not straight corridor pieces (OGBench counts)", "[envs]") {
  const std::pair<const char*, std::pair<size_t, size_t>> counts[] = {
      {"medium", {26, 21}}, {"large", {46, 22}}, {"giant", {86, 46}}};
  for (const auto& [name, n] : counts) {
    const auto& specs = pointmaze::reference_mazes();
    const auto spec = *std::find_if(specs.begin(), specs.end(), [&](const auto& s) { return s.name == name; });
    pointmaze::Maze maze(spec.name, spec.rows);
    INFO(name);
    CHECK(maze.free_cells().size() == n.first);
    CHECK(maze.vertex_cells().size() == n.second);
  }
  // A horizontal corridor piece is not a vertex, its dead ends are.
  pointmaze::Maze corridor("c", {"11111", "10001", "11111"});
  const auto v = corridor.vertex_cells();
  REQUIRE(v.size() == 2);
  CHECK((v[0] == pointmaze::Cell{1, 1}));
  CHECK((v[1] == pointmaze::Cell{1, 3}));
}

TEST_CASE("the oracle breaks BFS ties up, left, down, right, as OGBench", "[envs]") {
  // From (1, 1) to (2, 2) in an open 2x2 room both (2, 1) (down) and (1, 2) (right) are one
  // step closer; OGBench scans up, left, down, right, so it heads down (+y).
  auto maze = std::make_shared<const pointmaze::Maze>("room", std::vector<std::string>{"1111", "1001", "1001", "1111"});
  pointmaze::MazeExpert expert(maze);
  expert.set_goal({2, 2});
  float a[2];
  expert.act(0.0, 0.0, a);  // the centre of (1, 1)
  CHECK(a[0] == Approx(0.0).margin(1e-6));
  CHECK(a[1] == Approx(1.0).margin(1e-6));
}

TEST_CASE("MuJoCo's errors and warnings go through otql's handlers: no stdin, no MUJOCO_LOG.TXT", "[envs][mujoco]") {
  namespace fs = std::filesystem;
  otql::install_mujoco_handlers();
  const auto dir = fs::temp_directory_path() / "otql_mujoco_handlers";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto cwd = fs::current_path();
  fs::current_path(dir);
  // An error from inside MuJoCo (what an impossible allocation raises) is an exception here.
  CHECK_THROWS_WITH(mju_error("otql test error"), Catch::Contains("MuJoCo error: otql test error"));
  mju_warning("otql test warning");  // logged, not written to a file
  const bool wrote_log = fs::exists(dir / "MUJOCO_LOG.TXT");
  fs::current_path(cwd);
  CHECK(!wrote_log);
  fs::remove_all(dir);
}
