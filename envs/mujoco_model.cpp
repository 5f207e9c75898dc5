#include "envs/mujoco_model.h"

#include <spdlog/spdlog.h>

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <string>

namespace otql {

namespace {
struct VfsDeleter {
  void operator()(mjVFS* v) const {
    mj_deleteVFS(v);
    delete v;
  }
};
}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    // MuJoCo calls these from C; the library is built with unwind tables (Debian's x86-64
    // default), so the exception reaches the caller of the MuJoCo function.
    mju_user_error = [](const char* msg) { throw std::runtime_error(std::string("MuJoCo error: ") + msg); };
    mju_user_warning = [](const char* msg) { spdlog::warn("MuJoCo warning: {}", msg); };
  });
}

MjModelPtr load_model_from_xml(const std::string& xml, const std::string& name) {
  install_mujoco_handlers();
  // mjVFS holds 2000 file slots (~2 MB): heap, not stack.
  std::unique_ptr<mjVFS, VfsDeleter> vfs(new mjVFS);
  mj_defaultVFS(vfs.get());
  const std::string file = "model.xml";
  if (mj_makeEmptyFileVFS(vfs.get(), file.c_str(), int(xml.size())) != 0)
    throw std::runtime_error(name + ": MuJoCo: cannot create the in-memory model file");
  const int idx = mj_findFileVFS(vfs.get(), file.c_str());
  std::memcpy(vfs->filedata[idx], xml.data(), xml.size());
  char err[1024] = {0};
  mjModel* m = mj_loadXML(file.c_str(), vfs.get(), err, sizeof err);
  if (!m) throw std::runtime_error(name + ": MuJoCo: " + err);
  return MjModelPtr(m, MjModelDeleter());
}

MjModelPtr load_model_from_file(const std::string& path) {
  install_mujoco_handlers();
  char err[1024] = {0};
  mjModel* m = mj_loadXML(path.c_str(), nullptr, err, sizeof err);
  if (!m) throw std::runtime_error(path + ": MuJoCo: " + err);
  return MjModelPtr(m, MjModelDeleter());
}

MjDataPtr make_data(const mjModel* m) {
  install_mujoco_handlers();
  mjData* d = mj_makeData(m);
  if (!d) throw std::runtime_error("MuJoCo: mj_makeData failed");
  return MjDataPtr(d);
}

}  // namespace otql
