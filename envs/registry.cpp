#include "envs/registry.h"

#include <map>
#include <mutex>
#include <stdexcept>

#include "envs/locomotion/walker_xy.h"
#include "envs/locomotion/locomaze.h"
#include "envs/manip/manip_tasks.h"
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

// The same for the walkers' mazes (the reference mazes only).
const MjModelPtr& compiled_locomaze(const pointmaze::MazeSpec& spec, locomotion::Walker walker) {
  static std::mutex mu;
  static std::map<std::string, MjModelPtr> cache;
  std::lock_guard<std::mutex> lock(mu);
  const std::string key = (walker == locomotion::Walker::Ant ? "antmaze-" : "humanoidmaze-") + spec.name;
  auto it = cache.find(key);
  if (it == cache.end())
    it = cache.emplace(key, load_model_from_xml(locomotion::locomaze_mjcf(*compiled_maze(spec).maze, walker), key)).first;
  return it->second;
}

// OGBench's locomaze mazes: the ant in medium, large and giant; the humanoid in medium and large.
bool has_walker_maze(const std::string& maze, locomotion::Walker walker) {
  return walker == locomotion::Walker::Ant || maze != "giant";
}

std::mutex g_custom_mu;
std::vector<pointmaze::MazeSpec> g_custom;

// The reference mazes, then the custom ones of this process.
std::vector<pointmaze::MazeSpec> all_mazes() {
  auto out = pointmaze::reference_mazes();
  std::lock_guard<std::mutex> lock(g_custom_mu);
  out.insert(out.end(), g_custom.begin(), g_custom.end());
  return out;
}

}  // namespace

void validate_observation(const ObservationConfig& cfg, const std::string& task, const std::string& file) {
  if (!cfg.pixels()) return;
  if (task.rfind("pointmaze-", 0) == 0 || task.rfind("antmaze-", 0) == 0 || task.rfind("humanoidmaze-", 0) == 0 ||
      task == "ant-xy" || task == "humanoid-xy")
    throw ConfigError(file + ": obs_mode: pixels needs a manipulation task (" + task + " has none)");
  if (cfg.cameras.empty()) throw ConfigError(file + ": cameras: list at least one camera (front, wrist)");
  for (size_t i = 0; i < cfg.cameras.size(); ++i) {
    const auto& c = cfg.cameras[i];
    if (c != "front" && c != "wrist") throw ConfigError(file + ": cameras: unknown camera '" + c + "' (front, wrist)");
    for (size_t j = 0; j < i; ++j)
      if (cfg.cameras[j] == c) throw ConfigError(file + ": cameras: '" + c + "' listed twice");
  }
}

void register_custom_maze(const MazeConfig& cfg, const std::string& where) {
  if (cfg.name.empty() && cfg.rows.empty() && cfg.tasks.empty()) return;
  const auto fail = [&](const std::string& key, const std::string& what) {
    throw ConfigError(where + ": maze." + key + ": " + what);
  };
  if (cfg.name.empty()) fail("name", "a custom maze needs a name");
  for (const auto& r : pointmaze::reference_mazes())
    if (r.name == cfg.name) fail("name", "'" + cfg.name + "' is a reference maze; pick another name");
  pointmaze::MazeSpec spec{cfg.name, cfg.rows, {}};
  try {
    pointmaze::Maze probe(cfg.name, cfg.rows);
    if (cfg.tasks.empty() || cfg.tasks.size() % 4 != 0)
      fail("tasks", "expected (start row, start col, goal row, goal col) quadruples, got " +
                        std::to_string(cfg.tasks.size()) + " numbers");
    for (size_t k = 0; k < cfg.tasks.size(); k += 4) {
      const pointmaze::Cell s{int(cfg.tasks[k]), int(cfg.tasks[k + 1])}, g{int(cfg.tasks[k + 2]), int(cfg.tasks[k + 3])};
      if (!probe.free(s.i, s.j) || !probe.free(g.i, g.j))
        fail("tasks", "task " + std::to_string(k / 4 + 1) + ": start and goal must be free cells");
      if (probe.bfs_distances(g)[size_t(s.i * probe.width() + s.j)] < 0)
        fail("tasks", "task " + std::to_string(k / 4 + 1) + ": the goal cannot be reached from the start");
      spec.tasks.push_back({s, g});
    }
  } catch (const std::invalid_argument& e) {
    fail("rows", e.what());
  }
  std::lock_guard<std::mutex> lock(g_custom_mu);
  for (const auto& c : g_custom)
    if (c.name == cfg.name) {
      if (c.rows != spec.rows || !(c.tasks.size() == spec.tasks.size())) fail("name", "registered twice, differently");
      return;
    }
  g_custom.push_back(std::move(spec));
}

std::vector<TaskInfo> registered_tasks() {
  std::vector<TaskInfo> out;
  for (const auto& spec : all_mazes())
    for (size_t k = 0; k < spec.tasks.size(); ++k) {
      const auto& [s, g] = spec.tasks[k];
      out.push_back({"pointmaze-" + spec.name + "-task" + std::to_string(k + 1),
                     "point maze " + spec.name + " (" + std::to_string(spec.rows.size()) + "x" +
                         std::to_string(spec.rows.front().size()) + "), cell (" + std::to_string(s.i) + "," +
                         std::to_string(s.j) + ") -> (" + std::to_string(g.i) + "," + std::to_string(g.j) + ")"});
    }
  for (const auto walker : {locomotion::Walker::Ant, locomotion::Walker::Humanoid})
    for (const auto& spec : pointmaze::reference_mazes()) {
      if (!has_walker_maze(spec.name, walker)) continue;
      const std::string robot = walker == locomotion::Walker::Ant ? "ant" : "humanoid";
      for (size_t k = 0; k < spec.tasks.size(); ++k)
        out.push_back({robot + "maze-" + spec.name + "-task" + std::to_string(k + 1),
                       "OGBench's " + robot + " in the " + spec.name + " maze, the point maze's task " + std::to_string(k + 1)});
    }
  for (const auto& t : manip::manip_tasks()) out.push_back({t.name, t.description});
  out.push_back({"ant-xy", "OGBench's ant walking toward a direction redrawn every 100 steps (the walking expert's training task)"});
  out.push_back({"humanoid-xy", "OGBench's humanoid standing and walking toward a direction redrawn every 200 steps (its expert's training task)"});
  return out;
}

std::unique_ptr<Env> make_task(const std::string& name) {
  if (auto env = manip::make_manip_task(name)) return env;
  if (name == "ant-xy") return std::make_unique<locomotion::WalkerXYEnv>(locomotion::Walker::Ant);
  if (name == "humanoid-xy") return std::make_unique<locomotion::WalkerXYEnv>(locomotion::Walker::Humanoid);
  for (const auto walker : {locomotion::Walker::Ant, locomotion::Walker::Humanoid}) {
    const std::string prefix = walker == locomotion::Walker::Ant ? "antmaze-" : "humanoidmaze-";
    if (name.rfind(prefix, 0) != 0) continue;
    for (const auto& spec : pointmaze::reference_mazes())
      for (size_t k = 0; k < spec.tasks.size(); ++k) {
        if (!has_walker_maze(spec.name, walker) || name != prefix + spec.name + "-task" + std::to_string(k + 1)) continue;
        return std::make_unique<locomotion::LocoMazeEnv>(name, walker, compiled_maze(spec).maze,
                                                         compiled_locomaze(spec, walker), spec.tasks[k].first,
                                                         spec.tasks[k].second);
      }
  }
  for (const auto& spec : all_mazes())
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
