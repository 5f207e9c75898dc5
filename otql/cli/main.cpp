// otql: one CLI with subcommands (`otql --help`, `otql <command> --help`).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <iostream>
#include <functional>
#include <string>

#include "otql/cli/common.h"
#include "otql/core/build_info.h"
#include "otql/core/machine.h"
#include "otql/core/process_setup.h"

// Runs before any shared library's initializer: see reexec_with_default_openmp_wait().
static void preinit_openmp(int, char** argv, char** envp) { otql::reexec_with_default_openmp_wait(argv, envp); }
__attribute__((section(".preinit_array"), used)) static void (*const otql_preinit)(int, char**, char**) = preinit_openmp;

int main(int argc, char** argv) {
  otql::ensure_fast_blas(argv);  // may re-execute this program once with a faster OpenBLAS kernel
  CLI::App app{"otql: optimal-transport Q-learning for flow policies"};
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // --json "settings" and --help show the defaults
  // --version: the build's revision, LibTorch, the BLAS in use and the machine, then exit 0.
  app.add_flag_callback(
      "--version",
      [] {},  // answered before parsing (below)
      "print otql's version (revision, LibTorch, BLAS, machine) and exit");
  std::function<int()> action;
  otql::cli::register_toy(app, action);
  otql::cli::register_bench(app, action);
  otql::cli::register_list(app, action);
  otql::cli::register_collect(app, action);
  otql::cli::register_train(app, action);
  otql::cli::register_pretrain(app, action);
  otql::cli::register_render(app, action);
  otql::cli::register_oracle(app, action);
  otql::cli::register_export(app, action);
  otql::cli::register_config(app, action);
  otql::cli::register_serve(app, action);
  if (argc >= 2 && std::string(argv[1]) == "--version") {
    std::printf("otql %s\n%s\n", otql::build_revision().c_str(), otql::machine_line().c_str());
    return 0;
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    const std::string hint = otql::cli::did_you_mean(app, argc, argv);
    if (!hint.empty()) std::cerr << hint << "\n";
    return 2;  // a bad flag is bad input, like a bad config
  }
  return otql::cli::guarded(action);
}
