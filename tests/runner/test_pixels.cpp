// Pixel runs (obs_mode: pixels): frames travel as uint8 from the dataset and the envs through the
// replay buffer, the collector's checkpoints and the evaluation path to the agent, next to the
// state observations, and the config refuses what cannot work.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <sstream>

#include "otql/core/config.h"
#include "otql/data/replay_buffer.h"
#include "otql/runner/rollout.h"
#include "otql/runner/train.h"

using namespace otql;

namespace {

// Two cameras of 2×2 frames; every byte of frame t of camera c is 10·t + c (next frame: t + 1).
TransitionData pixel_toy(int64_t n) {
  TransitionData d;
  d.n = n, d.obs_dim = 1, d.act_dim = 1, d.image_size = 2, d.cameras = {"front", "wrist"};
  d.images.resize(2), d.next_images.resize(2);
  for (int64_t t = 0; t < n; ++t) {
    d.observations.push_back(float(t));
    d.actions.push_back(0.f);
    d.next_observations.push_back(float(t + 1));
    d.rewards.push_back(-1.f);
    d.terminals.push_back(0);
    d.timeouts.push_back(t == n - 1);
    for (int c = 0; c < 2; ++c)
      for (int k = 0; k < 12; ++k) {
        d.images[size_t(c)].push_back(uint8_t(10 * t + c));
        d.next_images[size_t(c)].push_back(uint8_t(10 * (t + 1) + c));
      }
  }
  return d;
}

struct Frames {
  std::vector<uint8_t> image, next_image;
};
Frames frames_at(const ReplayBuffer& rb, int64_t i, int64_t H, int64_t od = 1) {
  float reward, discount, bootstrap;
  std::vector<float> obs(static_cast<size_t>(od)), next_obs(static_cast<size_t>(od));
  std::vector<float> act(size_t(H) * 8), valid(static_cast<size_t>(H));
  Frames f{std::vector<uint8_t>(size_t(rb.image_bytes())), std::vector<uint8_t>(size_t(rb.image_bytes()))};
  rb.gather(i, obs.data(), act.data(), reward, next_obs.data(), discount, bootstrap, valid.data(), f.image.data(),
            f.next_image.data());
  return f;
}

// Random chunks, and a record of the frames it was shown.
class FrameProbe : public Agent {
 public:
  FrameProbe(int64_t act_width) : width_(act_width) {}
  Metrics update(const ChunkBatch&) override { return {}; }
  torch::Tensor act(const torch::Tensor& obs) override {
    ++state_only_calls;
    return torch::rand({obs.size(0), width_}) * 2 - 1;
  }
  torch::Tensor act_with_images(const torch::Tensor& obs, const torch::Tensor& images) override {
    REQUIRE(images.dtype() == torch::kUInt8);
    REQUIRE(images.size(0) == obs.size(0));
    seen.push_back(images.clone());
    return torch::rand({obs.size(0), width_}) * 2 - 1;
  }
  int64_t nfe_per_chunk() const override { return 1; }
  torch::nn::Module& model() override { return module_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {}; }
  std::vector<torch::Tensor> seen;
  int state_only_calls = 0;

 private:
  int64_t width_;
  torch::nn::Module module_;
};

}  // namespace

TEST_CASE("the replay buffer keeps each transition's frames and the chunk's last successor frame", "[pixels]") {
  ReplayBufferOptions o;
  o.horizon = 3, o.online_capacity = 8, o.image_bytes = 2 * 2 * 2 * 3;
  ReplayBuffer rb(1, 1, o);
  rb.add_offline(pixel_toy(6));
  REQUIRE(rb.bytes_per_transition() == 4 * (2 + 1 + 1) + 2 + 2 * 24);
  const auto f0 = frames_at(rb, 0, 3);  // covers t = 0..2: successor frame of t = 2
  CHECK(f0.image[0] == 0);
  CHECK(f0.image[12] == 1);
  CHECK(f0.next_image[0] == 30);
  CHECK(f0.next_image[23] == 31);
  const auto f4 = frames_at(rb, 4, 3);  // t = 4, 5, the episode ends at 5
  CHECK(f4.image[0] == 40);
  CHECK(f4.next_image[0] == 60);

  // Sampled batches carry them as uint8 [B, image_bytes], consistent with obs.
  torch::manual_seed(0);
  const auto b = rb.sample(16);
  REQUIRE(b.images.sizes() == torch::IntArrayRef({16, 24}));
  REQUIRE(b.images.dtype() == torch::kUInt8);
  for (int64_t r = 0; r < 16; ++r)
    CHECK(int(b.images[r][0].item<uint8_t>()) == 10 * int(b.obs[r][0].item<float>()));

  // A dataset with other frames is refused.
  auto wrong = pixel_toy(3);
  wrong.cameras = {"front"}, wrong.images.resize(1), wrong.next_images.resize(1);
  CHECK_THROWS_WITH(rb.add_offline(wrong), Catch::Contains("do not match"));

  // Online frames survive a checkpoint round trip.
  std::vector<uint8_t> img(24, 7), next(24, 9);
  const float x = 1, a = 0;
  rb.add_online(&x, &a, -1.f, &x, false, false, img.data(), next.data());
  rb.add_online(&x, &a, -1.f, &x, false, true, next.data(), img.data());
  CHECK_THROWS(rb.add_online(&x, &a, -1.f, &x, false, true));  // frames are not optional here
  torch::serialize::OutputArchive out;
  rb.save_online(out);
  std::ostringstream bytes;
  out.save_to(bytes);
  ReplayBuffer back(1, 1, o);
  torch::serialize::InputArchive in;
  std::istringstream is(bytes.str());
  in.load_from(is);
  back.load_online(in);
  const auto g = frames_at(back, back.offline_size(), 3);
  CHECK(g.image[5] == 7);
  CHECK(g.next_image[5] == 7);  // the chunk (H = 3) ends with the second transition, whose successor frame is 7
  // …and a state-only run cannot load them.
  ReplayBufferOptions state = o;
  state.image_bytes = 0;
  ReplayBuffer other(1, 1, state);
  torch::serialize::InputArchive in2;
  std::istringstream is2(bytes.str());
  in2.load_from(is2);
  CHECK_THROWS_WITH(other.load_online(in2), Catch::Contains("differ"));
}

TEST_CASE("pixel rollouts show the agent the env's frames and record them in the buffer", "[pixels]") {
  torch::manual_seed(1);
  const PixelSpec px{16, {"front", "wrist"}};
  const int64_t ib = 2 * 16 * 16 * 3;
  RolloutOptions opt;
  opt.episodes = 2, opt.horizon = 5, opt.seed = 3, opt.pixels = px;
  FrameProbe agent(5 * 5);
  ReplayBufferOptions bo;
  bo.horizon = 1, bo.online_capacity = 1000, bo.image_bytes = ib;
  ReplayBuffer rb(28, 5, bo);  // cube-single: 19 robot + 9 cube values
  auto env = make_task("cube-single-task1");
  REQUIRE(env->observation_space().dim == 28);
  const auto r = rollout_episodes(agent, "cube-single-task1", opt, torch::kCPU, &rb);
  CHECK(agent.state_only_calls == 0);
  REQUIRE(!agent.seen.empty());
  CHECK(agent.seen.front().size(1) == ib);
  CHECK(rb.online_size() == int64_t(r.mean_length * 2));
  // The first frame shown is the reset's: the same as a fresh env renders for that seed.
  env->enable_pixels(16, px.cameras);
  std::vector<float> obs(28);
  env->reset(opt.seed * 100003, obs.data());
  std::vector<uint8_t> want(static_cast<size_t>(ib));
  env->write_image(want.data());
  const auto first = agent.seen.front()[0];
  CHECK(std::equal(want.begin(), want.end(), first.data_ptr<uint8_t>()));
  // Within an episode the successor frame of step t is the frame of step t + 1, and the
  // random actions move the robot, so the frames change.
  const auto f0 = frames_at(rb, 0, 1, 28), f1 = frames_at(rb, 1, 1, 28), f50 = frames_at(rb, 50, 1, 28);
  CHECK(f0.next_image == f1.image);
  CHECK(f0.image != f50.image);
}

TEST_CASE("a pixel collector resumes its unfinished episodes with their frames", "[pixels]") {
  const PixelSpec px{12, {"front"}};
  const int64_t ib = 12 * 12 * 3;
  ReplayBufferOptions bo;
  bo.horizon = 1, bo.online_capacity = 4000, bo.image_bytes = ib;
  // The 200 steps of one episode: states and frames, with or without a checkpoint after 150.
  const auto run = [&](bool checkpoint_midway) {
    torch::manual_seed(5);
    FrameProbe agent(5 * 5);
    ReplayBuffer rb(28, 5, bo);
    auto c = std::make_unique<Collector>("cube-single-task1", 1, 1, 11, px);
    for (int k = 0; k < 30; ++k) c->collect_chunk(agent, 5, rb, torch::kCPU);
    if (checkpoint_midway) {
      torch::serialize::OutputArchive out;
      c->save(out);
      std::ostringstream bytes;
      out.save_to(bytes);
      c = std::make_unique<Collector>("cube-single-task1", 1, 1, 999, px);
      torch::serialize::InputArchive in;
      std::istringstream is(bytes.str());
      in.load_from(is);
      c->load(in);
    }
    for (int k = 0; k < 20; ++k) c->collect_chunk(agent, 5, rb, torch::kCPU);  // the episode ends at 200 steps
    REQUIRE(rb.online_size() == 200);
    std::vector<uint8_t> frames;
    std::vector<float> states;
    for (int64_t t = 0; t < 200; ++t) {
      const auto f = frames_at(rb, t, 1, 28);
      frames.insert(frames.end(), f.image.begin(), f.image.end());
      std::vector<float> o(28), no(28), act(5), valid(1);
      float r, d, boot;
      rb.gather(t, o.data(), act.data(), r, no.data(), d, boot, valid.data());
      states.insert(states.end(), o.begin(), o.end());
    }
    return std::make_pair(states, frames);
  };
  const auto a = run(false), b = run(true);
  CHECK(a.first == b.first);
  CHECK(a.second == b.second);  // (a reset of mjData once moved the goal markers: 2 pixels differed)
}

TEST_CASE("pixel configs are refused where they cannot work", "[pixels][config]") {
  TrainConfig cfg;
  cfg.task = "pointmaze-medium-task1";
  cfg.observation.obs_mode = "pixels";
  cfg.runner.mode = "online";
  CHECK_THROWS_WITH(validate_train_config(cfg, "run.yaml"), Catch::Contains("run.yaml: obs_mode"));
  cfg.task = "cube-single-task1";
  cfg.observation.cameras = {"front", "side"};
  CHECK_THROWS_WITH(validate_train_config(cfg, "run.yaml"), Catch::Contains("cameras: unknown camera 'side'"));
  cfg.observation.cameras = {"front"};
  cfg.observation.image_size = 512;
  cfg.runner.online.capacity = 1000000000;
  CHECK_THROWS_WITH(validate_train_config(cfg, "run.yaml"), Catch::Contains("run.yaml: runner.online.capacity"));
  cfg.runner.online.capacity = 1000;
  CHECK_NOTHROW(validate_train_config(cfg, "run.yaml"));
}
