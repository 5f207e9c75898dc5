// libFuzzer target: the episode intake behind SendEpisode, end to end without gRPC. Bytes that
// parse as an Episode and pass decode_episode are stored by EpisodeStore::append (written,
// read back whole, renamed) into a folder on tmpfs; the stored episode must read back with
// the decoded values, and every refusal must leave no file behind. Built by
// tests/fuzz/episode_store.sh with clang-14 and ASan + UBSan.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "otql/serve/decode.h"
#include "otql/serve/episode_store.h"

namespace {

otql::serve::PolicySpec spec(bool camera) {
  otql::serve::PolicySpec s;
  s.state_dim = 4, s.action_dim = 2, s.horizon = 3, s.task = "fuzz", s.agent = "fuzz";
  s.action_low = {-1.f, -1.f}, s.action_high = {1.f, 1.f};
  if (camera) s.cameras = {{"front", 2, 2, 3}}, s.instruction = true;
  return s;
}

// One store per spec, in a folder of its own under $FUZZ_STORE_DIR (tmpfs), emptied as it goes.
otql::serve::EpisodeStore& store(int k) {
  static const std::string root = [] {
    const char* d = std::getenv("FUZZ_STORE_DIR");
    return std::string(d ? d : "/dev/shm") + "/otql_fuzz_store_" + std::to_string(getpid());
  }();
  static otql::serve::EpisodeStore s0(root + "/state", 4, 2), s1(root + "/camera", 4, 2);
  return k == 0 ? s0 : s1;
}

}  // namespace

int64_t g_stored = 0, g_refused = 0;  // printed at exit (episode_store.sh reports them)

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const otql::serve::PolicySpec specs[2] = {spec(false), spec(true)};
  static const bool report = [] {
    std::atexit([] { std::fprintf(stderr, "episodes stored and read back: %lld, refused by the store: %lld\n",
                                  static_cast<long long>(g_stored), static_cast<long long>(g_refused)); });
    return true;
  }();
  (void)report;
  otql::serve::v1::Episode e;
  if (!e.ParseFromString(std::string(reinterpret_cast<const char*>(data), size))) return 0;
  for (int k = 0; k < 2; ++k) {
    otql::TransitionData d;
    if (!otql::serve::decode_episode(e, specs[k], d).empty()) continue;  // refused: nothing to store
    auto& st = store(k);
    const int64_t before = st.size();
    int64_t id = -1;
    try {
      id = st.append(d);
    } catch (const otql::IoError& err) {
      if (g_refused < 3) std::fprintf(stderr, "store refused: %s\n", err.what());
      // A refusal must leave nothing: the count is unchanged and no file of that id exists.
      if (st.size() != before || std::filesystem::exists(st.path(before))) std::abort();
      ++g_refused;
      continue;
    }
    const auto back = st.read(id);
    // What was acknowledged must be what reads back (the field named before the abort).
    const char* differs = back.n != d.n                                   ? "n"
                          : back.observations != d.observations           ? "observations"
                          : back.actions != d.actions                     ? "actions"
                          : back.next_observations != d.next_observations ? "next_observations"
                          : back.terminals != d.terminals                 ? "terminals"
                          : back.rewards != d.rewards                     ? "rewards"
                          : !d.images.empty() && back.images != d.images  ? "images"
                          : !d.images.empty() && back.next_images != d.next_images ? "next_images"
                                                                          : nullptr;
    if (differs) {
      std::fprintf(stderr, "stored episode %lld (spec %d, %lld steps) reads back with other %s\n",
                   static_cast<long long>(id), k, static_cast<long long>(d.n), differs);
      std::abort();
    }
    std::filesystem::remove(st.path(id));  // keep the folder small; ids go on counting
    ++g_stored;
  }
  return 0;
}
