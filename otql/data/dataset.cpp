#include "otql/data/dataset.h"

#include <algorithm>
#include <cmath>

#include "otql/data/h5.h"
#include "otql/data/dataset_image.h"

#include <unistd.h>

namespace otql {

namespace {
// docs/datasets.md describes both. Format 1 wrote zero placeholder rewards/terminals in
// task-agnostic data and marked episode ends only in timeouts (terminals in demos), which readers
// written for OGBench (episode ends in `terminals`) took for one long trajectory.
constexpr const char* kVersion1 = "otql-dataset-1";
constexpr const char* kVersion2 = "otql-dataset-2";
}  // namespace

int64_t memory_budget() {
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
  return pages > 0 && page > 0 ? int64_t(pages) * int64_t(page) / 2 : (int64_t(8) << 30);
}

namespace {
void write_dataset_to(H5Writer& w, const std::string& path, const TransitionData& d);
}  // namespace

void append_data(TransitionData& into, const TransitionData& more) {
  if (into.n == 0 && into.observations.empty()) {
    into = more;
    return;
  }
  if (into.obs_dim != more.obs_dim || into.act_dim != more.act_dim || into.nq != more.nq || into.nv != more.nv ||
      into.cameras != more.cameras || into.image_size != more.image_size || into.rewards.empty() != more.rewards.empty())
    throw std::invalid_argument("append_data: the datasets' layouts differ (dimensions, cameras or rewards)");
  const auto cat = [](auto& a, const auto& b) { a.insert(a.end(), b.begin(), b.end()); };
  cat(into.observations, more.observations), cat(into.actions, more.actions), cat(into.rewards, more.rewards);
  cat(into.next_observations, more.next_observations), cat(into.qpos, more.qpos), cat(into.qvel, more.qvel);
  cat(into.terminals, more.terminals), cat(into.timeouts, more.timeouts), cat(into.episode_ends, more.episode_ends);
  for (size_t c = 0; c < into.images.size() && c < more.images.size(); ++c)
    cat(into.images[c], more.images[c]), cat(into.next_images[c], more.next_images[c]);
  into.n += more.n;
}

void write_dataset(const std::string& path, const TransitionData& d) {
  H5Writer w(path);
  write_dataset_to(w, path, d);
}

std::string dataset_image(const std::string& name, const TransitionData& d) {
  H5Writer w(name, true);
  write_dataset_to(w, name, d);
  return w.image();
}

namespace {
void write_dataset_to(H5Writer& w, const std::string& path, const TransitionData& d) {
  const bool task_labels = !d.rewards.empty() || !d.terminals.empty();
  const auto rows = [&](const char* key, size_t size) {
    if (size != size_t(d.n))
      throw H5Error(path + ": '" + key + "' has " + std::to_string(size) + " rows, expected " + std::to_string(d.n));
  };
  rows("episode_ends", d.episode_ends.size());
  rows("timeouts", d.timeouts.size());
  if (task_labels) rows("rewards", d.rewards.size()), rows("terminals", d.terminals.size());
  w.write("observations", d.observations, {d.n, d.obs_dim});
  w.write("actions", d.actions, {d.n, d.act_dim});
  w.write("next_observations", d.next_observations, {d.n, d.obs_dim});
  w.write("qpos", d.qpos, {d.n, d.nq});
  w.write("qvel", d.qvel, {d.n, d.nv});
  w.write_bool("episode_ends", d.episode_ends, {d.n});
  w.write_bool("timeouts", d.timeouts, {d.n});
  if (task_labels) {  // single-task data (demos): the task's own values, not placeholders
    w.write("rewards", d.rewards, {d.n});
    w.write_bool("terminals", d.terminals, {d.n});
  }
  w.attr("task", d.task);
  w.attr("generator", d.generator);
  w.attr("seed", d.seed);
  w.attr("version", std::string(kVersion2));
  if (!d.cameras.empty()) {
    const size_t frames = size_t(d.n) * size_t(d.image_size) * size_t(d.image_size) * 3;
    if (d.images.size() != d.cameras.size() || d.next_images.size() != d.cameras.size())
      throw H5Error(path + ": image data for " + std::to_string(d.cameras.size()) + " cameras expected");
    for (size_t c = 0; c < d.cameras.size(); ++c)
      if (d.cameras[c].empty() || d.cameras[c].find(',') != std::string::npos || d.images[c].size() != frames ||
          d.next_images[c].size() != frames)
        throw H5Error(path + ": camera '" + d.cameras[c] + "': bad name or frame count");
    std::string cams;
    for (const auto& c : d.cameras) cams += (cams.empty() ? "" : ",") + c;
    w.attr("cameras", cams);
    w.attr("image_size", d.image_size);
    const std::vector<int64_t> dims{d.n, d.image_size, d.image_size, 3};
    for (size_t c = 0; c < d.cameras.size(); ++c) {
      w.write_images("images/" + d.cameras[c], d.images[c], dims);
      w.write_images("next_images/" + d.cameras[c], d.next_images[c], dims);
    }
  }
  if (!d.instruction.empty()) w.attr("instruction", d.instruction);
  for (const auto& [k, v] : d.attributes) w.attr(k, v);
  w.close();
}
}  // namespace

namespace {
// Everything that can be checked without reading the data: keys, ranks, lengths, widths,
// types, declared sizes against the memory budget and the file, attributes, frame shapes.
// `format` is set to 1 or 2 (the attribute 'version'; a file without one is read as format 1).
TransitionData read_header(H5Reader& r, const std::string& path, int64_t expect_obs_dim, int64_t expect_act_dim,
                           bool with_images, int& format) {
  TransitionData d;
  const std::string version = r.attr_string("version");
  if (version.empty() || version == kVersion1)
    format = 1;
  else if (version == kVersion2)
    format = 2;
  else
    throw H5Error(path + ": attribute 'version' is '" + version + "': this build reads " + kVersion1 + " and " +
                  kVersion2);
  const auto require = [&](const std::string& key, size_t rank) {
    if (!r.has(key)) throw H5Error(path + ": missing dataset '" + key + "'");
    const auto dims = r.dims(key);
    if (dims.size() != rank)
      throw H5Error(path + ": dataset '" + key + "' has rank " + std::to_string(dims.size()) + ", expected " +
                    std::to_string(rank));
    return dims;
  };
  const auto obs = require("observations", 2);
  d.n = obs[0], d.obs_dim = obs[1];
  if (d.n == 0) throw H5Error(path + ": dataset 'observations' is empty");
  const auto check_len = [&](const std::string& key, const std::vector<int64_t>& dims, int64_t width) {
    if (dims[0] != d.n)
      throw H5Error(path + ": dataset '" + key + "' has " + std::to_string(dims[0]) + " rows, 'observations' has " +
                    std::to_string(d.n));
    if (width >= 0 && dims.size() > 1 && dims[1] != width)
      throw H5Error(path + ": dataset '" + key + "' has width " + std::to_string(dims[1]) + ", expected " +
                    std::to_string(width));
  };
  // Sizes and types before any allocation: float data stored as floats (an int8 observation
  // column is refused, not converted), flags as integers, every declared size within the memory
  // budget and, where stored uncompressed, backed by the file.
  const int64_t budget = memory_budget();
  for (const char* k : {"observations", "actions", "next_observations", "rewards", "qpos", "qvel"}) {
    if (!r.has(k)) continue;  // reported by require() below
    if (!r.is_float(k)) throw H5Error(path + ": dataset '" + std::string(k) + "' must be stored as floats");
    r.check_size(k, 4, budget);
  }
  for (const char* k : {"terminals", "timeouts", "episode_ends"}) {
    if (!r.has(k)) continue;
    if (!r.is_integer(k))
      throw H5Error(path + ": dataset '" + std::string(k) + "' must be stored as booleans or 0/1 integers");
    r.check_size(k, 1, budget);
  }
  const auto act = require("actions", 2);
  check_len("actions", act, -1);
  d.act_dim = act[1];
  check_len("next_observations", require("next_observations", 2), d.obs_dim);
  // Format 1 stores rewards/terminals everywhere; format 2 marks episode ends in episode_ends
  // and stores rewards/terminals only for single-task data, both or neither.
  std::vector<std::string> flags = {"timeouts"};
  if (format == 1) {
    flags.insert(flags.end(), {"rewards", "terminals"});
  } else {
    flags.push_back("episode_ends");
    if (r.has("rewards") != r.has("terminals"))
      throw H5Error(path + ": missing dataset '" + std::string(r.has("rewards") ? "terminals" : "rewards") +
                    "' (a format-2 file stores 'rewards' and 'terminals' together or not at all)");
    if (r.has("rewards")) flags.insert(flags.end(), {"rewards", "terminals"});
  }
  for (const auto& k : flags) check_len(k, require(k, 1), -1);
  const auto qp = require("qpos", 2), qv = require("qvel", 2);
  check_len("qpos", qp, -1);
  check_len("qvel", qv, -1);
  d.nq = qp[1], d.nv = qv[1];
  if (expect_obs_dim > 0 && d.obs_dim != expect_obs_dim)
    throw H5Error(path + ": dataset 'observations' has width " + std::to_string(d.obs_dim) + ", the task's is " +
                  std::to_string(expect_obs_dim));
  if (expect_act_dim > 0 && d.act_dim != expect_act_dim)
    throw H5Error(path + ": dataset 'actions' has width " + std::to_string(d.act_dim) + ", the task's is " +
                  std::to_string(expect_act_dim));
  d.task = r.attr_string("task");
  d.generator = r.attr_string("generator");
  d.instruction = r.attr_string("instruction");
  const std::string cams = r.attr_string("cameras");
  if (with_images && !cams.empty()) {
    for (size_t a = 0; a <= cams.size();) {
      const size_t b = std::min(cams.find(',', a), cams.size());
      d.cameras.push_back(cams.substr(a, b - a));
      a = b + 1;
    }
    for (const auto& c : d.cameras)
      for (const std::string prefix : {"images/", "next_images/"}) {
        const std::string key = prefix + c;
        const auto dims = require(key, 4);
        if (dims[0] != d.n || dims[1] != dims[2] || dims[3] != 3 || dims[1] < 1 || dims[1] > 1024)
          throw H5Error(path + ": dataset '" + key + "' has shape [" + std::to_string(dims[0]) + "," +
                        std::to_string(dims[1]) + "," + std::to_string(dims[2]) + "," + std::to_string(dims[3]) +
                        "], expected [" + std::to_string(d.n) + ",S,S,3]");
        if (d.image_size == 0) d.image_size = dims[1];
        if (dims[1] != d.image_size)
          throw H5Error(path + ": dataset '" + key + "' has frames of " + std::to_string(dims[1]) + " px, the others " +
                        std::to_string(d.image_size));
        r.check_size(key, 1, budget);
      }
  }
  return d;
}
}  // namespace

TransitionData probe_dataset(const std::string& path, int64_t expect_obs_dim, int64_t expect_act_dim,
                             bool with_images) {
  H5Reader r(path);
  int format = 0;
  return read_header(r, path, expect_obs_dim, expect_act_dim, with_images, format);
}

TransitionData read_dataset(const std::string& path, int64_t expect_obs_dim, int64_t expect_act_dim, bool with_images) {
  H5Reader r(path);
  int format = 0;
  TransitionData d = read_header(r, path, expect_obs_dim, expect_act_dim, with_images, format);
  for (const auto& c : d.cameras) {
    d.images.push_back(r.read_u8("images/" + c));
    d.next_images.push_back(r.read_u8("next_images/" + c));
  }
  const auto finite = [&](const std::string& key, const std::vector<float>& v) {
    for (size_t k = 0; k < v.size(); ++k)
      if (!std::isfinite(v[k]))
        throw H5Error(path + ": dataset '" + key + "' has a NaN/Inf value at flat index " + std::to_string(k));
  };
  const bool task_labels = format == 1 || r.has("rewards");
  d.observations = r.read_float("observations");
  d.actions = r.read_float("actions");
  if (task_labels) d.rewards = r.read_float("rewards");
  d.next_observations = r.read_float("next_observations");
  d.qpos = r.read_float("qpos");
  d.qvel = r.read_float("qvel");
  finite("observations", d.observations);
  finite("actions", d.actions);
  finite("rewards", d.rewards);
  finite("next_observations", d.next_observations);
  finite("qpos", d.qpos);
  finite("qvel", d.qvel);
  if (task_labels) d.terminals = r.read_bool("terminals");
  d.timeouts = r.read_bool("timeouts");
  if (format == 2) d.episode_ends = r.read_bool("episode_ends");
  // What can be checked about the content (README "Failure behaviour" lists what cannot).
  for (const auto& [key, v] : {std::pair<const char*, const std::vector<uint8_t>*>{"terminals", &d.terminals},
                               {"timeouts", &d.timeouts}, {"episode_ends", &d.episode_ends}})
    for (size_t t = 0; t < v->size(); ++t)
      if ((*v)[t] > 1)
        throw H5Error(path + ": dataset '" + key + "' has value " + std::to_string(int((*v)[t])) + " at row " +
                      std::to_string(t) + " (expected 0 or 1)");
  for (size_t k = 0; k < d.actions.size(); ++k)
    if (std::abs(d.actions[k]) > 1.0f + 1e-5f)
      throw H5Error(path + ": dataset 'actions' has " + std::to_string(d.actions[k]) + " at row " +
                    std::to_string(k / size_t(d.act_dim)) + ", column " + std::to_string(k % size_t(d.act_dim)) +
                    ": actions must be normalized to [-1, 1] (every task's action space)");
  if (format == 1) {
    // Format 1 ended an episode at a time limit or (demos) at the success step.
    d.episode_ends.resize(size_t(d.n));
    for (size_t t = 0; t < size_t(d.n); ++t) d.episode_ends[t] = d.timeouts[t] || d.terminals[t];
  } else {
    // Every time limit and terminal ends its episode, and the last row ends one.
    for (const auto& [key, v] : {std::pair<const char*, const std::vector<uint8_t>*>{"timeouts", &d.timeouts},
                                 {"terminals", &d.terminals}})
      for (size_t t = 0; t < v->size(); ++t)
        if ((*v)[t] && !d.episode_ends[t])
          throw H5Error(path + ": dataset '" + key + "' is set at row " + std::to_string(t) +
                        " where 'episode_ends' is not (it ends the episode)");
    if (!d.episode_ends.back())
      throw H5Error(path + ": dataset 'episode_ends' is not set at the last row (row " + std::to_string(d.n - 1) +
                    "): every episode must end");
  }
  // Inside an episode the next observation is the next row's.
  for (int64_t t = 0; t + 1 < d.n; ++t) {
    if (d.episode_ends[size_t(t)]) continue;
    const float* next = d.next_observations.data() + t * d.obs_dim;
    const float* obs = d.observations.data() + (t + 1) * d.obs_dim;
    if (!std::equal(next, next + d.obs_dim, obs))
      throw H5Error(path + ": row " + std::to_string(t) +
                    ": 'next_observations' differs from the next row's 'observations' inside an episode (no "
                    "episode end at that row): damaged data or missing episode flags");
  }
  return d;
}

void relabel_single_task(TransitionData& d, const std::function<double(const float*)>& reward,
                         const std::function<bool(const float*)>& success) {
  d.rewards.resize(size_t(d.n));
  d.terminals.resize(size_t(d.n));
  for (int64_t t = 0; t < d.n; ++t) {
    const float* o = d.observations.data() + t * d.obs_dim;
    d.rewards[size_t(t)] = float(reward(o));
    d.terminals[size_t(t)] = success(o) ? 1 : 0;
  }
}

}  // namespace otql
