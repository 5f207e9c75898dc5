#include "otql/cli/common.h"


#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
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

void write_summary_json(const std::string& path, const Json& summary, const Json& settings) {
  Json rows = Json::array();
  rows.push(summary);
  write_report_json(path, rows, settings);
}

namespace {
// An option's text as the JSON value it reads as: an integer, a number, or the text.
Json option_value(const std::string& v) {
  char* end = nullptr;
  errno = 0;
  const long long i = std::strtoll(v.c_str(), &end, 10);
  if (!v.empty() && *end == '\0' && errno == 0) return Json(int64_t(i));
  const double d = std::strtod(v.c_str(), &end);
  if (!v.empty() && *end == '\0' && std::isfinite(d)) return Json(d);
  return Json(v);
}
}  // namespace

Json option_settings(const CLI::App& app) {
  Json j = Json::object();
  for (const CLI::Option* o : app.get_options()) {
    const std::string name = o->get_name();
    if (name == "--help" || name == "--token" || name == "--json") continue;
    const auto& given = o->results();
    if (o->get_expected_max() > 1 || given.size() > 1) {
      Json a = Json::array();
      for (const auto& v : given) a.push(option_value(v));
      j.set(name, a);
    } else if (o->get_type_size() == 0) {  // a flag
      j.set(name, o->count() > 0);
    } else {
      j.set(name, option_value(given.empty() ? o->get_default_str() : given.front()));
    }
  }
  return j;
}

std::string did_you_mean(CLI::App& app, int argc, char** argv) {
  CLI::App* cur = &app;
  int i = 1;
  // Walk down the subcommands given (bench update, ...).
  for (; i < argc && argv[i][0] != '-'; ++i) {
    CLI::App* sub = nullptr;
    for (auto* s : cur->get_subcommands({}))
      if (s->get_name() == argv[i]) sub = s;
    if (!sub) {
      std::vector<std::string> names;
      for (auto* s : cur->get_subcommands({})) names.push_back(s->get_name());
      if (names.empty()) break;  // a positional argument (config overrides)
      const std::string guess = closest_match(argv[i], names);
      return guess.empty() ? "" : "did you mean '" + guess + "'?";
    }
    cur = sub;
  }
  std::vector<std::string> options;
  for (const CLI::Option* o : cur->get_options())
    for (const auto& n : o->get_lnames()) options.push_back("--" + n);
  for (; i < argc; ++i) {
    std::string a = argv[i];
    if (a.rfind("--", 0) != 0) continue;
    a = a.substr(0, a.find('='));
    if (std::find(options.begin(), options.end(), a) != options.end()) continue;
    const std::string guess = closest_match(a, options);
    if (!guess.empty()) return "did you mean " + guess + "?";
  }
  return "";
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
