#include "otql/data/replay_buffer.h"

#include "otql/core/archive.h"

#include <cmath>
#include <stdexcept>

namespace otql {

ReplayBuffer::ReplayBuffer(int64_t obs_dim, int64_t act_dim, ReplayBufferOptions opt)
    : do_(obs_dim), da_(act_dim), opt_(opt) {
  if (opt_.horizon < 1) throw std::invalid_argument("replay buffer: horizon must be >= 1");
  if (opt_.image_bytes < 0) throw std::invalid_argument("replay buffer: image_bytes must be >= 0");
  on_.img.resize(size_t(opt_.online_capacity * opt_.image_bytes));
  on_.next_img.resize(size_t(opt_.online_capacity * opt_.image_bytes));
  on_.obs.resize(size_t(opt_.online_capacity * do_));
  on_.next_obs.resize(size_t(opt_.online_capacity * do_));
  on_.act.resize(size_t(opt_.online_capacity * da_));
  on_.rew.resize(size_t(opt_.online_capacity));
  on_.terminal.resize(size_t(opt_.online_capacity));
  on_.end.resize(size_t(opt_.online_capacity));
}

void ReplayBuffer::add_offline(const TransitionData& d) {
  if (d.obs_dim != do_ || d.act_dim != da_)
    throw std::invalid_argument("replay buffer: dataset dims " + std::to_string(d.obs_dim) + "/" +
                                std::to_string(d.act_dim) + " do not match " + std::to_string(do_) + "/" +
                                std::to_string(da_));
  if (d.rewards.size() != size_t(d.n) || d.terminals.size() != size_t(d.n) || d.timeouts.size() != size_t(d.n))
    throw std::invalid_argument("replay buffer: the dataset has no rewards/terminals for its " + std::to_string(d.n) +
                                " rows (task-agnostic data: relabel_single_task first)");
  const int64_t ib = opt_.image_bytes;
  if (ib > 0) {
    const int64_t frame = d.image_size * d.image_size * 3;
    if (d.cameras.empty() || int64_t(d.cameras.size()) * frame != ib || d.images.size() != d.cameras.size() ||
        d.next_images.size() != d.cameras.size())
      throw std::invalid_argument("replay buffer: the dataset's frames (" + std::to_string(d.cameras.size()) +
                                  " cameras of " + std::to_string(d.image_size) + "x" + std::to_string(d.image_size) +
                                  ") do not match this run's " + std::to_string(ib) + " bytes per observation");
    // Transition-major, cameras one after the other (the layout of Env::write_image).
    const size_t at = off_.img.size();
    off_.img.resize(at + size_t(d.n * ib)), off_.next_img.resize(at + size_t(d.n * ib));
    for (size_t c = 0; c < d.cameras.size(); ++c)
      for (int64_t t = 0; t < d.n; ++t) {
        const size_t from = size_t(t * frame), to = at + size_t(t * ib) + c * size_t(frame);
        std::copy_n(d.images[c].begin() + long(from), frame, off_.img.begin() + long(to));
        std::copy_n(d.next_images[c].begin() + long(from), frame, off_.next_img.begin() + long(to));
      }
  }
  off_.obs.insert(off_.obs.end(), d.observations.begin(), d.observations.end());
  off_.act.insert(off_.act.end(), d.actions.begin(), d.actions.end());
  for (float r : d.rewards) off_.rew.push_back(stored_reward(r));
  off_.next_obs.insert(off_.next_obs.end(), d.next_observations.begin(), d.next_observations.end());
  off_.terminal.insert(off_.terminal.end(), d.terminals.begin(), d.terminals.end());
  // A chunk stops at an episode end, a time limit, a (relabelled) success state and the last row;
  // data built in memory may leave episode_ends empty (then time limits and terminals end episodes).
  const bool ends = !d.episode_ends.empty();
  for (int64_t t = 0; t < d.n; ++t)
    off_.end.push_back(uint8_t(d.terminals[size_t(t)] || d.timeouts[size_t(t)] || (ends && d.episode_ends[size_t(t)]) ||
                               t == d.n - 1));
  n_off_ += d.n;
}

void ReplayBuffer::add_online(const float* obs, const float* act, float reward, const float* next_obs, bool terminal,
                              bool end, const uint8_t* image, const uint8_t* next_image) {
  if (opt_.online_capacity <= 0) throw std::logic_error("replay buffer: no online capacity");
  const int64_t i = head_, ib = opt_.image_bytes;
  if (ib > 0) {
    if (!image || !next_image) throw std::logic_error("replay buffer: a pixel run's transition without its frames");
    std::copy(image, image + ib, on_.img.begin() + i * ib);
    std::copy(next_image, next_image + ib, on_.next_img.begin() + i * ib);
  }
  std::copy(obs, obs + do_, on_.obs.begin() + i * do_);
  std::copy(next_obs, next_obs + do_, on_.next_obs.begin() + i * do_);
  std::copy(act, act + da_, on_.act.begin() + i * da_);
  on_.rew[size_t(i)] = stored_reward(reward);
  on_.terminal[size_t(i)] = terminal;
  on_.end[size_t(i)] = terminal || end;
  head_ = (head_ + 1) % opt_.online_capacity;
  n_on_ = std::min(n_on_ + 1, opt_.online_capacity);
}

TransitionData ReplayBuffer::online_data(int64_t image_size, const std::vector<std::string>& cameras) const {
  TransitionData d;
  d.n = n_on_, d.obs_dim = do_, d.act_dim = da_, d.nq = 1, d.nv = 1;
  d.qpos.assign(size_t(n_on_), 0.f), d.qvel.assign(size_t(n_on_), 0.f);
  const int64_t ib = opt_.image_bytes, cap = opt_.online_capacity, first = n_on_ < cap ? 0 : head_;
  const int64_t frame = image_size * image_size * 3;
  if (ib > 0) {
    if (int64_t(cameras.size()) * frame != ib)
      throw std::invalid_argument("replay buffer: frames of " + std::to_string(ib) + " bytes are not " +
                                  std::to_string(cameras.size()) + " cameras of " + std::to_string(image_size) + "^2");
    d.image_size = image_size, d.cameras = cameras;
    d.images.assign(cameras.size(), {}), d.next_images.assign(cameras.size(), {});
  }
  for (int64_t k = 0; k < n_on_; ++k) {
    const int64_t i = (first + k) % cap;
    d.observations.insert(d.observations.end(), on_.obs.begin() + i * do_, on_.obs.begin() + (i + 1) * do_);
    d.next_observations.insert(d.next_observations.end(), on_.next_obs.begin() + i * do_, on_.next_obs.begin() + (i + 1) * do_);
    d.actions.insert(d.actions.end(), on_.act.begin() + i * da_, on_.act.begin() + (i + 1) * da_);
    d.rewards.push_back(on_.rew[size_t(i)]);
    d.terminals.push_back(on_.terminal[size_t(i)]);
    const bool end = on_.end[size_t(i)] || k == n_on_ - 1;
    d.episode_ends.push_back(end);
    d.timeouts.push_back(end && !on_.terminal[size_t(i)]);
    for (size_t c = 0; ib > 0 && c < cameras.size(); ++c) {
      const auto at = i * ib + int64_t(c) * frame;
      d.images[c].insert(d.images[c].end(), on_.img.begin() + at, on_.img.begin() + at + frame);
      d.next_images[c].insert(d.next_images[c].end(), on_.next_img.begin() + at, on_.next_img.begin() + at + frame);
    }
  }
  return d;
}

int64_t ReplayBuffer::bytes_per_transition() const {
  return int64_t(sizeof(float)) * (2 * do_ + da_ + 1) + 2 + 2 * opt_.image_bytes;
}

void ReplayBuffer::gather(int64_t index, float* obs, float* actions, float& reward, float* next_obs, float& discount,
                          float& bootstrap, float* valid, uint8_t* image, uint8_t* next_image) const {
  const bool online = index >= n_off_;
  const Part& p = online ? on_ : off_;
  const int64_t size = online ? n_on_ : n_off_;
  const int64_t cap = online ? opt_.online_capacity : n_off_;
  int64_t t = online ? index - n_off_ : index;
  if (t < 0 || t >= size) throw std::out_of_range("replay buffer: index out of range");
  // In the ring, the newest transition is at head_ − 1: a chunk never runs past it.
  const int64_t newest = online ? (head_ - 1 + cap) % cap : n_off_ - 1;
  std::copy(p.obs.begin() + t * do_, p.obs.begin() + (t + 1) * do_, obs);
  double R = 0, g = 1;
  int64_t k = 0, last = t;
  bool terminal = false;
  for (; k < opt_.horizon; ++k) {
    const int64_t s = (t + k) % cap;
    last = s;
    std::copy(p.act.begin() + s * da_, p.act.begin() + (s + 1) * da_, actions + k * da_);
    valid[k] = 1;
    R += g * p.rew[size_t(s)];
    g *= opt_.gamma;
    terminal = p.terminal[size_t(s)];
    if (p.end[size_t(s)] || s == newest) {
      ++k;
      break;
    }
  }
  for (int64_t i = k; i < opt_.horizon; ++i) {  // masked tail: repeat the last valid action
    std::copy(actions + (k - 1) * da_, actions + k * da_, actions + i * da_);
    valid[i] = 0;
  }
  std::copy(p.next_obs.begin() + last * do_, p.next_obs.begin() + (last + 1) * do_, next_obs);
  if (const int64_t ib = opt_.image_bytes; ib > 0 && image && next_image) {
    std::copy(p.img.begin() + t * ib, p.img.begin() + (t + 1) * ib, image);
    std::copy(p.next_img.begin() + last * ib, p.next_img.begin() + (last + 1) * ib, next_image);
  }
  reward = float(R);
  discount = float(g);
  bootstrap = terminal ? 0.f : 1.f;
}

ChunkBatch ReplayBuffer::sample(int64_t batch, const torch::Device& device) const {
  if (n_off_ + n_on_ == 0) throw std::logic_error("replay buffer: sampling from an empty buffer");
  int64_t n_offline = batch;
  if (n_on_ > 0 && n_off_ > 0) n_offline = int64_t(std::llround(opt_.offline_ratio * double(batch)));
  else if (n_off_ == 0) n_offline = 0;
  auto idx = torch::empty({batch}, torch::kLong);
  if (n_offline > 0) idx.narrow(0, 0, n_offline).copy_(torch::randint(n_off_, {n_offline}, torch::kLong));
  if (batch - n_offline > 0)
    idx.narrow(0, n_offline, batch - n_offline).copy_(torch::randint(n_on_, {batch - n_offline}, torch::kLong) + n_off_);
  const int64_t H = opt_.horizon;
  ChunkBatch b;
  b.obs = torch::empty({batch, do_});
  b.actions = torch::empty({batch, H * da_});
  b.reward = torch::empty({batch});
  b.next_obs = torch::empty({batch, do_});
  b.discount = torch::empty({batch});
  b.bootstrap = torch::empty({batch});
  b.valid = torch::empty({batch, H});
  b.is_online = idx >= n_off_;
  const int64_t ib = opt_.image_bytes;
  if (ib > 0) {
    b.images = torch::empty({batch, ib}, torch::kUInt8);
    b.next_images = torch::empty({batch, ib}, torch::kUInt8);
  }
  const int64_t* ip = idx.data_ptr<int64_t>();
  for (int64_t r = 0; r < batch; ++r)
    gather(ip[r], b.obs.data_ptr<float>() + r * do_, b.actions.data_ptr<float>() + r * H * da_,
           b.reward.data_ptr<float>()[r], b.next_obs.data_ptr<float>() + r * do_, b.discount.data_ptr<float>()[r],
           b.bootstrap.data_ptr<float>()[r], b.valid.data_ptr<float>() + r * H,
           ib > 0 ? b.images.data_ptr<uint8_t>() + r * ib : nullptr,
           ib > 0 ? b.next_images.data_ptr<uint8_t>() + r * ib : nullptr);
  if (!device.is_cpu())
    for (auto* t : {&b.obs, &b.actions, &b.reward, &b.next_obs, &b.discount, &b.bootstrap, &b.valid, &b.is_online,
                    &b.images, &b.next_images})
      if (t->defined()) *t = t->to(device);
  return b;
}

namespace {
template <class T>
void from_tensor(torch::serialize::InputArchive& in, const char* key, std::vector<T>& v, int64_t n) {
  const auto t = read_tensor(in, key);
  if (t.numel() != n) throw std::invalid_argument(std::string("online buffer: '") + key + "' has the wrong size");
  std::copy(t.data_ptr<T>(), t.data_ptr<T>() + n, v.begin());
}
}  // namespace

// Only the filled prefix of the ring is written (slots ≥ n_on_ are unused until it wraps).
void ReplayBuffer::save_online(torch::serialize::OutputArchive& out) const {
  out.write("counters", torch::tensor({n_on_, head_, opt_.online_capacity, do_, da_, opt_.image_bytes}, torch::kLong));
  out.write("obs", vector_tensor(on_.obs, torch::kFloat, n_on_ * do_));
  out.write("next_obs", vector_tensor(on_.next_obs, torch::kFloat, n_on_ * do_));
  out.write("act", vector_tensor(on_.act, torch::kFloat, n_on_ * da_));
  out.write("rew", vector_tensor(on_.rew, torch::kFloat, n_on_));
  out.write("terminal", vector_tensor(on_.terminal, torch::kUInt8, n_on_));
  out.write("end", vector_tensor(on_.end, torch::kUInt8, n_on_));
  if (opt_.image_bytes > 0) {
    out.write("img", vector_tensor(on_.img, torch::kUInt8, n_on_ * opt_.image_bytes));
    out.write("next_img", vector_tensor(on_.next_img, torch::kUInt8, n_on_ * opt_.image_bytes));
  }
}

void ReplayBuffer::load_online(torch::serialize::InputArchive& in) {
  const auto c = read_tensor(in, "counters");
  const auto* cp = c.data_ptr<int64_t>();
  // Checkpoints before pixel runs hold 5 counters (no image_bytes: 0).
  const int64_t image_bytes = c.numel() == 6 ? cp[5] : 0;
  if ((c.numel() != 5 && c.numel() != 6) || cp[2] != opt_.online_capacity || cp[3] != do_ || cp[4] != da_ ||
      image_bytes != opt_.image_bytes)
    throw std::invalid_argument("online buffer: capacity or dimensions differ from this run's");
  if (cp[0] < 0 || cp[0] > opt_.online_capacity || cp[1] < 0 || cp[1] >= std::max<int64_t>(1, opt_.online_capacity))
    throw std::invalid_argument("online buffer: counters out of range");
  n_on_ = cp[0], head_ = cp[1];
  from_tensor(in, "obs", on_.obs, n_on_ * do_);
  from_tensor(in, "next_obs", on_.next_obs, n_on_ * do_);
  from_tensor(in, "act", on_.act, n_on_ * da_);
  from_tensor(in, "rew", on_.rew, n_on_);
  from_tensor(in, "terminal", on_.terminal, n_on_);
  from_tensor(in, "end", on_.end, n_on_);
  if (opt_.image_bytes > 0) {
    from_tensor(in, "img", on_.img, n_on_ * opt_.image_bytes);
    from_tensor(in, "next_img", on_.next_img, n_on_ * opt_.image_bytes);
  }
}

// A dimension (nearly) constant in the data — a box's quaternion x/y in upright demonstrations,
// sin(yaw) of a 4-D task — must not be divided by ~0: online, or in evaluation, a tilted box would
// reach the networks as 10^5 and the actor loss ran at 10^7-10^9 (arrange-boxes, 10 demos).
// Observations here are O(1) by construction (OGBench's scalings), so 0.01 loses nothing real.
constexpr double kMinStd = 1e-2;

void ReplayBuffer::offline_stats(std::vector<float>& obs_mean, std::vector<float>& obs_std,
                                 std::vector<float>& act_mean, std::vector<float>& act_std) const {
  const auto stats = [&](const std::vector<float>& v, int64_t dim, std::vector<float>& mean, std::vector<float>& sd) {
    mean.assign(size_t(dim), 0.f), sd.assign(size_t(dim), 1.f);
    if (n_off_ == 0) return;
    std::vector<double> s(size_t(dim), 0), s2(size_t(dim), 0);
    for (int64_t t = 0; t < n_off_; ++t)
      for (int64_t k = 0; k < dim; ++k) {
        const double x = v[size_t(t * dim + k)];
        s[size_t(k)] += x, s2[size_t(k)] += x * x;
      }
    for (int64_t k = 0; k < dim; ++k) {
      const double m = s[size_t(k)] / double(n_off_);
      mean[size_t(k)] = float(m);
      sd[size_t(k)] = float(std::max(kMinStd, std::sqrt(std::max(0.0, s2[size_t(k)] / double(n_off_) - m * m))));
    }
  };
  stats(off_.obs, do_, obs_mean, obs_std);
  stats(off_.act, da_, act_mean, act_std);
}

}  // namespace otql
