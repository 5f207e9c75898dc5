#include "otql/serve/decode.h"

#include <cmath>

namespace otql::serve {

namespace {

std::string check_floats(const google::protobuf::RepeatedField<float>& x, int64_t want, const std::string& field,
                         const std::string& what) {
  if (int64_t(x.size()) != want)
    return field + ": " + std::to_string(x.size()) + " values; the policy takes " + std::to_string(want) + " (" + what + ")";
  for (int i = 0; i < x.size(); ++i)
    if (!std::isfinite(x.Get(i))) return field + "[" + std::to_string(i) + "]: not finite (" + std::to_string(x.Get(i)) + ")";
  return "";
}

// Finite (check_floats) and within the policy's action bounds.
std::string check_action(const google::protobuf::RepeatedField<float>& a, const PolicySpec& spec, const std::string& field) {
  auto e = check_floats(a, spec.action_dim, field, "GetSpec.action_dim");
  if (!e.empty()) return e;
  for (int i = 0; i < a.size() && size_t(i) < spec.action_low.size() && size_t(i) < spec.action_high.size(); ++i) {
    const float lo = spec.action_low[size_t(i)], hi = spec.action_high[size_t(i)];
    if (a.Get(i) < lo - 1e-5f || a.Get(i) > hi + 1e-5f)
      return field + "[" + std::to_string(i) + "]: " + std::to_string(a.Get(i)) + " outside the action bounds [" +
             std::to_string(lo) + ", " + std::to_string(hi) +
             "] (GetSpec.action_low / action_high: actions are in the policy's units, not the motors')";
  }
  return "";
}

std::string check_images(const google::protobuf::RepeatedPtrField<v1::Image>& ims, const PolicySpec& spec,
                         const std::string& prefix) {
  if (spec.cameras.empty()) {
    if (!ims.empty()) return prefix + "images: " + std::to_string(ims.size()) + " given; this policy takes no images (state only)";
    return "";
  }
  if (int64_t(ims.size()) != int64_t(spec.cameras.size()))
    return prefix + "images: " + std::to_string(ims.size()) + " given; the policy takes " +
           std::to_string(spec.cameras.size()) + " (one per camera of GetSpec, in order)";
  for (int k = 0; k < ims.size(); ++k) {
    auto e = check_image(ims.Get(k), spec.cameras[size_t(k)], prefix + "images[" + std::to_string(k) + "]");
    if (!e.empty()) return e;
  }
  return "";
}

}  // namespace

std::string check_image(const v1::Image& im, const CameraSpec& cam, const std::string& field) {
  if (!im.camera().empty() && im.camera() != cam.name)
    return field + ".camera: '" + im.camera() + "'; expected '" + cam.name + "'";
  if (im.dtype() != "uint8") return field + ".dtype: '" + im.dtype() + "'; frames are uint8";
  if (int64_t(im.height()) != cam.height || int64_t(im.width()) != cam.width || int64_t(im.channels()) != cam.channels)
    return field + ": " + std::to_string(im.height()) + "x" + std::to_string(im.width()) + "x" +
           std::to_string(im.channels()) + "; camera '" + cam.name + "' gives " + std::to_string(cam.height) + "x" +
           std::to_string(cam.width) + "x" + std::to_string(cam.channels);
  const auto want = uint64_t(cam.height) * uint64_t(cam.width) * uint64_t(cam.channels);
  if (uint64_t(im.data().size()) != want)
    return field + ".data: " + std::to_string(im.data().size()) + " bytes; " + std::to_string(want) + " expected (HWC uint8)";
  return "";
}

static std::string check_instruction(const std::string& text, const PolicySpec& spec, const std::string& field) {
  if (text.empty()) return "";
  if (!spec.instruction) return field + ": this policy takes no language instruction (" + spec.agent + " on " + spec.task + ")";
  if (int64_t(text.size()) > kMaxInstructionBytes)
    return field + ": " + std::to_string(text.size()) + " bytes; at most " + std::to_string(kMaxInstructionBytes) +
           " (GetSpec.max_instruction_bytes)";
  return "";
}

std::string check_act_request(const v1::ActRequest& r, const PolicySpec& spec) {
  auto e = check_floats(r.state(), spec.state_dim, "state", "GetSpec.state_dim");
  if (!e.empty()) return e;
  e = check_images(r.images(), spec, "");
  if (!e.empty()) return e;
  return check_instruction(r.instruction(), spec, "instruction");
}

std::string decode_episode(const v1::Episode& ep, const PolicySpec& spec, TransitionData& d) {
  if (ep.steps_size() == 0) return "steps: an episode needs at least one step";
  // The task ends at its first success (the dataset layout: a terminal ends its episode); steps
  // a robot recorded after it are not stored.
  int64_t n = ep.steps_size();
  for (int64_t t = 0; t < n; ++t)
    if (ep.steps(int(t)).success()) n = t + 1;
  if (n > kMaxEpisodeSteps) return "steps: " + std::to_string(n) + " steps; at most " + std::to_string(kMaxEpisodeSteps);
  if (auto e = check_instruction(ep.instruction(), spec, "instruction"); !e.empty()) return e;
  const int64_t od = spec.state_dim, ad = spec.action_dim;
  d = TransitionData{};
  d.n = n, d.obs_dim = od, d.act_dim = ad;
  d.observations.reserve(size_t(n * od));
  d.actions.reserve(size_t(n * ad));
  const size_t cams = spec.cameras.size();
  if (cams) {
    d.image_size = spec.cameras[0].height;
    for (const auto& c : spec.cameras) d.cameras.push_back(c.name);
    d.images.assign(cams, {}), d.next_images.assign(cams, {});
  }
  // The frames of one step (or of final_images) appended to `to`, camera by camera.
  const auto add_frames = [&](const google::protobuf::RepeatedPtrField<v1::Image>& ims, std::vector<std::vector<uint8_t>>& to) {
    for (size_t k = 0; k < cams; ++k) {
      const auto& bytes = ims.Get(int(k)).data();
      to[k].insert(to[k].end(), bytes.begin(), bytes.end());
    }
  };
  for (int64_t t = 0; t < n; ++t) {
    const auto& s = ep.steps(int(t));
    const std::string f = "steps[" + std::to_string(t) + "]";
    auto e = check_floats(s.state(), od, f + ".state", "GetSpec.state_dim");
    if (e.empty()) e = check_action(s.action(), spec, f + ".action");
    if (e.empty()) e = check_images(s.images(), spec, f + ".");
    if (e.empty() && ep.has_rewards() && !std::isfinite(s.reward())) e = f + ".reward: not finite";
    if (!e.empty()) return e;
    d.observations.insert(d.observations.end(), s.state().begin(), s.state().end());
    d.actions.insert(d.actions.end(), s.action().begin(), s.action().end());
    if (cams) add_frames(s.images(), d.images);
    d.terminals.push_back(s.success() ? 1 : 0);
    d.rewards.push_back(ep.has_rewards() ? s.reward() : (s.success() ? 0.0f : -1.0f));
    d.episode_ends.push_back(t == n - 1);
    d.timeouts.push_back(t == n - 1 && ep.timeout() && !s.success());
  }
  auto e = check_floats(ep.final_state(), od, "final_state", "the state after the last action");
  if (!e.empty()) return e;
  e = check_images(ep.final_images(), spec, "final_");
  if (!e.empty()) return e;
  d.next_observations.assign(d.observations.begin() + od, d.observations.end());
  if (n < ep.steps_size()) {  // cut at a success: its successor is the next recorded state, checked as one
    // (found by tests/fuzz/fuzz_episode_store.cpp: an unchecked successor of the wrong width made
    // next_observations short, and the store wrote past it)
    const std::string f = "steps[" + std::to_string(n) + "].state";
    if (auto e2 = check_floats(ep.steps(int(n)).state(), od, f, "the state after the successful step"); !e2.empty()) return e2;
    d.next_observations.insert(d.next_observations.end(), ep.steps(int(n)).state().begin(), ep.steps(int(n)).state().end());
  }
  else
    d.next_observations.insert(d.next_observations.end(), ep.final_state().begin(), ep.final_state().end());
  if (cams) {
    const size_t frame = size_t(d.image_size) * size_t(d.image_size) * 3;
    for (size_t k = 0; k < cams; ++k) d.next_images[k].assign(d.images[k].begin() + long(frame), d.images[k].end());
    if (n < ep.steps_size()) {
      auto e2 = check_images(ep.steps(int(n)).images(), spec, "steps[" + std::to_string(n) + "].");
      if (!e2.empty()) return e2;
      add_frames(ep.steps(int(n)).images(), d.next_images);
    } else {
      add_frames(ep.final_images(), d.next_images);
    }
  }
  if (d.next_observations.size() != d.observations.size())
    return "steps: the episode's successor states do not add up (internal check)";
  d.task = spec.task;
  d.generator = "otql serve";
  d.instruction = ep.instruction();
  return "";
}

}  // namespace otql::serve
