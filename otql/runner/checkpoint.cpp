#include "otql/runner/checkpoint.h"

#include "otql/core/files.h"

#include <unistd.h>

#include <spdlog/spdlog.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <fstream>
#include <sstream>

#include "otql/core/errors.h"

#include <limits>

#include "otql/core/archive.h"

namespace fs = std::filesystem;

namespace otql {

namespace {

torch::Tensor eval_row_tensor(const EvalRow& e) {
  const auto& r = e.r;
  return torch::tensor({double(e.step), double(e.env_steps), double(e.episodes), r.success_rate, r.mean_return,
                        r.mean_length, r.nfe_per_action, r.ms_per_chunk, double(r.unstable), r.mean_progress},
                       torch::kDouble);
}

EvalRow eval_row_from(const torch::Tensor& t) {
  const double* p = t.data_ptr<double>();
  EvalRow e;
  e.step = int64_t(p[0]), e.env_steps = int64_t(p[1]), e.episodes = int64_t(p[2]);
  e.r = {p[3], p[4], p[5], p[6], p[7], int64_t(p[8])};
  // Checkpoints written before mean_progress existed hold 9 values.
  e.r.mean_progress = t.numel() > 9 ? p[9] : std::numeric_limits<double>::quiet_NaN();
  return e;
}

void write_state(torch::serialize::OutputArchive& out, const TrainState& s, const torch::Device& device) {
  out.write("counters", torch::tensor({s.step, s.env_steps, s.episodes, s.train_successes, s.acc_n}, torch::kLong));
  out.write("wall_s", torch::tensor({s.wall_s}, torch::kDouble));
  std::vector<double> acc;
  std::string names;
  for (const auto& [k, v] : s.acc) acc.push_back(v), names += k + "\n";
  out.write("acc", torch::tensor(acc, torch::kDouble));
  out.write("acc_names", c10::IValue(names));
  if (s.best) out.write("best", eval_row_tensor(*s.best));
  if (s.last) out.write("last", eval_row_tensor(*s.last));
  for (const auto& d : random_devices(device)) {
    auto gen = at::globalContext().defaultGenerator(d);
    std::lock_guard<std::mutex> lock(gen.mutex());
    out.write("rng_" + d.str(), gen.get_state());
  }
}

void read_state(torch::serialize::InputArchive& in, TrainState& s, const torch::Device& device) {
  const auto counters = read_tensor(in, "counters");
  const auto* c = counters.data_ptr<int64_t>();
  s.step = c[0], s.env_steps = c[1], s.episodes = c[2], s.train_successes = c[3], s.acc_n = c[4];
  s.wall_s = read_tensor(in, "wall_s").item<double>();
  c10::IValue names;
  in.read("acc_names", names);
  const auto acc = read_tensor(in, "acc");
  s.acc.clear();
  std::stringstream ss(names.toStringRef());
  int64_t k = 0;
  for (std::string name; std::getline(ss, name); ++k) s.acc.push_back({name, acc.data_ptr<double>()[k]});
  torch::Tensor best, last;
  if (in.try_read("best", best)) s.best = eval_row_from(best);
  if (in.try_read("last", last)) s.last = eval_row_from(last);
  for (const auto& d : random_devices(device)) {
    const auto t = read_tensor(in, "rng_" + d.str());
    auto gen = at::globalContext().defaultGenerator(d);
    std::lock_guard<std::mutex> lock(gen.mutex());
    gen.set_state(t);
  }
}

}  // namespace

void save_checkpoint(const std::string& path, Agent& agent, const TrainState* state, const ReplayBuffer* buffer,
                     const Collector* collector, const torch::Device& device) {
  torch::serialize::OutputArchive out;
  agent.model().save(out);
  int k = 0;
  for (auto* opt : agent.optimizers()) {
    torch::serialize::OutputArchive o;
    opt->save(o);
    out.write("optimizer" + std::to_string(k++), o);
  }
  if (state) {
    torch::serialize::OutputArchive o;
    write_state(o, *state, device);
    out.write("runner", o);
  }
  if (buffer) {
    torch::serialize::OutputArchive o;
    buffer->save_online(o);
    out.write("online_buffer", o);
  }
  if (collector) {
    torch::serialize::OutputArchive o;
    collector->save(o);
    out.write("collector", o);
  }
  // Serialized in memory, then written by us: LibTorch's file writer throws from a destructor
  // on a full disk (std::terminate, a stray .tmp), ours reports and cleans up.
  std::ostringstream bytes_out;
  out.save_to(bytes_out);
  const std::string bytes = seal_checkpoint(bytes_out.str());  // the checksum travels inside the file
  // The .crc32 side file (of the whole sealed file) stays for tools that read it; it goes next
  // to the file before the file takes its name (a kill in between leaves only an orphan .crc32).
  char line[64];
  std::snprintf(line, sizeof line, "%08x %lld\n", crc32_of_bytes(bytes), static_cast<long long>(bytes.size()));
  write_file_atomic(path + ".crc32", line);
  try {
    write_file_atomic(path, bytes);
  } catch (const IoError&) {
    std::remove((path + ".crc32").c_str());
    throw;
  }
}

namespace {

std::string shape_str(c10::IntArrayRef s) {
  std::string out = "[";
  for (size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
  return out + "]";
}

// Every parameter and buffer of `m` must be in the archive with the same shape, and the archive
// must hold nothing else: a checkpoint of another configuration is refused naming the first
// tensor that differs (LibTorch would load mismatched shapes silently).
void check_shapes(const torch::nn::Module& m, torch::serialize::InputArchive& in, const std::string& prefix) {
  std::set<std::string> known;
  const auto check = [&](const std::string& name, const torch::Tensor& mine, bool buffer) {
    known.insert(name);
    torch::Tensor theirs;
    if (!in.try_read(name, theirs, buffer))
      throw std::invalid_argument(prefix + name + ": missing in the checkpoint (another agent or configuration?)");
    if (theirs.sizes() != mine.sizes())
      throw std::invalid_argument(prefix + name + ": shape " + shape_str(theirs.sizes()) + " in the checkpoint, " +
                                  shape_str(mine.sizes()) + " in this run (another configuration?)");
  };
  for (const auto& p : m.named_parameters(false)) check(p.key(), p.value(), false);
  for (const auto& b : m.named_buffers(false)) check(b.key(), b.value(), true);
  for (const auto& c : m.named_children()) {
    known.insert(c.key());
    torch::serialize::InputArchive sub;
    if (!in.try_read(c.key(), sub))
      throw std::invalid_argument(prefix + c.key() + ": missing in the checkpoint (another agent or configuration?)");
    check_shapes(*c.value(), sub, prefix + c.key() + ".");
  }
  // The top level also holds the optimizers and the runner's parts next to the model's.
  const auto runner_part = [&](const std::string& k) {
    return prefix.empty() && (k.rfind("optimizer", 0) == 0 || k == "runner" || k == "online_buffer" || k == "collector");
  };
  for (const auto& k : in.keys())
    if (!known.count(k) && !runner_part(k))
      throw std::invalid_argument(prefix + k + ": in the checkpoint but not in this run's model (another configuration?)");
}

}  // namespace

void load_checkpoint(const std::string& path, Agent& agent, TrainState* state, ReplayBuffer* buffer,
                     Collector* collector, const torch::Device& device) {
  if (!fs::exists(path)) throw std::invalid_argument(path + ": checkpoint not found");
  require_regular_file(path, "checkpoint");
  // Verified (the file's own trailer, or an older file's .crc32) before any parser sees the
  // bytes: a damaged checkpoint must never reach LibTorch's archive reader (bit flips crashed it).
  bool unverified = false;
  std::istringstream archive(unseal_checkpoint(path, &unverified));
  if (unverified) spdlog::warn("{}: no checksum (neither its own trailer nor a .crc32 next to it): loading it unverified", path);
  try {
    torch::serialize::InputArchive in;
    in.load_from(archive, device);
    check_shapes(agent.model(), in, "");
    agent.model().load(in);
    int k = 0;
    for (auto* opt : agent.optimizers()) {
      torch::serialize::InputArchive o;
      if (in.try_read("optimizer" + std::to_string(k++), o)) opt->load(o);
    }
    const auto part = [&](const char* key, auto&& body) {
      torch::serialize::InputArchive o;
      if (!in.try_read(key, o)) throw std::invalid_argument(std::string("no '") + key + "' part (not a resumable checkpoint)");
      body(o);
    };
    if (state) part("runner", [&](auto& o) { read_state(o, *state, device); });
    if (buffer) part("online_buffer", [&](auto& o) { buffer->load_online(o); });
    if (collector) part("collector", [&](auto& o) { collector->load(o); });
  } catch (const c10::Error& e) {
    throw std::invalid_argument(path + ": cannot load checkpoint into this agent: " + e.what_without_backtrace());
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(path + ": " + e.what());
  }
}

std::string last_checkpoint(const std::string& run_dir) {
  std::ifstream last(run_dir + "/checkpoints/last");
  std::string name;
  if (!last || !std::getline(last, name) || name.empty())
    throw std::invalid_argument(run_dir + ": no checkpoint to resume from (checkpoints/last is missing: the run was "
                                "stopped before its first checkpoint, or never started); start it again with --overwrite");
  return run_dir + "/checkpoints/" + name;
}

}  // namespace otql
