#include "otql/cli/common.h"


#include <cerrno>
#include <filesystem>
#include <iostream>

#include "otql/core/config.h"
#include "otql/core/machine.h"
#include "otql/data/h5.h"
#include "otql/core/errors.h"
#include "otql/core/stop_signal.h"

namespace otql::cli {

void add_run_options(CLI::App* app, RunArgs& args, const std::string& config_name) {
  app->add_option("--config", args.config, "YAML config file (default: built-in defaults)")->check(CLI::ExistingFile);
  app->add_option("--out", args.out, "run directory (default: runs/<command>-<time>)");
  app->add_option("--json", args.json, "also write the figures as JSON to this file");
  app->add_flag("--overwrite", args.overwrite, "reuse an existing non-empty run directory");
  app->add_option("overrides", args.overrides, "config overrides section.key=value");
  app->footer("all config keys: otql config show --for " + config_name);
}

void write_summary_json(const std::string& path, const Json& summary) {
  Json rows = Json::array();
  rows.push(summary);
  write_report_json(path, rows);
}

int guarded(const std::function<int()>& body) {
  try {
    return body();
  } catch (const ConfigError& e) {
    std::cerr << "otql: config error: " << e.what() << "\n";
    return 2;
  } catch (const H5Error& e) {
    std::cerr << "otql: data error: " << e.what() << "\n";
    return 2;
  } catch (const std::invalid_argument& e) {
    std::cerr << "otql: invalid input: " << e.what() << "\n";
    return 2;
  } catch (const IoError& e) {
    std::cerr << "otql: I/O error: " << e.what() << "\n";
    return 4;
  } catch (const Stopped& e) {
    std::cerr << "otql: " << e.what() << "\n";
    return 128 + e.signal;  // 143 for SIGTERM, 130 for SIGINT, as a shell reports a killed process
  } catch (const std::filesystem::filesystem_error& e) {
    // A path that cannot be read or resolved is bad input (2); a full or read-only disk is an
    // output failure (4), as IoError.
    const std::string path = e.path1().empty() ? "" : e.path1().string() + ": ";
    const std::string path2 = e.path2().empty() ? "" : " (and " + e.path2().string() + ")";
    const auto c = e.code();
    const bool output = c == std::errc::no_space_on_device || c == std::errc::read_only_file_system ||
                        c.value() == EDQUOT || c == std::errc::file_too_large;
    std::cerr << "otql: " << (output ? "I/O error: " : "file error: ") << path << c.message() << path2 << "\n";
    return output ? 4 : 2;
  } catch (const NumericalError& e) {
    std::cerr << "otql: numerical error: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    std::cerr << "otql: error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace otql::cli
