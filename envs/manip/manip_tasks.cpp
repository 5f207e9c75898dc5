#include "envs/manip/manip_tasks.h"

#include <map>
#include <mutex>
#include <stdexcept>

#include "envs/manip/family.h"

namespace otql::manip {

MjModelPtr shared_scene_model(const std::string& key, const std::function<std::string()>& xml) {
  static std::mutex mu;
  static std::map<std::string, MjModelPtr> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(key);
  if (it == cache.end()) it = cache.emplace(key, load_model_from_xml(xml(), key)).first;
  return it->second;
}

// Every family, in `otql list tasks` order. A new family: a folder with its glue + one line here.
const std::vector<Family>& families() {
  static const std::vector<Family> f = {cube_family(), scene_family(), puzzle_family(), boxes_family(),
                                        microwave_family()};
  return f;
}

std::unique_ptr<Expert> make_expert(ManipEnv& env, Oracle oracle, const plan::PlanNoise& noise) {
  for (const auto& f : families()) {
    if (oracle == Oracle::Markov) {
      if (auto e = f.expert(env)) return e;
    } else if (f.plan_expert) {
      if (auto e = f.plan_expert(env, noise)) return e;
    }
  }
  if (oracle == Oracle::Plan)
    throw std::invalid_argument(env.name() +
                                ": this task family has no plan oracle (OGBench's cover cube, scene and puzzle; "
                                "collect mode 'noisy' uses the closed-loop expert)");
  throw std::invalid_argument(env.name() + ": this task family has no scripted expert");
}

std::vector<ManipTaskInfo> manip_tasks() {
  std::vector<ManipTaskInfo> out;
  for (const auto& f : families())
    for (const auto& e : f.tasks()) out.push_back({e.name, e.description});
  return out;
}

std::unique_ptr<Env> make_manip_task(const std::string& name) {
  for (const auto& f : families())
    for (const auto& e : f.tasks())
      if (e.name == name) return e.make();
  return nullptr;
}

}  // namespace otql::manip
