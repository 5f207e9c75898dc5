#include "envs/registry.h"

#include <map>
#include <mutex>
#include <stdexcept>

#include "envs/pointmaze/pointmaze_env.h"

namespace otql {

namespace {

struct CompiledMaze {
  std::shared_ptr<const pointmaze::Maze> maze;
  MjModelPtr model;
};

// One maze and one mjModel per maze name, shared by every env made from it.
const CompiledMaze& compiled_maze(const pointmaze::MazeSpec& spec) {
  static std::mutex mu;
  static std::map<std::string, CompiledMaze> cache;
  std::lock_guard<std::mutex> lock(mu);
  auto it = cache.find(spec.name);
  if (it == cache.end()) {
    auto maze = std::make_shared<const pointmaze::Maze>(spec.name, spec.rows);
    auto model = load_model_from_xml(maze->mjcf(pointmaze::PointMazeOptions{}.point_radius), "pointmaze-" + spec.name);
    it = cache.emplace(spec.name, CompiledMaze{maze, model}).first;
  }
  return it->second;
}

}  // namespace

std::vector<TaskInfo> registered_tasks() {
  std::vector<TaskInfo> out;
  for (const auto& spec : pointmaze::reference_mazes())
    for (size_t k = 0; k < spec.tasks.size(); ++k) {
      const auto& [s, g] = spec.tasks[k];
      out.push_back({"pointmaze-" + spec.name + "-task" + std::to_string(k + 1),
                     "point maze " + spec.name + " (" + std::to_string(spec.rows.size()) + "x" +
                         std::to_string(spec.rows.front().size()) + "), cell (" + std::to_string(s.i) + "," +
                         std::to_string(s.j) + ") -> (" + std::to_string(g.i) + "," + std::to_string(g.j) + ")"});
    }
  return out;
}

std::unique_ptr<Env> make_task(const std::string& name) {
  for (const auto& spec : pointmaze::reference_mazes())
    for (size_t k = 0; k < spec.tasks.size(); ++k) {
      if (name != "pointmaze-" + spec.name + "-task" + std::to_string(k + 1)) continue;
      const auto& cm = compiled_maze(spec);
      return std::make_unique<pointmaze::PointMazeEnv>(name, cm.maze, cm.model, spec.tasks[k].first,
                                                       spec.tasks[k].second);
    }
  std::string known;
  for (const auto& t : registered_tasks()) known += (known.empty() ? "" : ", ") + t.name;
  throw std::invalid_argument("unknown task '" + name + "' (known: " + known + ")");
}

}  // namespace otql
