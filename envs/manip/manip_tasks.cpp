#include "envs/manip/manip_tasks.h"

#include <functional>
#include <map>
#include <mutex>

#include "envs/manip/cube/cube_env.h"
#include "envs/manip/puzzle/puzzle_env.h"
#include "envs/mujoco_model.h"

namespace otql::manip {

namespace {

// One compiled model per scene (family + object count), shared by every env made from it.
MjModelPtr scene_model(const std::string& key, const std::function<std::string()>& xml) {
  static std::mutex mu;
  static std::map<std::string, MjModelPtr> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, load_model_from_xml(xml(), key)).first;
  return it->second;
}

struct Entry {
  std::string name, description;
  std::function<std::unique_ptr<Env>()> make;
};

std::vector<Entry> entries() {
  std::vector<Entry> out;
  for (int cubes : {1, 2}) {
    const std::string family = cubes == 1 ? "cube-single" : "cube-double";
    const int steps = cubes == 1 ? 200 : 500;  // OGBench max_episode_steps
    for (int k = 0; k < 5; ++k) {
      const std::string name = family + "-task" + std::to_string(k + 1);
      out.push_back({name,
                     family + " (OGBench-style, 20 Hz, 5-D action), task " + std::to_string(k + 1) + ", " +
                         std::to_string(steps) + " steps",
                     [=] {
                       ManipOptions opt;
                       opt.max_steps = steps;
                       auto model = scene_model(family, [=] { return cube_mjcf(cubes); });
                       return std::make_unique<CubeEnv>(name, model, cube_tasks(cubes)[size_t(k)], opt);
                     }});
    }
  }
  for (int k = 0; k < 5; ++k) {
    const std::string name = "puzzle-3x3-task" + std::to_string(k + 1);
    out.push_back({name, "puzzle-3x3 Lights Out (OGBench-style, 20 Hz, 5-D action), task " + std::to_string(k + 1) +
                             ", 500 steps",
                   [=] {
                     ManipOptions opt;
                     opt.max_steps = 500;
                     // OGBench's puzzle arm box: y ±0.2, z [0.2, 0.25].
                     opt.arm_low[1] = -0.2, opt.arm_high[1] = 0.2, opt.arm_high[2] = 0.25;
                     auto model = scene_model("puzzle-3x3", [] { return puzzle_mjcf(); });
                     return std::make_unique<PuzzleEnv>(name, model, puzzle_tasks()[size_t(k)], opt);
                   }});
  }
  return out;
}

}  // namespace

std::vector<ManipTaskInfo> manip_tasks() {
  std::vector<ManipTaskInfo> out;
  for (const auto& e : entries()) out.push_back({e.name, e.description});
  return out;
}

std::unique_ptr<Env> make_manip_task(const std::string& name) {
  for (const auto& e : entries())
    if (e.name == name) return e.make();
  return nullptr;
}

}  // namespace otql::manip
