// The config of every work-running subcommand, by the name `otql config show --for` takes. A
// header (not a .cpp of the CLI) so that tests/core/test_config_docs.cpp walks the same list.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "otql/cli/bench_configs.h"
#include "otql/cli/collect_config.h"
#include "otql/core/config_describe.h"
#include "otql/runner/moons_study.h"
#include "otql/runner/pretrain.h"
#include "otql/runner/train.h"

namespace otql::cli {

struct ConfigSchema {
  std::string name;     // train, bench-update, ...: the --for value and the docs' scope
  std::string command;  // the subcommand it configures, as typed
  // Loads the config as that subcommand does (ConfigError on a bad file or override) and lists its keys.
  std::function<std::vector<ConfigKey>(const std::string& file, const std::vector<std::string>& overrides)> describe;
};

template <class C>
ConfigSchema config_schema(const std::string& name, const std::string& command) {
  return {name, command, [name](const std::string& file, const std::vector<std::string>& overrides) {
            return describe_config(name, load_config<C>(file, overrides));
          }};
}

inline const std::vector<ConfigSchema>& config_schemas() {
  static const std::vector<ConfigSchema> schemas{
      config_schema<TrainConfig>("train", "otql train"),
      config_schema<CollectConfig>("collect", "otql collect"),
      config_schema<PretrainConfig>("pretrain", "otql pretrain"),
      config_schema<UpdateBenchConfig>("bench-update", "otql bench update"),
      config_schema<ActBenchConfig>("bench-act", "otql bench act"),
      config_schema<EnvBenchConfig>("bench-env", "otql bench env"),
      config_schema<SinkhornBenchConfig>("bench-sinkhorn", "otql bench sinkhorn"),
      config_schema<moons::MoonsStudyConfig>("toy-moons", "otql toy moons"),
      config_schema<ServeCommandConfig>("serve", "otql serve"),
  };
  return schemas;
}

}  // namespace otql::cli
