#include "otql/serve/episode_store.h"

#include <fcntl.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "otql/core/errors.h"
#include "otql/data/h5.h"
#include "otql/data/dataset_image.h"

namespace fs = std::filesystem;

namespace otql::serve {

namespace {

void fsync_path(const std::string& p, bool dir) {
  const int fd = ::open(p.c_str(), (dir ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
  if (fd < 0) throw IoError(p + ": cannot open for fsync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw IoError(p + ": fsync failed: " + std::strerror(err));
}

void write_bytes(const std::string& p, const std::string& bytes) {
  const int fd = ::open(p.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw IoError(p + ": cannot create: " + std::strerror(errno));
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      const int err = n < 0 ? errno : ENOSPC;
      ::close(fd);
      const std::string what = p + ": write failed after " + std::to_string(done) + " of " + std::to_string(bytes.size()) +
                               " bytes: " + std::strerror(err);
      // No room (the disk, a quota, a file size limit): a capacity limit, not a fault.
      if (err == ENOSPC || err == EDQUOT || err == EFBIG) throw StoreFull(what);
      throw IoError(what);
    }
    done += size_t(n);
  }
  const int rc = ::fsync(fd), err = errno;
  ::close(fd);
  if (rc != 0 && (err == ENOSPC || err == EDQUOT)) throw StoreFull(p + ": fsync failed: " + std::strerror(err));
  if (rc != 0) throw IoError(p + ": fsync failed: " + std::strerror(err));
}

void remove_quietly(const std::string& p) {
  std::error_code ec;
  fs::remove(p, ec);
}

}  // namespace

EpisodeStore::EpisodeStore(std::string dir, int64_t obs_dim, int64_t act_dim)
    : dir_(std::move(dir)), obs_dim_(obs_dim), act_dim_(act_dim) {
  std::error_code ec;
  fs::create_directories(dir_, ec);
  if (ec || !fs::is_directory(dir_)) throw IoError(dir_ + ": cannot create the episode store: " + ec.message());
  for (const auto& e : fs::directory_iterator(dir_, ec))
    if (e.path().filename().string().find(".part") != std::string::npos) remove_quietly(e.path().string());
  while (fs::exists(path(n_))) ++n_;
}

std::string EpisodeStore::path(int64_t id) const { return dir_ + "/ep_" + std::to_string(id) + ".h5"; }

int64_t EpisodeStore::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return n_;
}

int64_t EpisodeStore::append(const TransitionData& d) {
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t id = n_;
  const std::string final_path = path(id), part = final_path + ".part";
  bool renamed = false;
  // Room for twice the data and 256 KiB of HDF5 metadata, asked before anything is written:
  // HDF5's own failure paths on a full disk are not all clean (an unflushable file can stay
  // in its open-file list), so a full disk is refused here when it can be seen coming.
  uint64_t frames = 0;
  for (size_t k = 0; k < d.images.size(); ++k) frames += d.images[k].size() + d.next_images[k].size();
  const uint64_t need = 2 * uint64_t(d.n) * uint64_t(2 * d.obs_dim + d.act_dim + 4) * 4 + 2 * frames + (256u << 10);
  const auto free_bytes = [&]() -> uint64_t {
    struct statvfs v {};
    return ::statvfs(dir_.c_str(), &v) == 0 ? uint64_t(v.f_bavail) * uint64_t(v.f_frsize) : UINT64_MAX;
  };
  try {
    if (const uint64_t f = free_bytes(); f < need)
      throw StoreFull(std::to_string(f >> 10) + " KiB free, " + std::to_string(need >> 10) + " KiB needed");
    // Built in memory (HDF5 never writes to this disk: see H5Writer's in_memory), written here.
    const std::string bytes = dataset_image(part, d);
    write_bytes(part, bytes);  // written and fsynced, or IoError
    read_dataset(part, obs_dim_, act_dim_, true);  // what is on disk reads back whole, frames included
    std::error_code ec;
    fs::rename(part, final_path, ec);
    if (ec) throw IoError(final_path + ": cannot rename into place: " + ec.message());
    renamed = true;
    fsync_path(dir_, true);
  } catch (const std::exception& e) {
    // The part file and H5Writer's temp file beside it (<part>.tmp.<pid>); the episode itself if
    // it was renamed but the folder could not be synced (it was never acknowledged).
    remove_quietly(part);
    std::error_code ec;
    const std::string stem = fs::path(part).filename().string();
    for (fs::directory_iterator it(dir_, ec), end; !ec && it != end; it.increment(ec))
      if (it->path().filename().string().rfind(stem, 0) == 0) remove_quietly(it->path().string());
    if (renamed) remove_quietly(final_path);
    const std::string what = "episode store " + dir_ + ": episode " + std::to_string(id) + " not stored: " + e.what() +
                             "; nothing of it was kept";
    // Out of space (seen before writing, or the write failed and the room is not there now):
    // a capacity limit; any other failure is not.
    if (dynamic_cast<const StoreFull*>(&e) || free_bytes() < need) throw StoreFull(what + " (no room: the disk, a quota or a file size limit)");
    throw IoError(what);
  }
  ++n_;
  cv_.notify_all();
  return id;
}

TransitionData EpisodeStore::read(int64_t id, std::string* policy_version, bool* demo) const {
  const std::string p = path(id);
  auto d = read_dataset(p, obs_dim_, act_dim_, true);
  if (policy_version || demo) {
    H5Reader r(p);
    if (policy_version) *policy_version = r.attr_string("policy_version", "0");
    if (demo) *demo = r.attr_string("demo", "0") == "1";
  }
  return d;
}

bool EpisodeStore::wait_for(int64_t count, std::chrono::milliseconds timeout) const {
  std::unique_lock<std::mutex> lock(mu_);
  return cv_.wait_for(lock, timeout, [&] { return n_ >= count; });
}

}  // namespace otql::serve
