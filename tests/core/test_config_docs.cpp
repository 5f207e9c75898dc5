// `otql config show`: every key of every subcommand's config (and of every registered agent)
// has a description, types, defaults and rules come from the `visit` methods, and the listed
// values read back as the same config.
#include <catch2/catch.hpp>

#include <algorithm>
#include <set>

#include "otql/cli/config_schemas.h"

using namespace otql;

namespace {
// The listing of `schema` for each agent where it has an agent section, else the plain one.
std::vector<std::vector<ConfigKey>> listings_of(const cli::ConfigSchema& schema) {
  std::vector<std::vector<ConfigKey>> out{schema.describe("", {})};
  const auto& keys = out.front();
  if (std::any_of(keys.begin(), keys.end(), [](const ConfigKey& k) { return k.path == "agent.name"; }))
    for (const auto& name : agent_names()) out.push_back(schema.describe("", {"agent.name=" + name}));
  return out;
}

std::string joined_lines(const std::set<std::string>& items) {
  std::string out;
  for (const auto& s : items) out += (out.empty() ? "" : "; ") + s;
  return out;
}

const ConfigKey& config_key(const std::vector<ConfigKey>& keys, const std::string& path) {
  static const ConfigKey none;
  for (const auto& k : keys)
    if (k.path == path) return k;
  FAIL_CHECK("no key " << path);
  return none;
}
}  // namespace

TEST_CASE("every config key of every subcommand and agent has a description", "[config][docs]") {
  std::set<std::string> missing, used;
  for (const auto& schema : cli::config_schemas())
    for (const auto& keys : listings_of(schema))
      for (const auto& k : keys) {
        if (k.description.empty()) missing.insert(schema.name + ": " + k.path);
        used.insert(k.doc_key);
      }
  std::set<std::string> stale;
  for (const auto& [entry, text] : config_docs())
    if (!used.count(entry)) stale.insert(entry);
  {
    INFO("keys without a line in otql/core/config_docs.cpp: " << joined_lines(missing));
    CHECK(missing.empty());
  }
  {
    INFO("lines of otql/core/config_docs.cpp that no key uses (a renamed or removed key?): " << joined_lines(stale));
    CHECK(stale.empty());
  }
}

TEST_CASE("config show lists resolved values, defaults, types and rules", "[config][docs]") {
  const auto& train = cli::config_schemas().front();
  REQUIRE(train.name == "train");
  const auto keys = train.describe("", {"runner.steps=7", "runner.gamma=0.5"});
  const auto& steps = config_key(keys, "runner.steps");
  CHECK(steps.value == "7");
  CHECK(steps.default_value == "20000");
  CHECK(steps.type == "integer");
  CHECK(steps.constraint == ">= 0");
  CHECK(steps.description.find("gradient steps") != std::string::npos);
  CHECK(config_key(keys, "runner.gamma").constraint == "in [0, 1]");
  CHECK(config_key(keys, "runner.gamma").value == "0.5");
  CHECK(config_key(keys, "runner.mode").constraint == "one of offline|online|offline_to_online|rounds");
  CHECK(config_key(keys, "agent.flow.hidden").constraint == "each >= 1");
  CHECK(config_key(keys, "agent.flow.hidden").type == "list of integers");
  CHECK(config_key(keys, "agent.flow.fourier_dim").constraint == "even, >= 2");
  CHECK(config_key(keys, "dataset.path").value == "\"\"");
  CHECK(config_key(keys, "agent.base_checkpoint").constraint == "a readable file, or empty (relative: to the config file's folder)");
}

TEST_CASE("config show: the agent section follows agent.name, with that agent's defaults", "[config][docs]") {
  const auto& train = cli::config_schemas().front();
  const auto fql = train.describe("", {"agent.name=fql"});
  CHECK(config_key(fql, "agent.name").value == "fql");
  CHECK(config_key(fql, "agent.name").default_value == "otql");  // the built-in agent
  CHECK(config_key(fql, "agent.alpha").default_value == "10");
  CHECK(config_key(fql, "agent.flow.nfe").default_value == "10");  // fql's, not otql's 2
  CHECK(config_key(fql, "agent.flow.nfe").description.find("distillation") != std::string::npos);  // fql's meaning
  CHECK(config_key(train.describe("", {}), "agent.flow.nfe").default_value == "2");
  for (const auto& k : fql) CHECK(k.path != "agent.coupling.kind");  // otql's keys are gone
}

TEST_CASE("config show: bad input is the loader's ConfigError", "[config][docs]") {
  const auto& train = cli::config_schemas().front();
  CHECK_THROWS_AS(train.describe("", {"runner.stpes=1"}), ConfigError);
  CHECK_THROWS_WITH(train.describe("", {"agent.name=td3"}), Catch::Contains("agent.name: 'td3' is not one of"));
}

TEST_CASE("config show: every listed value reads back as the same config", "[config][docs]") {
  for (const auto& schema : cli::config_schemas())
    for (const auto& keys : listings_of(schema)) {
      std::vector<std::string> overrides;
      for (const auto& k : keys) overrides.push_back(k.path + "=" + k.value);
      const auto again = schema.describe("", overrides);
      REQUIRE(again.size() == keys.size());
      for (size_t i = 0; i < keys.size(); ++i) {
        INFO(schema.name << ": " << keys[i].path);
        CHECK(again[i].value == keys[i].value);
      }
    }
}
