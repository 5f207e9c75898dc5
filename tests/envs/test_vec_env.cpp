// The vectorized env, env state save/restore, goal noise and custom maze grids (torch-free).
#include <catch2/catch.hpp>

#include "envs/mujoco_model.h"
#include "envs/pointmaze/pointmaze_env.h"
#include "envs/registry.h"
#include "envs/vec_env.h"

using namespace otql;

namespace {
// Chunks of a fixed zig-zag pattern: deterministic, different per env.
std::vector<float> pattern(int64_t E, int H, int step) {
  std::vector<float> a(size_t(E * H * 2));
  for (int64_t e = 0; e < E; ++e)
    for (int i = 0; i < H; ++i) {
      a[size_t((e * H + i) * 2)] = float(((e + i + step) % 3) - 1);
      a[size_t((e * H + i) * 2 + 1)] = float(((e * 7 + i + step) % 3) - 1);
    }
  return a;
}

std::vector<float> run(int threads) {
  const int64_t E = 7;
  const int H = 4;
  VecEnv vec("pointmaze-medium-task1", E, threads);
  std::vector<float> obs(size_t(E * 2));
  for (int64_t e = 0; e < E; ++e) vec.env(e).reset(uint64_t(e), obs.data() + e * 2);
  std::vector<char> active(size_t(E), 1);
  std::vector<ChunkResult> res;
  std::vector<Trace> traces;
  std::vector<float> all;
  for (int k = 0; k < 30; ++k) {
    active[3] = k % 2;  // an inactive env is left untouched
    const auto a = pattern(E, H, k);
    vec.run_chunks(a.data(), H, 0.9, active, obs.data(), res, &traces);
    all.insert(all.end(), obs.begin(), obs.end());
    for (int64_t e = 0; e < E; ++e) all.push_back(float(res[size_t(e)].discounted_reward));
  }
  all.push_back(float(traces[0].size()));
  return all;
}
}  // namespace

TEST_CASE("vectorized envs give the same trajectories on 1 and 2 threads", "[envs]") {
  const auto one = run(1), two = run(2);
  REQUIRE(one.size() == two.size());
  CHECK(one == two);
}

TEST_CASE("run_chunk traces record each executed step with clipped actions", "[envs]") {
  auto env = make_task("pointmaze-medium-task3");
  float obs[2];
  env->reset(0, obs);
  const float first[2] = {obs[0], obs[1]};
  const float acts[6] = {3.f, 0.f, -0.5f, 0.5f, 0.f, -2.f};
  Trace tr;
  const auto r = run_chunk(*env, acts, 3, 1.0, obs, &tr);
  REQUIRE(tr.size() == r.steps);
  CHECK(tr.obs[0] == first[0]);
  CHECK(tr.obs[1] == first[1]);
  CHECK(tr.act[0] == 1.f);   // clipped to the action space
  CHECK(tr.act[5] == -1.f);
  CHECK(tr.next_obs[size_t(2 * (r.steps - 1))] == obs[0]);
  CHECK(tr.obs[2] == tr.next_obs[0]);  // s_{t+1} of step 0 is the observation of step 1
}

TEST_CASE("an env restored from its state continues exactly", "[envs]") {
  auto a = make_task("pointmaze-large-task1"), b = make_task("pointmaze-large-task1");
  float oa[2], ob[2];
  a->reset(3, oa);
  const float act[2] = {1.f, 0.3f};
  for (int k = 0; k < 25; ++k) a->step(act, oa);  // into a wall: contacts active
  b->reset(99, ob);
  b->set_state(a->get_state());
  for (int k = 0; k < 40; ++k) {
    const float ak[2] = {float(k % 3) - 1.f, 1.f - float(k % 2)};
    const auto ra = a->step(ak, oa);
    const auto rb = b->step(ak, ob);
    REQUIRE(oa[0] == ob[0]);
    REQUIRE(oa[1] == ob[1]);
    REQUIRE(ra.reward == rb.reward);
  }
  CHECK_THROWS_WITH(b->set_state({1, 2}), Catch::Contains("expected 10"));
}

TEST_CASE("goal noise is off in the single-task envs and uniform when asked for", "[envs]") {
  auto maze = std::make_shared<const pointmaze::Maze>(pointmaze::reference_mazes().front().name,
                                                      pointmaze::reference_mazes().front().rows);
  auto model = load_model_from_xml(maze->mjcf(0.7), "goal-noise");
  const auto& task = pointmaze::reference_mazes().front().tasks.front();
  pointmaze::PointMazeOptions noisy;
  noisy.goal_noise = 1.0;
  pointmaze::PointMazeEnv plain("plain", maze, model, task.first, task.second), env("noisy", maze, model, task.first,
                                                                                     task.second, noisy);
  float obs[2];
  double cx, cy;
  pointmaze::Maze::center(task.second, cx, cy);
  double gx0 = 0, gy0 = 0, max_dev = 0;
  bool differ = false;
  for (uint64_t s = 0; s < 20; ++s) {
    plain.reset(s, obs);
    double px, py;
    plain.goal_position(px, py);
    REQUIRE(px == cx);
    REQUIRE(py == cy);
    env.reset(s, obs);
    double gx, gy;
    env.goal_position(gx, gy);
    max_dev = std::max({max_dev, std::abs(gx - cx), std::abs(gy - cy)});
    if (s > 0 && (gx != gx0 || gy != gy0)) differ = true;
    gx0 = gx, gy0 = gy;
  }
  CHECK(differ);
  CHECK(max_dev <= 1.0);
  CHECK(max_dev > 0.3);
  const float centre[2] = {float(cx), float(cy)};
  CHECK(env.success_from_obs(centre));
  const float away[2] = {float(cx + 1.2), float(cy)};
  CHECK_FALSE(env.success_from_obs(away));
}

TEST_CASE("custom maze grids from YAML become tasks, bad grids are rejected by key", "[envs]") {
  MazeConfig m;
  m.name = "corridor";
  m.rows = {"11111", "10001", "11111"};
  m.tasks = {1, 1, 1, 3};
  register_custom_maze(m, "c.yaml");
  register_custom_maze(m, "c.yaml");  // idempotent
  auto env = make_task("pointmaze-corridor-task1");
  float obs[2];
  env->reset(0, obs);
  CHECK(obs[0] == Approx(0.0).margin(1.0));  // cell (1, 1) is centred at (0, 0)
  bool listed = false;
  for (const auto& t : registered_tasks()) listed |= t.name == "pointmaze-corridor-task1";
  CHECK(listed);

  MazeConfig bad = m;
  bad.name = "ragged";
  bad.rows = {"111", "10", "111"};
  CHECK_THROWS_WITH(register_custom_maze(bad, "c.yaml"), Catch::Contains("c.yaml: maze.rows:"));
  bad.rows = m.rows;
  bad.tasks = {1, 1, 1};
  CHECK_THROWS_WITH(register_custom_maze(bad, "c.yaml"), Catch::Contains("maze.tasks: expected"));
  bad.tasks = {1, 1, 0, 0};
  CHECK_THROWS_WITH(register_custom_maze(bad, "c.yaml"), Catch::Contains("must be free cells"));
  bad.rows = {"11111", "10101", "11111"};
  bad.tasks = {1, 1, 1, 3};
  CHECK_THROWS_WITH(register_custom_maze(bad, "c.yaml"), Catch::Contains("cannot be reached"));
  bad.name = "medium";
  CHECK_THROWS_WITH(register_custom_maze(bad, "c.yaml"), Catch::Contains("reference maze"));
}
