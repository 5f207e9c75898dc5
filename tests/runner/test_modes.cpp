// Runner modes (online, offline_to_online, rounds) and resuming from a checkpoint.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <random>
#include <iterator>
#include <sstream>

#include "envs/pointmaze/collect.h"
#include "otql/data/dataset.h"
#include "otql/core/run_dir.h"
#include "otql/runner/checkpoint.h"
#include "otql/runner/train.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {

const fs::path kDir = fs::temp_directory_path() / "otql_modes";

std::string dataset() {
  const auto path = (kDir / "data.h5").string();
  if (!fs::exists(path)) {
    fs::create_directories(kDir);
    write_dataset(path, pointmaze::collect_navigate("pointmaze-medium-task3", {4, 200, 0.5, 1}));
  }
  return path;
}

std::vector<std::string> tiny(const std::string& mode) {
  return {"task=pointmaze-medium-task3", "agent.name=otql", "agent.flow.hidden=[16]",
          "agent.critic.hidden=[16]", "runner.batch=16", "runner.horizon=4", "runner.eval_episodes=2",
          "runner.log_every=5", "runner.mode=" + mode};
}

TrainState train(const std::string& name, const std::vector<std::string>& overrides, bool resume = false) {
  torch::manual_seed(0);
  const auto out = (kDir / name).string();
  const auto cfg = resume ? load_config<TrainConfig>(out + "/config.yaml", {}) : load_config<TrainConfig>("", overrides);
  if (!resume) fs::remove_all(out);
  {
    RunDir rd({out, name, false, resume}, dump_config(cfg));
    run_training(cfg, torch::kCPU, rd, resume);
  }
  TrainConfig back;
  auto agent = load_run_agent(out, "", back, torch::kCPU);
  TrainState st;
  load_checkpoint(last_checkpoint(out), *agent, &st, nullptr, nullptr, torch::kCPU);
  return st;
}

// A CSV's rows without the columns that measure time.
std::vector<std::string> rows_without_timing(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> rows, header;
  std::string line;
  std::getline(in, line);
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::string kept, v;
    for (size_t k = 0; std::getline(ls, v, ','); ++k)
      if (header[k] != "wall_time_s" && header[k] != "steps_per_s" && header[k] != "ms_per_chunk") kept += v + ",";
    rows.push_back(kept);
  }
  return rows;
}

}  // namespace

TEST_CASE("online mode warms up with the base policy, then collects and trains", "[runner]") {
  auto o = tiny("online");
  o.insert(o.end(), {"runner.online.env_steps=1600", "runner.online.warmup_steps=1000", "runner.online.utd=1",
                     "runner.eval_every=100000", "runner.checkpoint_every=100000"});
  const auto st = train("online", o);
  CHECK(st.env_steps >= 1600);
  CHECK(st.episodes >= 1);  // 1000-step episodes reach the buffer whole
  // One update per chunk after the warm-up: at most (1600 − 1000) / 4 + 1 chunks.
  CHECK(st.step > 0);
  CHECK(st.step <= 151);
  CHECK(st.last.has_value());
}

TEST_CASE("offline_to_online trains on the dataset first and keeps the step counter", "[runner]") {
  auto o = tiny("offline_to_online");
  o.insert(o.end(), {"dataset.path=" + dataset(), "runner.steps=10", "runner.online.env_steps=40",
                     "runner.online.warmup_steps=0", "runner.online.num_envs=2", "runner.online.utd=2",
                     "runner.eval_every=100000", "runner.checkpoint_every=100000"});
  const auto st = train("o2o", o);
  CHECK(st.env_steps >= 40);
  // 10 offline steps, then 2 updates per chunk for 2 envs: 5 iterations of 8 env steps.
  CHECK(st.step == 10 + 5 * 2 * 2);
}

TEST_CASE("rounds mode alternates episode collection and training", "[runner]") {
  auto o = tiny("rounds");
  o.insert(o.end(), {"runner.steps=0", "runner.rounds.episodes_per_round=2", "runner.rounds.steps_per_round=5",
                     "runner.rounds.total_episodes=3", "runner.online.num_envs=2", "runner.eval_every=100000",
                     "runner.checkpoint_every=100000"});
  const auto st = train("rounds", o);
  CHECK(st.episodes == 3);
  CHECK(st.step == 2 * 5);  // two rounds (2 + 1 episodes), 5 steps after each
  CHECK(st.env_steps > 0);
}

TEST_CASE("a run resumed from a middle checkpoint ends like the uninterrupted run", "[runner]") {
  auto o = tiny("offline_to_online");
  o.insert(o.end(), {"dataset.path=" + dataset(), "runner.steps=20", "runner.online.env_steps=1200",
                     "runner.online.warmup_steps=0", "runner.online.num_envs=2", "runner.eval_every=10",
                     "runner.checkpoint_every=30"});
  const auto full = train("full", o);
  // The killed run: a copy of the directory as it was at the checkpoint of step 30.
  const auto cut = kDir / "cut";
  fs::remove_all(cut);
  fs::copy(kDir / "full", cut, fs::copy_options::recursive);
  for (const auto& f : fs::directory_iterator(cut / "checkpoints"))
    if (f.path().filename().string().rfind("step_30.pt", 0) != 0) fs::remove(f.path());  // keeps its .crc32
  std::ofstream(cut / "checkpoints" / "last") << "step_30.pt\n";
  fs::remove(cut / "summary.json");
  const auto resumed = train("cut", {}, true);
  CHECK(resumed.step == full.step);
  CHECK(resumed.env_steps == full.env_steps);
  CHECK(resumed.episodes == full.episodes);
  const auto a = rows_without_timing((kDir / "full" / "eval.csv").string());
  const auto b = rows_without_timing((cut / "eval.csv").string());
  CHECK(a.size() > 3);
  CHECK(a == b);
  CHECK(rows_without_timing((kDir / "full" / "metrics.csv").string()) ==
        rows_without_timing((cut / "metrics.csv").string()));

  // A run started before eval.csv had its progress column is resumed by this binary: the file
  // keeps its columns (every row as wide as its header), and a checkpoint's 9-value eval rows load.
  const auto old = kDir / "old_columns";
  fs::remove_all(old);
  fs::copy(cut, old, fs::copy_options::recursive);
  {
    std::ifstream in(old / "eval.csv");
    std::string l, out;
    while (std::getline(in, l)) {
      const auto k = l.rfind(',');
      l = l.substr(0, k);  // drop the last field (progress)
      const auto step = l.substr(0, l.find(','));
      if (step == "step" || std::stoll(step) <= 30) out += l + "\n";
    }
    in.close();
    std::ofstream(old / "eval.csv") << out;
  }
  for (const auto& f : fs::directory_iterator(old / "checkpoints"))
    if (f.path().filename().string().rfind("step_30.pt", 0) != 0) fs::remove(f.path());
  std::ofstream(old / "checkpoints" / "last") << "step_30.pt\n";
  fs::remove(old / "summary.json");
  train("old_columns", {}, true);
  std::ifstream in(old / "eval.csv");
  std::string header, row;
  std::getline(in, header);
  CHECK(header.find("progress") == std::string::npos);
  int rows = 0;
  while (std::getline(in, row)) {
    ++rows;
    CHECK(std::count(row.begin(), row.end(), ',') == std::count(header.begin(), header.end(), ','));
  }
  CHECK(rows == int(a.size()));
}

TEST_CASE("damaged or foreign checkpoints are refused before LibTorch parses them, naming what differs",
          "[runner][hostile]") {
  auto o = tiny("offline");
  o.insert(o.end(), {"dataset.path=" + dataset(), "runner.steps=10", "runner.eval_every=10", "runner.checkpoint_every=10"});
  train("ckpt_a", o);
  const auto ckpt = last_checkpoint((kDir / "ckpt_a").string());
  REQUIRE(fs::exists(ckpt + ".crc32"));
  TrainConfig cfg;
  auto agent = load_run_agent((kDir / "ckpt_a").string(), "", cfg, torch::kCPU);  // verified, loads
  // Bit flips anywhere: the checksum refuses the file before any parser reads it.
  std::string bytes;
  {
    std::ifstream in(ckpt, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const auto flipped = (kDir / "flipped.pt").string();
  std::string bad = bytes;
  for (int k = 0; k < 10; ++k) bad[bad.size() / 3 + size_t(k) * 97] ^= char(1 << (k % 8));
  std::ofstream(flipped, std::ios::binary) << bad;
  fs::copy_file(ckpt + ".crc32", flipped + ".crc32", fs::copy_options::overwrite_existing);
  CHECK_THROWS_WITH(load_checkpoint(flipped, *agent, nullptr, nullptr, nullptr, torch::kCPU),
                    Catch::Contains("damaged checkpoint"));
  std::ofstream(flipped, std::ios::binary) << bytes.substr(0, bytes.size() / 2);  // truncated
  CHECK_THROWS_WITH(load_checkpoint(flipped, *agent, nullptr, nullptr, nullptr, torch::kCPU),
                    Catch::Contains("damaged checkpoint"));
  // Fuzz: 200 random mutations (bit flips, byte overwrites, truncations, insertions), each
  // refused by the checksum before LibTorch's parser sees it (that parser crashed on flips).
  std::mt19937_64 rng(77);
  for (int c = 0; c < 200; ++c) {
    std::string m = bytes;
    std::uniform_int_distribution<size_t> at(0, m.size() - 1);
    switch (c % 4) {
      case 0: m[at(rng)] ^= char(1 << (rng() % 8)); break;
      case 1: for (int k = 0; k < 8; ++k) m[at(rng)] = char(rng()); break;
      case 2: m.resize(at(rng)); break;
      default: m.insert(at(rng), std::string(1 + rng() % 64, char(rng())));
    }
    std::ofstream(flipped, std::ios::binary | std::ios::trunc) << m;
    INFO("mutation " << c);
    CHECK_THROWS_WITH(load_checkpoint(flipped, *agent, nullptr, nullptr, nullptr, torch::kCPU),
                      Catch::Contains("damaged checkpoint"));
  }
  std::ofstream(flipped, std::ios::binary | std::ios::trunc) << bytes;  // intact again: loads
  CHECK_NOTHROW(load_checkpoint(flipped, *agent, nullptr, nullptr, nullptr, torch::kCPU));
  // The checksum travels inside the file: a copy without its .crc32 verifies alone, and the same
  // copy with 4 KiB zeroed in the middle is refused (it used to load and evaluate, exit 0).
  fs::remove(flipped + ".crc32");
  CHECK_NOTHROW(load_checkpoint(flipped, *agent, nullptr, nullptr, nullptr, torch::kCPU));
  {
    std::string zeroed = bytes;
    std::fill(zeroed.begin() + long(zeroed.size() / 2), zeroed.begin() + long(zeroed.size() / 2 + 4096), '\0');
    std::ofstream(flipped, std::ios::binary | std::ios::trunc) << zeroed;
  }
  CHECK_THROWS_WITH(load_checkpoint(flipped, *agent, nullptr, nullptr, nullptr, torch::kCPU),
                    Catch::Contains("damaged checkpoint") && Catch::Contains("trailer"));
  CHECK(bytes.compare(bytes.size() - 24, 8, "OTQLCKPT") == 0);  // sealed as files.h says
  // A checkpoint of another configuration names the first mismatching tensor: run_a's
  // checkpoint loaded into the agent of a run trained with `change`.
  const auto load_into = [&](const std::string& name, const std::string& change) {
    auto other = o;
    other.push_back(change);
    train(name, other);
    TrainConfig cfg_other;
    auto agent_other = load_run_agent((kDir / name).string(), "", cfg_other, torch::kCPU);
    load_checkpoint(ckpt, *agent_other, nullptr, nullptr, nullptr, torch::kCPU);
  };
  CHECK_THROWS_WITH(load_into("ckpt_b", "agent.flow.hidden=[32]"),  // [16] vs [32] hidden units
                    Catch::Contains("shape [16") && Catch::Contains("[32") && Catch::Contains("in this run"));
  CHECK_THROWS_WITH(load_into("ckpt_c", "agent.critic.num_critics=3"), Catch::Contains("in this run"));
}

TEST_CASE("the online buffer survives a save and load", "[buffer]") {
  ReplayBufferOptions bo;
  bo.horizon = 2, bo.online_capacity = 5;
  ReplayBuffer a(2, 1, bo), b(2, 1, bo);
  for (int t = 0; t < 7; ++t) {  // wraps the ring
    const float o[2] = {float(t), 1}, n[2] = {float(t + 1), 1}, act[1] = {0.1f * float(t)};
    a.add_online(o, act, float(-t), n, false, t == 3);
  }
  torch::serialize::OutputArchive out;
  a.save_online(out);
  std::stringstream ss;
  out.save_to(ss);
  torch::serialize::InputArchive in;
  in.load_from(ss);
  b.load_online(in);
  REQUIRE(b.online_size() == 5);
  for (int64_t i = 0; i < 5; ++i) {
    float oa[2], ob[2], aa[2], ab[2], na[2], nb[2], ra, rb, da, db, ba, bb, va[2], vb[2];
    a.gather(i, oa, aa, ra, na, da, ba, va);
    b.gather(i, ob, ab, rb, nb, db, bb, vb);
    CHECK(oa[0] == ob[0]);
    CHECK(aa[1] == ab[1]);
    CHECK(ra == rb);
    CHECK(va[1] == vb[1]);
  }
  ReplayBufferOptions other = bo;
  other.online_capacity = 6;
  ReplayBuffer c(2, 1, other);
  torch::serialize::InputArchive in2;
  std::stringstream ss2;
  out.save_to(ss2);
  in2.load_from(ss2);
  CHECK_THROWS_WITH(c.load_online(in2), Catch::Contains("capacity"));
}

TEST_CASE("evaluations draw fresh starts per step, and a checkpoint re-evaluates to training's figures", "[runner]") {
  TrainConfig cfg = load_config<TrainConfig>("", {"seed=3"});
  REQUIRE(cfg.runner.eval_starts == "fresh");
  CHECK(eval_seed(cfg, 10) != eval_seed(cfg, 20));
  CHECK(eval_seed(cfg, 10) == eval_seed(cfg, 10));
  TrainConfig other = load_config<TrainConfig>("", {"seed=4"});
  CHECK(eval_seed(other, 10) != eval_seed(cfg, 10));
  TrainConfig fixed = load_config<TrainConfig>("", {"seed=3", "runner.eval_starts=fixed"});
  CHECK(eval_seed(fixed, 10) == 4);
  CHECK(eval_seed(fixed, 20) == 4);

  // A run file from before runner.eval_starts existed keeps its fixed starts; a new one says.
  fs::create_directories(kDir);
  const auto old_file = (kDir / "old_config.yaml").string(), new_file = (kDir / "new_config.yaml").string();
  std::ofstream(old_file) << "task: pointmaze-medium-task3\nrunner:\n  steps: 5\n";
  std::ofstream(new_file) << "task: pointmaze-medium-task3\nrunner:\n  steps: 5\n  eval_starts: fresh\n";
  TrainConfig old_cfg = load_config<TrainConfig>(old_file, {}), new_cfg = load_config<TrainConfig>(new_file, {});
  apply_run_file_defaults(old_cfg, old_file);
  apply_run_file_defaults(new_cfg, new_file);
  CHECK(old_cfg.runner.eval_starts == "fixed");
  CHECK(new_cfg.runner.eval_starts == "fresh");

  // The run's last evaluation (step 20) again from its checkpoint, as `otql eval` does.
  auto o = tiny("offline");
  o.insert(o.end(), {"dataset.path=" + dataset(), "runner.steps=20", "runner.eval_every=10",
                     "runner.checkpoint_every=10", "runner.eval_episodes=3"});
  train("fresh_eval", o);
  TrainConfig back;
  int64_t step = 0;
  auto agent = load_run_agent((kDir / "fresh_eval").string(), "", back, torch::kCPU, {}, &step);
  REQUIRE(step == 20);
  const auto r = evaluate(*agent, back.task, eval_options(back, eval_seed(back, step)), torch::kCPU);
  std::ifstream in(kDir / "fresh_eval" / "eval.csv");
  std::string header, row, last;
  std::getline(in, header);
  while (std::getline(in, row)) last = row;
  std::vector<std::string> names, values;
  for (std::stringstream hs(header); std::getline(hs, row, ',');) names.push_back(row);
  for (std::stringstream ls(last); std::getline(ls, row, ',');) values.push_back(row);
  const auto col = [&](const std::string& n) { return std::stod(values[size_t(std::find(names.begin(), names.end(), n) - names.begin())]); };
  CHECK(col("step") == 20);
  CHECK(col("mean_return") == Approx(r.mean_return).margin(1e-3));
  CHECK(col("mean_length") == Approx(r.mean_length).margin(1e-3));
}
