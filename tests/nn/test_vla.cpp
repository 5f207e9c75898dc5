// VLA post-training (issue 16): the vision-language backbone (otql/nn/vla_backbone.h), its
// file formats and errors, and the VLA agent (agents/vla.h): frozen through SFT and OTQL
// steps, augmentation only in training, cached features equal to recomputed ones, the prefix
// computed once per action.
#include <catch2/catch.hpp>
#include <torch/script.h>
#include <torch/torch.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "agents/flow_bc.h"
#include "agents/otql.h"
#include "agents/vla.h"
#include "otql/nn/flow.h"
#include "otql/nn/vla_backbone.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {

std::string vla_tmp(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "otql_vla_test";
  fs::create_directories(dir);
  return (dir / name).string();
}

VLAEncoderConfig tiny_encoder() {
  VLAEncoderConfig c;
  c.image_size = 16, c.cameras = 2, c.patch = 8, c.d_model = 16, c.heads = 2, c.layers = 1, c.max_words = 6;
  c.state_dim = 8;
  return c;
}

const std::vector<std::string> kInstructions = {"move the red cube to its target", "open the microwave door"};

// A backbone file of `otql pretrain` (random weights).
std::string write_native(const std::string& name, VLAEncoderConfig c = tiny_encoder()) {
  torch::manual_seed(3);
  const auto vocab = Vocabulary::from_sentences(kInstructions);
  VLAEncoder enc(c, vocab.size());
  const auto path = vla_tmp(name);
  save_vla_backbone(path, enc, vocab);
  return path;
}

// A TorchScript backbone with the attributes VLABackbone reads and a given forward body.
std::string write_script(const std::string& name, const std::string& body, bool with_attrs = true) {
  torch::jit::Module m("Backbone");
  m.register_parameter("w", torch::randn({3, 16}), false);
  if (with_attrs) {
    m.register_attribute("image_size", c10::IntType::get(), int64_t(16));
    m.register_attribute("cameras", c10::IntType::get(), int64_t(2));
    m.register_attribute("state_dim", c10::IntType::get(), int64_t(8));
    m.register_attribute("max_words", c10::IntType::get(), int64_t(6));
  }
  m.define("def forward(self, images, words, state):\n    " + body + "\n");
  const auto path = vla_tmp(name);
  m.save(path);
  return path;
}

torch::Tensor random_frames(int64_t B, int64_t cameras = 2, int64_t S = 16) {
  return torch::randint(0, 256, {B, cameras * S * S * 3}, torch::kUInt8);
}

std::unique_ptr<VLAAgent> make_vla(const std::string& agent, std::shared_ptr<const VLABackbone> bb, VLAConfig vc,
                                   int64_t obs_dim = 5, int64_t act_dim = 2, int64_t H = 3) {
  AgentContext ctx;
  ctx.obs_dim = obs_dim, ctx.act_dim = act_dim, ctx.horizon = H;
  ctx.obs_mean.assign(size_t(obs_dim), 0.f), ctx.obs_std.assign(size_t(obs_dim), 1.f);
  AgentContext f = ctx;
  f.obs_dim = vla_feature_dim(*bb);
  f.obs_mean.assign(size_t(f.obs_dim), 0.f), f.obs_std.assign(size_t(f.obs_dim), 1.f);
  auto params = find_agent(agent).make_params();
  const std::vector<std::string> keys = {"flow.architecture=action_head", "flow.head.d_model=16", "flow.head.heads=2",
                                         "flow.head.layers=2", "flow.head.token_dim=" + std::to_string(bb->token_dim()),
                                         "flow.nfe=3"};
  std::vector<std::string> all = keys;
  if (agent == "otql") all.insert(all.end(), {"num_samples=2", "num_value_samples=2", "critic.hidden=[32]"});
  ConfigTree tree;
  tree.apply_overrides(all);
  ConfigReader r(tree);
  params->read(r);
  return std::make_unique<VLAAgent>(find_agent(agent).make(*params, f), bb, ctx, vc, kInstructions[0]);
}

ChunkBatch vla_batch(int64_t B, int64_t obs_dim = 5, int64_t act_dim = 2, int64_t H = 3) {
  ChunkBatch b;
  b.obs = torch::randn({B, obs_dim}), b.next_obs = torch::randn({B, obs_dim});
  b.actions = torch::rand({B, H * act_dim}) * 2 - 1;
  b.reward = -torch::ones({B}), b.discount = torch::full({B}, 0.97), b.bootstrap = torch::ones({B});
  b.valid = torch::ones({B, H}), b.is_online = torch::zeros({B}, torch::kBool);
  b.images = random_frames(B), b.next_images = random_frames(B);
  return b;
}

}  // namespace

TEST_CASE("vla: word-level vocabulary, unknown words map to UNK, padding to PAD", "[vla]") {
  const auto v = Vocabulary::from_sentences(kInstructions);
  CHECK(Vocabulary::split("Open the  microwave-door!") == std::vector<std::string>{"open", "the", "microwave", "door"});
  const auto ids = v.encode("open the toaster", 5);
  REQUIRE(ids.size() == 5);
  CHECK(ids[0] >= 2);
  CHECK(ids[2] == Vocabulary::kUnk);
  CHECK(ids[3] == Vocabulary::kPad);
  CHECK(ids[4] == Vocabulary::kPad);
  CHECK(v.encode("open the microwave door now and then", 3).size() == 3);
  CHECK(v.encode("move", 1)[0] != v.encode("open", 1)[0]);
}

TEST_CASE("vla: the backbone file round trip, token layout, and the instruction changes the prefix", "[vla]") {
  const auto path = write_native("native.pt");
  VLABackbone bb(path, {16, 2, 5});
  const auto c = tiny_encoder();
  CHECK(bb.tokens() == c.tokens());
  CHECK(bb.tokens() == 2 * 4 + 6 + 1);
  CHECK(bb.token_dim() == 16);
  CHECK_FALSE(bb.scripted());
  CHECK(bb.checksum() == file_checksum(path));
  const auto frames = random_frames(3);
  const auto state = torch::randn({3, 5});
  const auto& v = bb.vocab();
  auto words_of = [&](const std::string& s) {
    return torch::tensor(v.encode(s, c.max_words), torch::kLong).view({1, -1}).expand({3, c.max_words});
  };
  const auto a = bb.forward(frames, words_of(kInstructions[0]), state);
  const auto a2 = bb.forward(frames, words_of(kInstructions[0]), state);
  const auto b = bb.forward(frames, words_of(kInstructions[1]), state);
  REQUIRE(a.sizes() == torch::IntArrayRef({3, bb.tokens(), 16}));
  CHECK(torch::equal(a, a2));
  CHECK_FALSE(torch::allclose(a, b));
  // Frames and state matter too.
  CHECK_FALSE(torch::allclose(a, bb.forward(random_frames(3), words_of(kInstructions[0]), state)));
  CHECK_FALSE(torch::allclose(a, bb.forward(frames, words_of(kInstructions[0]), state + 1)));
}

TEST_CASE("vla: one set of backbone errors for both file kinds, naming the key and the file", "[vla]") {
  const VLAExpect ok{16, 2, 5};
  auto fails_with = [](const std::string& path, const VLAExpect& e, const std::string& what) {
    try {
      VLABackbone bb(path, e, "vla.backbone");
      FAIL("no error for " + path);
    } catch (const std::invalid_argument& ex) {
      const std::string msg = ex.what();
      INFO(msg);
      CHECK(msg.find("vla.backbone: " + path) == 0);
      CHECK(msg.find(what) != std::string::npos);
    }
  };
  fails_with(vla_tmp("missing.pt"), ok, "cannot open the file");
  {
    std::ofstream(vla_tmp("garbage.pt")) << "not a backbone";
  }
  fails_with(vla_tmp("garbage.pt"), ok, "neither a backbone");
  const auto native = write_native("native_err.pt");
  fails_with(native, {32, 2, 5}, "reads images of 16x16; the run's image_size is 32");
  fails_with(native, {16, 1, 5}, "camera");
  fails_with(native, {16, 2, 20}, "states of at most 8");
  // TorchScript: the same interface, the same errors.
  const auto good = write_script("script_ok.pt", "return torch.zeros([images.size(0), 5, 16])");
  VLABackbone s(good, ok);
  CHECK(s.scripted());
  CHECK(s.tokens() == 5);
  CHECK(s.token_dim() == 16);
  CHECK(s.vocab().size() == 2);  // no vocab attribute: every word UNK
  fails_with(good, {32, 2, 5}, "reads images of 16x16; the run's image_size is 32");
  fails_with(write_script("script_shape.pt", "return torch.zeros([images.size(0), 16])"), ok, "output of shape [2, 16]");
  fails_with(write_script("script_dtype.pt", "return torch.zeros([images.size(0), 5, 16]).double()"), ok,
             "output of dtype Double");
  fails_with(write_script("script_attr.pt", "return torch.zeros([images.size(0), 5, 16])", false), ok,
             "needs an int attribute 'image_size'");
  fails_with(write_script("script_fails.pt", "return torch.mm(images, self.w)"), ok, "fails on a probe");
}

TEST_CASE("vla: random shifts keep shapes, change frames in training only, never at evaluation", "[vla]") {
  torch::manual_seed(5);
  auto img = frames_to_float(random_frames(4), 2, 16);
  REQUIRE(img.sizes() == torch::IntArrayRef({4, 2, 3, 16, 16}));
  CHECK(torch::equal(random_shift(img, 0), img));
  const auto shifted = random_shift(img, 2);
  CHECK(shifted.sizes() == img.sizes());
  CHECK_FALSE(torch::equal(shifted, img));
  CHECK(shifted.min().item<float>() >= img.min().item<float>());  // pixels are moved, never made up
  CHECK(shifted.max().item<float>() <= img.max().item<float>());

  auto bb = std::make_shared<const VLABackbone>(write_native("aug.pt"), VLAExpect{16, 2, 5});
  VLAConfig vc;
  vc.augment_pad = 2;
  auto agent = make_vla("flow_bc", bb, vc);
  const auto obs = torch::randn({4, 5});
  const auto frames = random_frames(4);
  const auto eval1 = agent->features(obs, frames, false), eval2 = agent->features(obs, frames, false);
  CHECK(torch::equal(eval1, eval2));  // evaluation: no augmentation
  const auto train = agent->features(obs, frames, true);
  CHECK(train.sizes() == eval1.sizes());
  CHECK_FALSE(torch::allclose(train, eval1));
  // The raw-state token is the state itself, zero-padded.
  const int64_t d = bb->token_dim(), T = bb->tokens();
  CHECK(torch::allclose(eval1.view({4, T + 1, d}).select(1, T).narrow(1, 0, 5), obs));
  CHECK(eval1.view({4, T + 1, d}).select(1, T).narrow(1, 5, d - 5).abs().max().item<float>() == 0);
  // act() on frames is deterministic given the noise stream.
  torch::manual_seed(1);
  const auto a1 = agent->act_with_images(obs, frames);
  torch::manual_seed(1);
  CHECK(torch::equal(a1, agent->act_with_images(obs, frames)));
  CHECK(a1.sizes() == torch::IntArrayRef({4, 6}));
  CHECK_THROWS_WITH(agent->act(obs), Catch::Contains("obs_mode: pixels"));
}

TEST_CASE("vla: the backbone stays frozen through SFT (flow_bc) and OTQL updates", "[vla]") {
  for (const std::string name : {"flow_bc", "otql"}) {
    INFO(name);
    torch::manual_seed(7);
    auto bb = std::make_shared<const VLABackbone>(write_native("frozen_" + name + ".pt"), VLAExpect{16, 2, 5});
    VLAConfig vc;
    vc.augment_pad = 2;
    auto agent = make_vla(name, bb, vc);
    const auto frames = random_frames(6);
    const auto obs = torch::randn({6, 5});
    const auto probe_words = agent->words().expand({6, bb->max_words()});
    const auto before = bb->forward(frames, probe_words, obs);
    std::vector<torch::Tensor> params_before;
    for (const auto& p : bb->parameters()) params_before.push_back(p.clone());
    REQUIRE(!params_before.empty());
    // Policy parameters before, to see that training does something.
    std::vector<torch::Tensor> policy_before;
    for (const auto& p : agent->model().parameters()) policy_before.push_back(p.clone());
    for (int k = 0; k < 3; ++k) agent->update(vla_batch(8));
    CHECK(torch::equal(before, bb->forward(frames, probe_words, obs)));
    const auto after = bb->parameters();
    for (size_t i = 0; i < after.size(); ++i) {
      CHECK(torch::equal(after[i], params_before[i]));
      CHECK_FALSE(after[i].requires_grad());
      CHECK_FALSE(after[i].grad().defined());
    }
    CHECK_FALSE(bb->is_training());
    bool changed = false;
    const auto now = agent->model().parameters();
    for (size_t i = 0; i < now.size(); ++i) changed = changed || !torch::equal(now[i], policy_before[i]);
    CHECK(changed);
    // No optimizer holds a backbone tensor; the checkpointed module holds none either.
    for (auto* opt : agent->optimizers())
      for (const auto& group : opt->param_groups())
        for (const auto& p : group.params())
          for (const auto& b : after) CHECK_FALSE(p.is_same(b));
    for (const auto& p : agent->model().parameters())
      for (const auto& b : after) CHECK_FALSE(p.is_same(b));
    for (const auto& kv : agent->model().named_parameters()) CHECK(kv.key().find("encoder") == std::string::npos);
    CHECK(agent->model().named_buffers().contains("vla_backbone_checksum"));
  }
}

TEST_CASE("vla: a checkpoint of another backbone file is refused", "[vla]") {
  auto bb = std::make_shared<const VLABackbone>(write_native("ck_a.pt"), VLAExpect{16, 2, 5});
  VLAConfig vc;
  auto agent = make_vla("flow_bc", bb, vc);
  torch::serialize::OutputArchive out;
  agent->model().save(out);
  std::ostringstream bytes;
  out.save_to(bytes);
  // Another backbone file (other weights): same shapes, other checksum.
  torch::manual_seed(99);
  const auto other_path = vla_tmp("ck_b.pt");
  {
    const auto vocab = Vocabulary::from_sentences(kInstructions);
    VLAEncoder enc(tiny_encoder(), vocab.size());
    save_vla_backbone(other_path, enc, vocab);
  }
  auto other = std::make_shared<const VLABackbone>(other_path, VLAExpect{16, 2, 5});
  REQUIRE(other->checksum() != bb->checksum());
  auto agent2 = make_vla("flow_bc", other, vc);
  torch::serialize::InputArchive in;
  std::istringstream is(bytes.str());
  in.load_from(is);
  agent2->model().load(in);
  CHECK_THROWS_WITH(agent2->act_with_images(torch::randn({1, 5}), random_frames(1)), Catch::Contains("another backbone"));
  // The same file loads and acts.
  auto agent3 = make_vla("flow_bc", bb, vc);
  torch::serialize::InputArchive in3;
  std::istringstream is3(bytes.str());
  in3.load_from(is3);
  agent3->model().load(in3);
  CHECK_NOTHROW(agent3->act_with_images(torch::randn({1, 5}), random_frames(1)));
}

TEST_CASE("vla: cached features equal recomputed ones (and the cache refuses augmentation)", "[vla]") {
  auto bb = std::make_shared<const VLABackbone>(write_native("cache.pt"), VLAExpect{16, 2, 5});
  VLAConfig plain;
  plain.augment_pad = 0;
  VLAConfig cached = plain;
  cached.cache_features = true;
  auto a = make_vla("flow_bc", bb, plain);
  auto c = make_vla("flow_bc", bb, cached);
  const auto obs = torch::randn({64, 5});
  const auto frames = random_frames(64);
  const auto want = a->features(obs, frames, true);
  CHECK(torch::equal(c->features(obs, frames, true), want));  // first pass: computed, stored
  CHECK(c->cache_size() == 64);
  CHECK(c->cache_hits() == 0);
  // Rows in another order and repeated: looked up.
  const auto idx = torch::randint(0, 64, {128}, torch::kLong);
  CHECK(torch::equal(c->features(obs.index_select(0, idx), frames.index_select(0, idx), true), want.index_select(0, idx)));
  CHECK(c->cache_hits() == 128);
  CHECK(c->cache_size() == 64);
  // Timing of the lookup against recomputing (printed, not asserted: the machine is shared).
  auto time = [](const std::function<void()>& f) {
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < 10; ++k) f();
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() / 10;
  };
  const double recompute = time([&] { a->features(obs, frames, true); });
  const double lookup = time([&] { c->features(obs, frames, true); });
  std::cout << "vla feature cache, 64 rows of 2x16x16 frames: recompute " << recompute << " ms, cached " << lookup
            << " ms\n";
  VLAConfig bad = plain;
  bad.cache_features = true, bad.augment_pad = 4;
  CHECK_THROWS_WITH(make_vla("flow_bc", bb, bad), Catch::Contains("augment_pad"));
}

TEST_CASE("vla: the head's prefix keys/values computed once per action give the per-step numbers", "[vla]") {
  torch::manual_seed(11);
  FlowConfig fc;
  fc.architecture = "action_head";
  fc.head.d_model = 16, fc.head.heads = 2, fc.head.layers = 4, fc.head.token_dim = 8;
  VectorField field(3 * 2, 5 * 8, fc, 3);
  REQUIRE(field->head() != nullptr);
  const auto c = torch::randn({4, 40}), z = torch::randn({4, 6});
  torch::NoGradGuard g;
  // The plain loop: every step runs the full forward, prefix included.
  auto x = z.clone();
  for (int k = 0; k < 3; ++k) x = x + field->forward(torch::full({4}, k / 3.0), x, c) / 3.0;
  const auto fast = euler_sample(field, z, c, 3);
  CHECK(torch::allclose(fast, x, 1e-5, 1e-6));
  // The prefix is read as 5 tokens of 8 values.
  CHECK(field->head()->backbone().tokens() == 5);
  CHECK(field->head()->backbone().token_dim() == 8);
}

TEST_CASE("vla: the fused CPU forward of the encoder gives LibTorch's numbers", "[vla]") {
  VLAEncoderConfig two = tiny_encoder();
  two.layers = 2, two.d_model = 32, two.heads = 4, two.cameras = 1, two.max_words = 8;
  for (const auto& [name, cfg] : {std::pair{std::string("fused-a.pt"), tiny_encoder()}, std::pair{std::string("fused-b.pt"), two}}) {
    INFO(name);
    const auto path = write_native(name, cfg);
    VLABackbone bb(path, {cfg.image_size, cfg.cameras, 5});
    REQUIRE(bb.fused());
    torch::manual_seed(9);
    const int64_t B = 3;
    const auto frames = random_frames(B, cfg.cameras, cfg.image_size);
    // Rows with a full instruction, a short one (PAD masked) and an all-PAD one.
    std::vector<int64_t> ids;
    for (const auto& s : {kInstructions[0], std::string("open door"), std::string("")}) {
      const auto e = bb.vocab().encode(s, bb.max_words());
      ids.insert(ids.end(), e.begin(), e.end());
    }
    const auto words = torch::tensor(ids, torch::kLong).view({B, -1});
    const auto state = torch::randn({B, 5});
    const auto fused = bb.forward(frames, words, state);
    bb.set_fused(false);
    const auto ref = bb.forward(frames, words, state);
    bb.set_fused(true);
    REQUIRE(fused.sizes() == ref.sizes());
    CHECK((fused - ref).abs().max().item<float>() < 1e-5);
    // One row alone gives the same numbers as inside the batch.
    const auto one = bb.forward(frames.narrow(0, 1, 1), words.narrow(0, 1, 1), state.narrow(0, 1, 1));
    CHECK((one[0] - ref[1]).abs().max().item<float>() < 1e-5);
  }
}
