// The manipulation suite: contact grasps, the scripted experts, Lights Out, state round trips,
// determinism, the single-task reward timing, and the collected datasets.
#include <catch2/catch.hpp>

#include <hdf5.h>
#include <mujoco/mujoco.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <iterator>

#include <cmath>
#include <random>
#include <vector>

#include "envs/manip/boxes/arrange_boxes_env.h"
#include "envs/manip/collect.h"
#include "envs/manip/cube/cube_oracle.h"
#include "envs/manip/family.h"
#include "envs/manip/manip_tasks.h"
#include "envs/manip/microwave/microwave_env.h"
#include "envs/manip/pick_place.h"
#include "envs/manip/puzzle/puzzle_oracle.h"
#include "envs/registry.h"
#include "otql/data/dataset.h"
#include "otql/data/h5.h"

using namespace otql;
using namespace otql::manip;

namespace {

std::vector<float> to_float(const double a[5], int dim) {
  if (dim == 5) return {float(a[0]), float(a[1]), float(a[2]), float(a[3]), float(a[4])};
  return {float(a[0]), float(a[1]), float(a[2]), float(a[4])};
}

// Runs the family's expert on the task from reset(seed); true on success.
bool expert_episode(Env& env, uint64_t seed) {
  std::vector<float> obs(static_cast<size_t>(env.observation_space().dim));
  env.reset(seed, obs.data());
  auto expert = make_expert(dynamic_cast<ManipEnv&>(env));
  expert->solve_task();
  for (int t = 0; t < env.max_episode_steps(); ++t) {
    double a[5];
    expert->act(a);
    const auto r = env.step(to_float(a, env.action_space().dim).data(), obs.data());
    if (r.unstable) return false;
    if (r.terminated || r.truncated) return r.success;
  }
  return false;
}

}  // namespace

TEST_CASE("a grasped cube stays in the gripper while it moves (contact and friction only)", "[manip]") {
  auto env = make_task("cube-single-task2");
  auto& ce = dynamic_cast<CubeEnv&>(*env);
  std::vector<float> obs(28);
  env->reset(3, obs.data());
  PickPlace pick(ce, ce.cube_qpos(0), ce.cube_body(0));
  pick.start({0.5, 0.2, 0.02});
  double a[5];
  int t = 0;
  for (; t < 100 && pick.phase() != PickPlace::Phase::Carry; ++t) {
    pick.act(a);
    ce.control_step(a);
  }
  REQUIRE(pick.phase() == PickPlace::Phase::Carry);
  double cube[3];
  ce.cube_position(0, cube);
  const RobotState s0 = ce.robot_state();
  REQUIRE(cube[2] > 0.1);  // lifted: nothing but the two finger contacts holds it up
  const double off0[3] = {cube[0] - s0.pos[0], cube[1] - s0.pos[1], cube[2] - s0.pos[2]};
  // Shake it: full-speed moves in every direction and yaw turns, the gripper kept closed.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  double travelled = 0;
  for (int k = 0; k < 60; ++k) {
    double m[5] = {u(rng), u(rng), u(rng), u(rng), 1.0};
    const RobotState before = ce.robot_state();
    REQUIRE(ce.control_step(m));
    const RobotState after = ce.robot_state();
    travelled += std::hypot(after.pos[0] - before.pos[0], after.pos[1] - before.pos[1], after.pos[2] - before.pos[2]);
    ce.cube_position(0, cube);
    // The cube moves with the pinch (its offset may shift by a few mm, it does not slide out).
    CHECK(std::hypot(cube[0] - after.pos[0] - off0[0], cube[1] - after.pos[1] - off0[1],
                     cube[2] - after.pos[2] - off0[2]) < 0.01);
    CHECK(finger_touches(ce.mj_model(), ce.mj_data(), ce.robot(), ce.cube_body(0)));
  }
  CHECK(travelled > 1.0);
  // Opening the gripper drops it onto the table (it may come to rest tilted against something).
  for (int k = 0; k < 30; ++k) {
    double open[5] = {0, 0, 0.3, 0, -1};
    ce.control_step(open);
  }
  ce.cube_position(0, cube);
  CHECK(cube[2] < 0.035);
  CHECK_FALSE(finger_touches(ce.mj_model(), ce.mj_data(), ce.robot(), ce.cube_body(0)));
}

TEST_CASE("the fingers do not pass through a cube when squeezing it", "[manip]") {
  auto env = make_task("cube-single-task1");
  auto& ce = dynamic_cast<CubeEnv&>(*env);
  std::vector<float> obs(28);
  env->reset(0, obs.data());
  double cube[3];
  ce.cube_position(0, cube);
  PickPlace pick(ce, ce.cube_qpos(0), ce.cube_body(0));
  pick.start({0.425, -0.1, 0.02});
  double a[5];
  for (int t = 0; t < 60 && pick.phase() != PickPlace::Phase::Lift; ++t) pick.act(a), ce.control_step(a);
  REQUIRE(pick.phase() == PickPlace::Phase::Lift);
  for (int k = 0; k < 20; ++k) {
    double squeeze[5] = {0, 0, 0, 0, 1};
    ce.control_step(squeeze);
  }
  // The 4 cm cube keeps the fingers at travel 0.02 of 0.035 (opening 0.57; ~1 mm of soft-contact
  // penetration at a 15 N squeeze), not closed.
  CHECK(ce.robot_state().opening == Approx(0.55).margin(0.05));  // † a 4 cm cube stops the driver at q ≈ 0.44
}

// 20 episodes per task here (the suite's time); the README's 100-episode figures come from
// OTQL_EXPERT_EPISODES=100 build/tests/otql_tests "the scripted experts*" (OTQL_EXPERT_TASK picks tasks).
TEST_CASE("the scripted experts solve every manipulation task (>= 95 % of 20 episodes per task, no noise)", "[manip][slow]") {
  const char* only = std::getenv("OTQL_EXPERT_TASK");
  const char* count = std::getenv("OTQL_EXPERT_EPISODES");
  const int episodes = count ? std::atoi(count) : 20;
  for (const auto& t : manip_tasks()) {
    if (only && t.name.find(only) == std::string::npos) continue;
    INFO(t.name);
    auto env = make_task(t.name);
    int solved = 0;
    for (int seed = 0; seed < episodes; ++seed) solved += expert_episode(*env, 1000 + uint64_t(seed));
    WARN(t.name << ": " << solved << " of " << episodes);
    CHECK(solved >= episodes * 95 / 100);
  }
}

TEST_CASE("Lights Out: a press flips the button and its 4-neighbours; every board is solvable", "[manip]") {
  Board b{};
  press(b, 4);
  CHECK(b == Board{0, 1, 0, 1, 1, 1, 0, 1, 0});
  press(b, 0);
  CHECK(b == Board{1, 0, 0, 0, 1, 1, 0, 1, 0});
  std::mt19937 rng(1);
  for (int k = 0; k < 50; ++k) {
    Board from{}, to{};
    for (auto& v : from) v = uint8_t(rng() & 1);
    for (auto& v : to) v = uint8_t(rng() & 1);
    Board x = from;
    for (int p : solve_lights_out(from, to)) press(x, p);
    CHECK(x == to);
  }
  // A physical press of the centre button with the gripper toggles exactly the plus pattern.
  auto env = make_task("puzzle-3x3-task1");
  auto& pe = dynamic_cast<PuzzleEnv&>(*env);
  std::vector<float> obs(55);
  env->reset(2, obs.data());
  PuzzleOracle oracle(pe);
  oracle.set_press(4);
  double a[5];
  int t = 0;
  for (; t < 100 && oracle.act(a); ++t) pe.control_step(a);
  CHECK(t < 100);
  CHECK(pe.presses() == 1);
  CHECK(pe.board() == Board{0, 1, 0, 1, 1, 1, 0, 1, 0});
  pe.observe(obs.data());
  CHECK(obs[kRobotObs + 4 * 4 + 1] == 1.f);  // button 4 shows "on"
  CHECK(obs[kRobotObs + 4 * 0 + 0] == 1.f);  // button 0 still "off"
}

TEST_CASE("manipulation envs are deterministic per seed and resume exactly from get_state", "[manip]") {
  // One task per family (the microwave's cabinet and the cube goals are mocap bodies, which a
  // state must carry); with pixels on, the frames after set_state are the frames of the copy.
  for (const char* name : {"cube-double-task3", "puzzle-3x3-task2", "scene-task2", "arrange-boxes", "open-microwave"}) {
    INFO(name);
    auto a = make_task(name), b = make_task(name);
    a->enable_pixels(12, {"front", "wrist"});
    b->enable_pixels(12, {"front", "wrist"});
    std::vector<uint8_t> fa(static_cast<size_t>(a->image_bytes())), fb(fa.size());
    const int od = a->observation_space().dim, ad = a->action_space().dim;
    std::vector<float> oa(static_cast<size_t>(od)), ob(static_cast<size_t>(od)), act(static_cast<size_t>(ad));
    a->reset(11, oa.data());
    b->reset(11, ob.data());
    CHECK(oa == ob);
    b->reset(12, ob.data());
    CHECK(oa != ob);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    for (int k = 0; k < 15; ++k) {
      for (auto& v : act) v = u(rng);
      a->step(act.data(), oa.data());
    }
    // Copy the state mid-episode into the other env; both continue bit for bit.
    b->set_state(a->get_state());
    a->write_image(fa.data()), b->write_image(fb.data());
    CHECK(fa == fb);
    for (int k = 0; k < 20; ++k) {
      for (auto& v : act) v = u(rng);
      const auto ra = a->step(act.data(), oa.data());
      const auto rb = b->step(act.data(), ob.data());
      REQUIRE(oa == ob);
      REQUIRE(ra.reward == rb.reward);
    }
    a->write_image(fa.data()), b->write_image(fb.data());
    CHECK(fa == fb);
    CHECK(a->get_state() == b->get_state());
    auto bad = a->get_state();
    bad.pop_back();
    CHECK_THROWS_WITH(b->set_state(bad), Catch::Contains(name) && Catch::Contains("expected"));
  }
}

TEST_CASE("manipulation rewards count subtasks with 'pre' timing, as the relabelling does", "[manip]") {
  auto env = make_task("cube-double-task1");  // cube 0 starts on its goal, cube 1 does not
  auto& ce = dynamic_cast<CubeEnv&>(*env);
  std::vector<float> obs(37), prev;
  env->reset(4, obs.data());
  CHECK(env->reward_from_obs(obs.data()) == -1.0);
  CHECK(env->progress_from_obs(obs.data()) == 0.5);  // one of the two cubes on its goal
  CubeOracle oracle(ce);
  oracle.set_goals(ce.task().goal);
  bool done = false;
  for (int t = 0; t < 500 && !done; ++t) {
    double a[5];
    oracle.act(a);
    prev = obs;
    const auto r = env->step(to_float(a, 5).data(), obs.data());
    // The reward is the one of the observation the action was taken in.
    REQUIRE(r.reward == env->reward_from_obs(prev.data()));
    REQUIRE(r.success == env->success_from_obs(prev.data()));
    done = r.terminated;
    if (done) CHECK(r.reward == 0.0);
  }
  CHECK(done);
  CHECK(env->progress_from_obs(obs.data()) == 1.0);
}

TEST_CASE("noisy data and demonstrations: valid, deterministic, and the demos succeed", "[manip]") {
  NoisyOptions po;
  po.episodes = 2, po.episode_steps = 150, po.seed = 9;
  const auto d = collect_noisy("cube-double-task1", po);
  REQUIRE(d.n == 300);
  CHECK(d.obs_dim == 37);
  CHECK(d.act_dim == 5);
  CHECK(d.timeouts[149] == 1);
  CHECK(d.timeouts[299] == 1);
  for (int64_t t = 0; t + 1 < d.n; ++t)
    if (!d.timeouts[size_t(t)])
      for (int k = 0; k < 37; ++k) REQUIRE(d.next_observations[size_t(t * 37 + k)] == d.observations[size_t((t + 1) * 37 + k)]);
  for (float a : d.actions) REQUIRE(std::abs(a) <= 1.f);
  CHECK(collect_noisy("cube-double-task1", po).actions == d.actions);
  po.seed = 10;
  CHECK(collect_noisy("cube-double-task1", po).actions != d.actions);
  // qpos rows are the state before each action: the cube's stored position matches the observation.
  CHECK(d.qpos[size_t(14)] == Approx(d.observations[size_t(kRobotObs)] / 10 + 0.425).margin(1e-5));

  DemoOptions dm;
  dm.episodes = 3, dm.seed = 1;
  const auto demos = collect_demos("puzzle-3x3-task1", dm);
  int ends = 0;
  for (int64_t t = 0; t < demos.n; ++t) ends += demos.terminals[size_t(t)];
  CHECK(ends == 3);  // each kept episode ends in its success step
  CHECK(demos.terminals.back() == 1);
  CHECK_THROWS_WITH(collect_noisy("pointmaze-medium-task1", po), Catch::Contains("not a manipulation task"));
}

TEST_CASE("LeRobot-style tasks: 10 Hz, 4-D actions, sparse success of the whole arrangement", "[manip]") {
  auto boxes = make_task("arrange-boxes");
  CHECK(boxes->action_space().dim == 4);
  CHECK(boxes->observation_space().dim == 37);
  CHECK(boxes->max_episode_steps() == 100);
  auto& be = dynamic_cast<ArrangeBoxesEnv&>(*boxes);
  CHECK(be.substeps() == 50);  // 0.1 s of 0.002 s physics steps
  std::vector<float> obs(37);
  boxes->reset(0, obs.data());
  // One box on its pad is not a success; both are.
  auto placed = obs;
  const auto put = [&](int i) {
    const auto c = pad_centre(i);
    placed[size_t(kRobotObs + 9 * i)] = float((c[0] - 0.425) * 10);
    placed[size_t(kRobotObs + 9 * i + 1)] = float(c[1] * 10);
    placed[size_t(kRobotObs + 9 * i + 2)] = float(0.02 * 10);
  };
  CHECK(boxes->progress_from_obs(placed.data()) == 0.0);
  put(0);
  CHECK(boxes->reward_from_obs(placed.data()) == -1.0);
  CHECK(boxes->progress_from_obs(placed.data()) == 0.5);  // the diagnostic counts boxes; the reward does not
  put(1);
  CHECK(boxes->reward_from_obs(placed.data()) == 0.0);
  CHECK(boxes->progress_from_obs(placed.data()) == 1.0);
  // The yaw is held: a 4-D action never turns the hand (gym-hil: the tool down at a fixed yaw).
  const float turn[4] = {0.5f, -0.5f, 0.2f, 1.f};
  const double yaw0 = be.robot_state().yaw;
  for (int k = 0; k < 10; ++k) boxes->step(turn, obs.data());
  for (int k = 0; k < 15; ++k) {  // settled (the wrist servos' kd/kp is 0.2 s)
    const float still[4] = {0, 0, 0, 0};
    boxes->step(still, obs.data());
  }
  CHECK(be.robot_state().yaw == Approx(yaw0).margin(1e-3));
  CHECK(be.setpoint().yaw == Approx(yaw0).margin(1e-6));

  auto mw = make_task("open-microwave");
  auto& me = dynamic_cast<MicrowaveEnv&>(*mw);
  CHECK(mw->max_episode_steps() == 150);
  std::vector<float> o(24);
  mw->reset(1, o.data());
  CHECK(o[kRobotObs] < 0.11f);
  // The door moves only when pulled: the open hand pushing beside it leaves it shut.
  const double q0 = me.door_angle();
  for (int k = 0; k < 10; ++k) {
    const float idle[4] = {0, 0, 0, -1};
    mw->step(idle, o.data());
  }
  CHECK(me.door_angle() == Approx(q0).margin(0.01));
  double h[3];
  me.handle_at(me.door_angle(), h);
  CHECK(o[kRobotObs + 2] == Approx((h[0] - 0.425) * 10).margin(1e-4));
}

TEST_CASE("pixel observations: identical for the same state, different when objects move, no effect on dynamics",
          "[manip][pixels]") {
  auto a = make_task("cube-single-task1"), b = make_task("cube-single-task1"), plain = make_task("cube-single-task1");
  auto& ea = dynamic_cast<ManipEnv&>(*a);
  auto& eb = dynamic_cast<ManipEnv&>(*b);
  ea.enable_pixels(32, {"front", "wrist"});
  eb.enable_pixels(32, {"front", "wrist"});
  CHECK_THROWS_WITH(eb.enable_pixels(32, {"top"}), Catch::Contains("unknown camera 'top'"));
  eb.enable_pixels(32, {"front", "wrist"});
  std::vector<float> oa(28), ob(28), op(28);
  a->reset(0, oa.data());
  b->reset(0, ob.data());
  plain->reset(0, op.data());
  const size_t bytes = 32 * 32 * 3;
  const std::vector<uint8_t> fa(ea.image(0), ea.image(0) + bytes), fb(eb.image(0), eb.image(0) + bytes);
  CHECK(fa == fb);
  CHECK(std::count(fa.begin(), fa.end(), fa[0]) < int(bytes));  // not a blank frame
  std::vector<uint8_t> wrist(ea.image(1), ea.image(1) + bytes);
  CHECK(wrist != fa);
  // Moving the cube changes the front frame.
  auto& cb = dynamic_cast<CubeEnv&>(eb);
  const double far[3] = {0.55, -0.25, 0.02};
  cb.set_cube(0, far, 0.3);
  mj_forward(cb.mj_model(), cb.data());
  eb.render_images();
  const std::vector<uint8_t> moved(eb.image(0), eb.image(0) + bytes);
  int differ = 0;
  for (size_t k = 0; k < bytes; ++k) differ += moved[k] != fa[k];
  CHECK(differ > 30);
  // Rendering does not touch the simulation: with and without pixels, the same trajectory.
  const float act[5] = {0.3f, -0.2f, -0.5f, 0.1f, 1.f};
  for (int k = 0; k < 10; ++k) a->step(act, oa.data()), plain->step(act, op.data());
  CHECK(oa == op);
}

TEST_CASE("pixel datasets round-trip as uint8 and a damaged one is refused naming the key", "[manip][pixels]") {
  DemoOptions dm;
  dm.episodes = 2, dm.seed = 3, dm.pixels = {24, {"front"}};
  const auto d = collect_demos("arrange-boxes", dm);
  REQUIRE(d.cameras == std::vector<std::string>{"front"});
  REQUIRE(d.images[0].size() == size_t(d.n) * 24 * 24 * 3);
  CHECK(d.instruction.find("red box") != std::string::npos);
  // Inside an episode the next frame is the next row's frame.
  CHECK(std::equal(d.next_images[0].begin(), d.next_images[0].begin() + 24 * 24 * 3, d.images[0].begin() + 24 * 24 * 3));
  const std::string path = "/tmp/otql_test_pixels.h5";
  write_dataset(path, d);
  const auto back = read_dataset(path, 37, 4, true);
  CHECK(back.images == d.images);
  CHECK(back.next_images == d.next_images);
  CHECK(back.instruction == d.instruction);
  CHECK(read_dataset(path, 37, 4, false).images.empty());  // state-only loading skips the frames
  // Flip one byte inside a compressed chunk of images/front: the checksum catches it.
  std::ifstream in(path, std::ios::binary);
  std::vector<char> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  haddr_t chunk_addr = 0;
  hsize_t chunk_size = 0;
  {
    hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t ds = H5Dopen2(f, "images/front", H5P_DEFAULT);
    hsize_t offset[4];
    unsigned mask = 0;
    hid_t space = H5Dget_space(ds);
    REQUIRE(H5Dget_chunk_info(ds, space, 0, offset, &mask, &chunk_addr, &chunk_size) >= 0);
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(f);
  }
  REQUIRE(chunk_size > 16);
  bytes[size_t(chunk_addr + chunk_size / 2)] ^= 0x5a;
  const std::string bad = "/tmp/otql_test_pixels_bad.h5";
  std::ofstream(bad, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
  CHECK_THROWS_WITH(read_dataset(bad, 37, 4, true), Catch::Contains(bad) && Catch::Contains("images/front"));
  // A frame dataset of the wrong type is refused naming it.
  {
    H5Writer w("/tmp/otql_test_pixels_type.h5");
    w.write("observations", d.observations, {d.n, d.obs_dim});
    w.write("actions", d.actions, {d.n, d.act_dim});
    w.write("rewards", d.rewards, {d.n});
    w.write("terminals", d.terminals, {d.n});
    w.write("timeouts", d.timeouts, {d.n});
    w.write("next_observations", d.next_observations, {d.n, d.obs_dim});
    w.write("qpos", d.qpos, {d.n, d.nq});
    w.write("qvel", d.qvel, {d.n, d.nv});
    std::vector<float> as_float(d.images[0].begin(), d.images[0].end());
    w.write("images/front", as_float, {d.n, 24, 24, 3});
    w.write("next_images/front", as_float, {d.n, 24, 24, 3});
    w.attr("cameras", std::string("front"));
    w.close();
  }
  CHECK_THROWS_WITH(read_dataset("/tmp/otql_test_pixels_type.h5", 37, 4, true),
                    Catch::Contains("images/front") && Catch::Contains("uint8"));
  std::remove(path.c_str());
  std::remove(bad.c_str());
  std::remove("/tmp/otql_test_pixels_type.h5");
}
