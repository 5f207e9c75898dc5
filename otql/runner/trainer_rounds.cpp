// Trainer: the rounds protocol, simulated (rollouts of the task) and external (episodes from a
// robot through an EpisodeSource), and the rounds' episodes saved as a dataset (trainer.h).
#include "otql/runner/trainer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "otql/core/errors.h"
#include "otql/data/dataset.h"
#include "envs/manip/manip_env.h"

namespace fs = std::filesystem;

namespace otql {

void Trainer::rounds_phase(int64_t offline_steps) {
  const auto& ro = rc_.rounds;
  for (;;) {
    stop_if_signalled();
    const int64_t rounds_done = (st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round;
    if (st_.step < offline_steps + rounds_done * ro.steps_per_round && buffer_->online_size() > 0) {
      step_once();
    } else if (st_.episodes < ro.total_episodes) {
      RolloutOptions o;
      o.episodes = std::min(ro.episodes_per_round, ro.total_episodes - st_.episodes);
      o.num_envs = rc_.online.num_envs;
      o.horizon = rc_.horizon;
      o.seed = uint64_t(cfg_.runtime.seed) * 7919 + 104729 + uint64_t(rounds_done);
      o.threads = torch::get_num_threads();
      o.pixels = cfg_.observation.spec();  // pixel runs: the agent sees the frames, the buffer keeps them
      const auto r = rollout_episodes(*agent_, cfg_.task, o, device_, buffer_.get());
      st_.episodes += o.episodes;
      st_.env_steps += int64_t(std::llround(r.mean_length * double(o.episodes)));
      st_.train_successes += int64_t(std::llround(r.success_rate * double(o.episodes)));
      spdlog::info("round {}: {} episodes, success {:.2f}; {} episodes, {} transitions collected", rounds_done + 1,
                   o.episodes, r.success_rate, st_.episodes, buffer_->online_size());
    } else {
      break;
    }
  }
}

// rounds.source: external. Before each round the current policy is checkpointed and served
// as version <rounds done> (so a restarted run serves the same policy under the same version);
// then the round's episodes are read from the source in arrival order, however long they take.
// A run resumed mid-round re-reads that round's episodes from the store (the checkpoint holds
// the buffer as it was before the round).
void Trainer::external_rounds_phase(int64_t offline_steps) {
  const auto& ro = rc_.rounds;
  for (;;) {
    stop_if_signalled();  // between steps and rounds (not while a round's episodes are awaited)
    const int64_t rounds_done = (st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round;
    if (st_.step < offline_steps + rounds_done * ro.steps_per_round && buffer_->online_size() > 0) {
      step_once();
      continue;
    }
    if (st_.episodes >= ro.total_episodes) break;
    checkpoint_now();
    const auto version = uint64_t(rounds_done);
    source_->publish(*agent_, cfg_, version);
    spdlog::info("round {}: serving policy version {} (step {}); waiting for {} episodes", rounds_done + 1, version,
                 st_.step, std::min(ro.episodes_per_round, ro.total_episodes - st_.episodes));
    const int64_t n = std::min(ro.episodes_per_round, ro.total_episodes - st_.episodes);
    int64_t successes = 0, demos = 0, steps = 0, stale = 0;
    for (int64_t i = 0; i < n; ++i) {
      const auto ep = source_->wait_episode(st_.episodes + i);
      const auto& d = ep.data;
      // Pixel runs: the frames of each transition, camera after camera, as the buffer keeps them.
      const int64_t ib = buffer_->image_bytes();
      const size_t cams = d.images.size(), frame = cams ? size_t(ib) / cams : 0;
      if (ib > 0 && (cams != cfg_.observation.cameras.size() || frame * cams != size_t(ib) ||
                     d.images[0].size() != frame * size_t(d.n)))
        throw std::invalid_argument("rounds.source: external: episode " + std::to_string(st_.episodes + i) +
                                    " has no frames of this run's cameras");
      std::vector<uint8_t> img(static_cast<size_t>(ib)), next_img(static_cast<size_t>(ib));
      bool success = false;
      for (int64_t t = 0; t < d.n; ++t) {
        for (size_t k = 0; k < cams && ib > 0; ++k) {
          std::copy_n(d.images[k].begin() + long(size_t(t) * frame), frame, img.begin() + long(k * frame));
          std::copy_n(d.next_images[k].begin() + long(size_t(t) * frame), frame, next_img.begin() + long(k * frame));
        }
        buffer_->add_online(d.observations.data() + t * d.obs_dim, d.actions.data() + t * d.act_dim,
                            d.rewards[size_t(t)], d.next_observations.data() + t * d.obs_dim,
                            d.terminals[size_t(t)] != 0, t == d.n - 1, ib > 0 ? img.data() : nullptr,
                            ib > 0 ? next_img.data() : nullptr);
        success = success || d.terminals[size_t(t)] != 0;
      }
      successes += success, demos += ep.demo, steps += d.n;
      stale += !ep.demo && ep.policy_version != version;
    }
    st_.episodes += n;
    st_.env_steps += steps;
    st_.train_successes += successes;
    const double rate = double(successes) / double(n);
    spdlog::info("round {}: {} episodes ({} demos), success {:.2f}; {} episodes, {} transitions", rounds_done + 1, n,
                 demos, rate, st_.episodes, buffer_->online_size());
    if (stale) spdlog::warn("round {}: {} episodes report a policy version other than {}", rounds_done + 1, stale, version);
    const std::string csv_path = run_dir_.file("rounds.csv");
    const bool fresh = !fs::exists(csv_path);
    std::ofstream csv(csv_path, std::ios::app);
    if (fresh) csv << "round,first_episode,episodes,demos,successes,success_rate,served_version,other_version_episodes,step\n";
    csv << rounds_done + 1 << "," << st_.episodes - n << "," << n << "," << demos << "," << successes << "," << rate
        << "," << version << "," << stale << "," << st_.step << "\n";
    csv.flush();
    if (!csv) throw IoError(csv_path + ": round " + std::to_string(rounds_done + 1) + " could not be recorded (disk full?)");
  }
  checkpoint_now();
  source_->publish(*agent_, cfg_, uint64_t((st_.episodes + ro.episodes_per_round - 1) / ro.episodes_per_round));
}

// The rounds' episodes as a dataset (frames included) for a later stage's dataset.extra_paths.
void Trainer::save_rollouts() {
  auto d = buffer_->online_data(cfg_.observation.pixels() ? cfg_.observation.image_size : 0, cfg_.observation.cameras);
  d.task = cfg_.task, d.generator = "otql train rounds (runner.rounds.save_rollouts)", d.seed = cfg_.runtime.seed;
  if (const auto* me = dynamic_cast<const manip::ManipEnv*>(env_.get())) d.instruction = me->instruction();
  const auto& path = rc_.rounds.save_rollouts;
  if (auto dir = fs::path(path).parent_path(); !dir.empty()) fs::create_directories(dir);
  write_dataset(path, d);
  spdlog::info("wrote the {} collected transitions ({} episodes) to {}", d.n, st_.episodes, path);
}

}  // namespace otql
