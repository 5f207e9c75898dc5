// `otql render`: one PNG frame of a MuJoCo task (after a reset and optional random steps), and
// the time one frame takes.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <random>
#include <stdexcept>
#include <vector>

#include "envs/mujoco_model.h"
#include "envs/manip/manip_env.h"
#include "envs/registry.h"
#include "envs/render/offscreen.h"
#include "envs/render/png.h"
#include "otql/cli/common.h"

namespace otql::cli {

namespace {

struct RenderArgs {
  std::string task, out, camera;
  int size = 256;
  uint64_t seed = 0;
  int steps = 0;
};

RenderArgs g_render;

int run_render() {
  const RenderArgs& a = g_render;
  auto env = make_task(a.task);
  const mjModel* m = env->mj_model();
  if (!m || !env->mj_data()) throw std::invalid_argument("task " + a.task + " has no MuJoCo scene to render");
  const int offw = m->vis.global.offwidth, offh = m->vis.global.offheight;
  if (a.size > offw || a.size > offh)
    throw std::invalid_argument("--size " + std::to_string(a.size) + ": task " + a.task + " renders at most " +
                                std::to_string(offw) + "x" + std::to_string(offh) +
                                " (its MJCF's <visual><global offwidth offheight>)");
  int cam = m->ncam > 0 ? 0 : -1;  // default: the model's first camera, else the free one (-1)
  if (a.camera == "free") {
    cam = -1;
  } else if (!a.camera.empty()) {
    cam = mj_name2id(m, mjOBJ_CAMERA, a.camera.c_str());
    if (cam < 0)
      throw std::invalid_argument("--camera: task " + a.task + " has no camera '" + a.camera + "'; its cameras: " +
                                  render::camera_names(m) + " (or \"free\")");
  }
  std::vector<float> obs(size_t(env->observation_space().dim)), act(size_t(env->action_space().dim));
  env->reset(a.seed, obs.data());
  std::mt19937_64 rng(a.seed);
  const BoxSpace& as = env->action_space();
  for (int t = 0; t < a.steps; ++t) {
    for (int i = 0; i < as.dim; ++i)
      act[size_t(i)] = std::uniform_real_distribution<float>(as.low[size_t(i)], as.high[size_t(i)])(rng);
    const StepResult r = env->step(act.data(), obs.data());
    if (r.terminated || r.truncated) break;  // the frame shows where the episode ended
  }
  // A task may leave derived poses stale between steps (the point maze skips contact-free
  // physics steps); render a copy with its poses recomputed, leaving the env untouched.
  MjDataPtr d = make_data(m);
  mj_copyData(d.get(), m, env->mj_data());
  mj_forward(m, d.get());

  render::OffscreenRenderer renderer(m, a.size, a.size);
  std::vector<uint8_t> rgb(size_t(a.size) * size_t(a.size) * 3);
  std::vector<double> ms;
  for (int k = 0; k < 10; ++k) {
    const auto t0 = std::chrono::steady_clock::now();
    renderer.render(d.get(), cam, rgb.data());
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  // Manipulation tasks draw state that lives outside the model (the puzzle's lights): their
  // picture comes from the env itself.
  if (const auto* me = dynamic_cast<const manip::ManipEnv*>(env.get())) {
    const char* n = cam >= 0 ? mj_id2name(m, mjOBJ_CAMERA, cam) : nullptr;
    me->render_picture(n ? n : "free", a.size, rgb.data());
  }
  std::sort(ms.begin(), ms.end());
  const double median_ms = (ms[4] + ms[5]) / 2;  // the median: a slow first frame (GL warm-up) does not count
  if (auto dir = std::filesystem::path(a.out).parent_path(); !dir.empty()) std::filesystem::create_directories(dir);
  render::write_png(a.out, rgb.data(), a.size, a.size);
  const char* cam_name = cam >= 0 ? mj_id2name(m, mjOBJ_CAMERA, cam) : "free";
  std::cout << a.out << "  " << a.size << "x" << a.size << "  camera "
            << (cam_name ? std::string(cam_name) : "#" + std::to_string(cam)) << "  " << std::fixed
            << std::setprecision(2) << median_ms << " ms/frame (median of 10)\n";
  return 0;
}

}  // namespace

void register_render(CLI::App& app, std::function<int()>& action) {
  auto* r = app.add_subcommand("render", "write one PNG frame of a MuJoCo task");
  r->add_option("--task", g_render.task, "task name (otql list tasks)")->required();
  r->add_option("--out", g_render.out, "PNG file to write")->required();
  r->add_option("--size", g_render.size, "image width and height in pixels")->check(CLI::Range(1, 16384));
  r->add_option("--camera", g_render.camera, "camera name, or free (default: the model's first camera, else free)");
  r->add_option("--seed", g_render.seed, "seed of the reset and of the random actions");
  r->add_option("--steps", g_render.steps, "random actions before the frame")->check(CLI::NonNegativeNumber);
  r->callback([&action] { action = run_render; });
}

}  // namespace otql::cli
