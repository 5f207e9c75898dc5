// The UR5e + 2F-85 robot against OGBench's model (../shared/manipulation-reference.md §9-10, values
// marked † there were measured on OGBench's own files compiled in MuJoCo 2.2.2): kinematics at the
// home pose, masses, the gripper's closing curve, the IK's accuracy across the workspace, the
// controller's conventions, and the observation layout.
#include <catch2/catch.hpp>

#include <mujoco/mujoco.h>

#include <array>
#include <cmath>
#include <random>
#include <vector>

#include "envs/manip/boxes/arrange_boxes_env.h"
#include "envs/manip/cube/cube_env.h"
#include "envs/manip/robot/robot.h"
#include "envs/registry.h"

using namespace otql;
using namespace otql::manip;

namespace {

MjModelPtr robot_only() { return load_model_from_xml(scene_mjcf({}), "robot-only"); }

void set_arm(const mjModel* m, mjData* d, const RobotIds& ids, const double q[6]) {
  for (int k = 0; k < 6; ++k) d->qpos[ids.qpos_arm + k] = q[k];
  mj_forward(m, d);
}

}  // namespace

TEST_CASE("UR5e + 2F-85: home-pose kinematics and masses as OGBench's", "[robot]") {
  auto model = robot_only();
  const mjModel* m = model.get();
  auto data = make_data(m);
  const RobotIds ids = robot_ids(m);
  CHECK(m->nq == 6 + 8);  // 6 arm joints, then 8 gripper joints (OGBench's qpos order)
  CHECK(ids.qpos_arm == 0);
  set_arm(m, data.get(), ids, kHomeQ);
  const int w3 = mj_name2id(m, mjOBJ_BODY, "wrist_3_link");
  const double* p = data->xpos + 3 * w3;
  CHECK(p[0] == Approx(0.492).margin(6e-4));  // † (0.492, 0.134, 0.588)
  CHECK(p[1] == Approx(0.134).margin(6e-4));
  CHECK(p[2] == Approx(0.588).margin(6e-4));
  const double* a = data->site_xpos + 3 * ids.site_attach;
  CHECK(a[2] == Approx(0.488).margin(6e-4));
  const double* pinch = data->site_xpos + 3 * ids.site_pinch;
  CHECK(pinch[0] == Approx(0.492).margin(6e-4));  // † (0.492, 0.134, 0.3322)
  CHECK(pinch[1] == Approx(0.134).margin(6e-4));
  CHECK(pinch[2] == Approx(0.3322).margin(2e-4));
  // The pinch frame at home is OGBench's "down" with yaw 0: R = diag(1, −1, −1).
  const double* R = data->site_xmat + 9 * ids.site_pinch;
  const double expect[9] = {1, 0, 0, 0, -1, 0, 0, 0, -1};
  for (int k = 0; k < 9; ++k) CHECK(R[k] == Approx(expect[k]).margin(1e-6));
  CHECK(read_robot(m, data.get(), ids).yaw == Approx(0).margin(1e-9));
  // Pinch → attachment: 0.1558 along the tool axis (2f85.xml:60,63,68: 0.007 + 0.0038 + 0.145).
  CHECK(std::hypot(ids.pa_pos[0], ids.pa_pos[1], ids.pa_pos[2]) == Approx(0.1558).margin(1e-9));
  // Arm + gripper 21.99 kg (†), the gripper alone ≈ 0.998 kg.
  const int base = mj_name2id(m, mjOBJ_BODY, "ur5e_base"), mount = mj_name2id(m, mjOBJ_BODY, "base_mount");
  CHECK(m->body_subtreemass[base] == Approx(21.99).margin(0.01));
  CHECK(m->body_subtreemass[mount] == Approx(0.998).margin(0.002));
}

TEST_CASE("2F-85: the opening follows OGBench's closing curve, pads stay parallel", "[robot]") {
  auto model = robot_only();
  const mjModel* m = model.get();
  auto data = make_data(m);
  const RobotIds ids = robot_ids(m);
  // † driver q after 2 s at ctrl 0 / 64 / 128 / 255 with the arm at home: 0.003, 0.2035, 0.404, 0.782.
  const double ctrl[4] = {0, 64, 128, 255}, driver[4] = {0.003, 0.2035, 0.404, 0.782};
  for (int c = 0; c < 4; ++c) {
    INFO("ctrl " << ctrl[c]);
    mj_resetData(m, data.get());
    set_arm(m, data.get(), ids, kHomeQ);
    for (int k = 0; k < 6; ++k) data->ctrl[ids.act_arm + k] = kHomeQ[k];
    data->ctrl[ids.act_grip] = ctrl[c];
    for (int s = 0; s < 1000; ++s) mj_step(m, data.get());
    CHECK(data->qpos[ids.qpos_driver] == Approx(driver[c]).margin(c == 3 ? 0.03 : 0.01));
    CHECK(data->warning[mjWARN_BADQACC].number == 0);
    // Both sides move alike (the driver-driver equality), and the pads stay parallel.
    const int left = mj_name2id(m, mjOBJ_JOINT, "left_driver_joint");
    CHECK(data->qpos[m->jnt_qposadr[left]] == Approx(data->qpos[ids.qpos_driver]).margin(0.01));
    const double* rl = data->xmat + 9 * ids.body_pad[0];
    const double* rr = data->xmat + 9 * ids.body_pad[1];
    // Each pad's z axis stays along the tool axis (world −z at home).
    CHECK(rl[8] == Approx(-1).margin(0.02));
    CHECK(rr[8] == Approx(-1).margin(0.02));
  }
}

TEST_CASE("IK reaches pinch targets across the workspace within 1 mm", "[robot]") {
  auto model = robot_only();
  const mjModel* m = model.get();
  auto data = make_data(m);
  const RobotIds ids = robot_ids(m);
  DiffIk ik;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0, 1), yaw(-3.14159, 3.14159);
  int total = 0;
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    // From the home joints (the reset) to a random pinch pose in OGBench's workspace box.
    double target[3];
    for (int k = 0; k < 3; ++k) target[k] = kWorkLow[k] + (kWorkHigh[k] - kWorkLow[k]) * u(rng);
    const double y = yaw(rng);
    double tp[3], tq[4], q[6];
    attachment_target(ids, target, y, tp, tq);
    const IkResult r = ik.solve(tp, tq, kHomeQ, q);
    total += r.iterations;
    set_arm(m, data.get(), ids, q);
    const RobotState s = read_robot(m, data.get(), ids);
    const double err = std::hypot(s.pos[0] - target[0], s.pos[1] - target[1], s.pos[2] - target[2]);
    worst = std::max(worst, err);
    INFO("target " << target[0] << " " << target[1] << " " << target[2] << " yaw " << y << " iterations " << r.iterations);
    CHECK(err < 1e-3);
    CHECK(std::abs(std::remainder(s.yaw - y, 2 * 3.14159265358979)) < 2e-3);
    // The tool points down.
    CHECK(data->site_xmat[9 * ids.site_pinch + 8] == Approx(-1).margin(1e-5));
  }
  WARN("IK from home: " << double(total) / 200 << " iterations on average, worst pinch error " << worst * 1000 << " mm");
}

TEST_CASE("observation layout: 19 robot values, then the objects (OGBench's order)", "[robot]") {
  const std::pair<const char*, int> dims[] = {{"cube-single-task2", 28}, {"cube-double-task2", 37}, {"cube-triple-task2", 46},
                                              {"scene-task2", 40}, {"puzzle-3x3-task4", 55}};
  for (const auto& [task, dim] : dims) {
    INFO(task);
    auto env = make_task(task);
    CHECK(env->observation_space().dim == dim);
  }
  auto env = make_task("cube-single-task2");
  auto& ce = dynamic_cast<CubeEnv&>(*env);
  std::vector<float> obs(28);
  env->reset(11, obs.data());
  const mjData* d = ce.mj_data();
  const RobotIds& ids = ce.robot();
  for (int k = 0; k < 6; ++k) {
    CHECK(obs[size_t(k)] == float(d->qpos[ids.qpos_arm + k]));
    CHECK(obs[size_t(6 + k)] == float(d->qvel[ids.dof_arm + k]));
  }
  const RobotState s = ce.robot_state();
  for (int k = 0; k < 3; ++k) CHECK(obs[size_t(12 + k)] == float((s.pos[k] - kObsCentre[k]) * 10));
  CHECK(obs[15] == float(std::cos(s.yaw)));
  CHECK(obs[16] == float(std::sin(s.yaw)));
  CHECK(obs[17] == float(3 * s.opening));
  CHECK(obs[18] == 0.f);  // no contact at reset
  double cube[3];
  ce.cube_position(0, cube);
  CHECK(obs[19] == float((cube[0] - 0.425) * 10));
  CHECK(obs[21] == float(cube[2] * 10));
  // The reset's pinch lies in the family's arm sampling box (IK reached it).
  CHECK(ce.last_ik().converged);
  CHECK(s.pos[2] >= 0.2 - 1e-3);
  CHECK(s.pos[2] <= 0.35 + 1e-3);
}

TEST_CASE("controller: a full action moves the pinch along its axis only", "[robot]") {
  auto env = make_task("cube-single-task2");
  auto& ce = dynamic_cast<CubeEnv&>(*env);
  std::vector<float> obs(28);
  env->reset(2, obs.data());
  const RobotState s0 = ce.robot_state();
  double up[5] = {0, 0, 0, 0, 0};
  up[0] = s0.pos[0] < 0.45 ? 1.0 : -1.0;
  REQUIRE(ce.control_step(up));
  CHECK(ce.last_ik().converged);
  const RobotState s1 = ce.robot_state();
  // OGBench's servos are overdamped (kd/kp = 400/4500 = 0.089 s on the big joints): about 1 − e^(−0.05/0.089)
  // ≈ 43 % of a 5 cm step is done within one 20 Hz control step, the rest follows.
  CHECK(std::abs(s1.pos[0] - s0.pos[0]) > 0.015);
  CHECK(std::abs(s1.pos[0] - s0.pos[0]) < 0.05);
  CHECK(std::abs(s1.pos[1] - s0.pos[1]) < 0.005);
  CHECK(std::abs(s1.pos[2] - s0.pos[2]) < 0.005);
}

TEST_CASE("a held cube stays in the hand at zero action for 5 s (the hand sinks, as OGBench's), and through 60 full-speed moves", "[robot]") {
  auto env = make_task("cube-single-task2");
  auto& ce = dynamic_cast<CubeEnv&>(*env);
  std::vector<float> obs(28);
  env->reset(3, obs.data());
  // Grasp by hand: the open gripper around the cube, closed, lifted 0.15 m.
  double cube[3];
  ce.cube_position(0, cube);
  const double yaw = quat_yaw(ce.mj_data()->qpos + ce.cube_qpos(0) + 3);
  ce.place_robot_at(cube, yaw);
  for (int k = 0; k < 10; ++k) {
    double close[5] = {0, 0, 0, 0, 1};
    REQUIRE(ce.control_step(close));
  }
  for (int k = 0; k < 15; ++k) {
    double lift[5] = {0, 0, 0.5, 0, 1};
    REQUIRE(ce.control_step(lift));
  }
  ce.cube_position(0, cube);
  REQUIRE(cube[2] > 0.1);
  const auto offset = [&] {
    ce.cube_position(0, cube);
    const RobotState s = ce.robot_state();
    return std::array<double, 3>{cube[0] - s.pos[0], cube[1] - s.pos[1], cube[2] - s.pos[2]};
  };
  const auto o0 = offset();
  const RobotState h0 = ce.robot_state();
  double c0[3] = {cube[0], cube[1], cube[2]};
  for (int k = 0; k < 100; ++k) {
    double zero[5] = {0, 0, 0, 0, 0};
    REQUIRE(ce.control_step(zero));
  }
  const auto o1 = offset();
  const RobotState h1 = ce.robot_state();
  const double slip = std::hypot(o1[0] - o0[0], o1[1] - o0[1], o1[2] - o0[2]);
  const double sink = std::hypot(h1.pos[0] - h0.pos[0], h1.pos[1] - h0.pos[1], h1.pos[2] - h0.pos[2]);
  const double moved = std::hypot(cube[0] - c0[0], cube[1] - c0[1], cube[2] - c0[2]);
  WARN("zero action 5 s: cube in hand " << slip * 1000 << " mm, hand " << sink * 1000 << " mm, cube in world " << moved * 1000 << " mm");
  // The grasp holds: the cube stays put in the hand.
  CHECK(slip < 0.002);
  // OGBench's controller holds no pose: its targets are the measured pinch + Δ and the arm has no
  // gravity compensation, so at zero action hand and cube sink together (≈ 9 cm in 5 s here).
  CHECK(sink > 0.02);
  CHECK(std::abs(moved - sink) < 0.002);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  double worst = 0;
  for (int k = 0; k < 60; ++k) {
    double m[5] = {u(rng), u(rng), u(rng), u(rng), 1.0};
    REQUIRE(ce.control_step(m));
    const auto o = offset();
    worst = std::max(worst, std::hypot(o[0] - o0[0], o[1] - o0[1], o[2] - o0[2]));
  }
  double still[5] = {0, 0, 0, 0, 1};
  for (int k = 0; k < 10; ++k) REQUIRE(ce.control_step(still));
  const auto o2 = offset();
  const double after = std::hypot(o2[0] - o0[0], o2[1] - o0[1], o2[2] - o0[2]);
  WARN("60 random full-speed moves: worst cube-in-hand offset change " << worst * 1000 << " mm, after them " << after * 1000 << " mm");
  // It stays in the hand through the shaking (it shifts ~5 mm between the 2F-85's pads, 5 N on the
  // tendon, friction 0.7 / 0.6 as OGBench's).
  CHECK(worst < 0.01);
  CHECK(finger_touches(ce.mj_model(), ce.mj_data(), ce.robot(), ce.cube_body(0)));
}

TEST_CASE("gym-hil control: a held box stays where commanded at zero action, and through 60 full-speed moves", "[robot]") {
  auto env = make_task("arrange-boxes");
  auto& be = dynamic_cast<ArrangeBoxesEnv&>(*env);
  REQUIRE(env->action_space().dim == 4);
  CHECK(env->control_hz() == 10);
  std::vector<float> obs(size_t(env->observation_space().dim));
  env->reset(4, obs.data());
  double box[3];
  be.box_position(0, box);
  be.place_robot_at(box, 0.0);
  // Close (the command integrates: +1 closes fully in one step), then lift 10 cm.
  for (int k = 0; k < 5; ++k) {
    const float close[4] = {0, 0, 0, 1};
    env->step(close, obs.data());
  }
  for (int k = 0; k < 4; ++k) {
    const float lift[4] = {0, 0, 1, 0};
    env->step(lift, obs.data());
  }
  for (int k = 0; k < 10; ++k) {
    const float hold[4] = {0, 0, 0, 0};
    env->step(hold, obs.data());
  }
  be.box_position(0, box);
  REQUIRE(box[2] > 0.1);
  const Setpoint sp = be.setpoint();
  CHECK(sp.grip == 1.0);
  CHECK(sp.pos[2] == Approx(0.02 + 0.1).margin(0.021));
  const double b0[3] = {box[0], box[1], box[2]};
  const RobotState h0 = be.robot_state();
  const auto in_hand = [&] {
    be.box_position(0, box);
    const RobotState s = be.robot_state();
    return std::array<double, 3>{box[0] - s.pos[0], box[1] - s.pos[1], box[2] - s.pos[2]};
  };
  const auto ih0 = in_hand();
  for (int k = 0; k < 50; ++k) {  // 5 s at 10 Hz
    const float zero[4] = {0, 0, 0, 0};
    env->step(zero, obs.data());
  }
  be.box_position(0, box);
  const RobotState h1 = be.robot_state();
  const double drift = std::hypot(box[0] - b0[0], box[1] - b0[1], box[2] - b0[2]);
  WARN("gym-hil control, zero action 5 s: box " << drift * 1000 << " mm, hand "
                                                << std::hypot(h1.pos[0] - h0.pos[0], h1.pos[1] - h0.pos[1], h1.pos[2] - h0.pos[2]) * 1000
                                                << " mm, hand to setpoint " << std::hypot(h1.pos[0] - sp.pos[0], h1.pos[1] - sp.pos[1], h1.pos[2] - sp.pos[2]) * 1000 << " mm");
  CHECK(drift < 0.002);
  // 60 random full-speed moves (each component ±1, each followed by its reverse, so the setpoint
  // stays within 2.5 cm of its start), the gripper command held: the box comes back within 2 mm
  // (it neither slipped nor fell).
  std::mt19937_64 rng(9);
  std::bernoulli_distribution coin(0.5);
  for (int k = 0; k < 60; ++k) {
    const float m[4] = {coin(rng) ? 1.f : -1.f, coin(rng) ? 1.f : -1.f, coin(rng) ? 1.f : -1.f, 0.f};
    const float r[4] = {-m[0], -m[1], -m[2], 0.f};
    env->step(m, obs.data());
    env->step(r, obs.data());
  }
  for (int k = 0; k < 10; ++k) {
    const float zero[4] = {0, 0, 0, 0};
    env->step(zero, obs.data());
  }
  const auto ih1 = in_hand();
  const RobotState h2 = be.robot_state();
  be.box_position(0, box);
  const double back = std::hypot(box[0] - b0[0], box[1] - b0[1], box[2] - b0[2]);
  const double slip = std::hypot(ih1[0] - ih0[0], ih1[1] - ih0[1], ih1[2] - ih0[2]);
  WARN("gym-hil control, after 60 random full-speed moves and back: box " << back * 1000 << " mm from where it was, "
       << slip * 1000 << " mm in the hand (" << (ih1[0]-ih0[0])*1000 << ", " << (ih1[1]-ih0[1])*1000 << ", " << (ih1[2]-ih0[2])*1000 << "); hand " << std::hypot(h2.pos[0] - h0.pos[0], h2.pos[1] - h0.pos[1], h2.pos[2] - h0.pos[2]) * 1000 << " mm");
  CHECK(finger_touches(be.mj_model(), be.mj_data(), be.robot(), be.box_body(0)));
  // Measured 0.4 mm with the servo targets filtered as gym-hil's response (2.8 mm when they
  // jumped to each step's IK solution: the box slid between the pads).
  CHECK(back < 0.002);
  CHECK(slip < 0.002);
}
