// The episode store of `otql serve` and of rounds.source: external: one HDF5 file per episode in
// the dataset layout (docs/datasets.md), <dir>/ep_<id>.h5 with ids 0, 1, 2, ... in arrival order.
// append() writes ep_<id>.h5.part, reads it back through read_dataset (every key, checksums,
// shapes), fsyncs it, renames it into place and fsyncs the folder: only then is the episode
// acknowledged, so a killed server (SIGKILL) loses no acknowledged episode, and a failed write
// (disk full) leaves no file behind. Leftover .part files of a killed writer are removed on open.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>

#include "otql/core/errors.h"
#include "otql/data/dataset.h"

namespace otql::serve {

// append() failed for want of space (the disk, or a quota): a real capacity limit, so the
// episode may be sent again later (RESOURCE_EXHAUSTED). Other failures are plain IoError.
struct StoreFull : IoError {
  using IoError::IoError;
};

class EpisodeStore {
 public:
  // Creates `dir` if needed; counts ep_0.h5, ep_1.h5, ... (the first gap ends the count).
  EpisodeStore(std::string dir, int64_t obs_dim, int64_t act_dim);

  int64_t size() const;
  const std::string& dir() const { return dir_; }
  std::string path(int64_t id) const;

  // Stores `d` as the next episode and returns its id; StoreFull (nothing kept) when the disk
  // has no room for it, IoError (nothing kept) when it cannot be written or does not read back
  // for another reason.
  int64_t append(const TransitionData& d);
  // Reads episode `id` back (read_dataset checks), frames included, with its string attributes.
  TransitionData read(int64_t id, std::string* policy_version = nullptr, bool* demo = nullptr) const;
  // Until the store holds `count` episodes or `timeout` passes; true if it does.
  bool wait_for(int64_t count, std::chrono::milliseconds timeout) const;

 private:
  std::string dir_;
  int64_t obs_dim_, act_dim_;
  mutable std::mutex mu_;
  mutable std::condition_variable cv_;
  int64_t n_ = 0;
};

}  // namespace otql::serve
