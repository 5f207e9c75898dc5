// RAII for MuJoCo: one shared mjModel per task, one mjData per thread (mujoco_mpc style).
#pragma once

#include <mujoco/mujoco.h>

#include <memory>
#include <string>

namespace otql {

struct MjModelDeleter {
  void operator()(mjModel* m) const { mj_deleteModel(m); }
};
struct MjDataDeleter {
  void operator()(mjData* d) const { mj_deleteData(d); }
};
using MjModelPtr = std::shared_ptr<const mjModel>;
using MjDataPtr = std::unique_ptr<mjData, MjDataDeleter>;

// Compiles MJCF text through MuJoCo's virtual file system. `name` is used in errors, which
// carry MuJoCo's own message: std::runtime_error("<name>: MuJoCo: <error>").
MjModelPtr load_model_from_xml(const std::string& xml, const std::string& name);
// Loads an MJCF file from disk, with the same error reporting.
MjModelPtr load_model_from_file(const std::string& path);

MjDataPtr make_data(const mjModel* m);

// otql's handlers for MuJoCo's errors and warnings, installed by the two loaders above (and
// callable directly): an error throws std::runtime_error("MuJoCo error: <message>") instead of
// MuJoCo's default (print "Press Enter to exit", read stdin, exit 1, write MUJOCO_LOG.TXT into
// the working directory); a warning goes to the log (spdlog warn), never to a file. Idempotent.
void install_mujoco_handlers();

}  // namespace otql
