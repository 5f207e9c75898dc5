// Config discovery (`otql config show`): every key of a config with its resolved value, type,
// default, rule and a one-line description, taken from the same `visit` methods that load and
// dump it, so the listing cannot drift from what the loader accepts. The descriptions are one
// table (config_docs.cpp) keyed by key path: the structs stay one `v(...)` line per key.
#pragma once

#include <map>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "otql/core/config.h"
#include "otql/core/json.h"

namespace otql {

struct ConfigKey {
  std::string path;           // runner.steps
  std::string type;           // integer, list of numbers, ...
  std::string value;          // the resolved value, as YAML flow text (what an override would take)
  std::string default_value;  // the same for the built-in default
  std::string constraint;     // the check in words (">= 1", "one of a|b"); empty: any value of the type
  std::string description;    // empty where the table has no line for it (tests/core/test_config_docs.cpp fails)
  std::string doc_key;        // the table entry it came from (the test also fails for an entry no key uses)
};

// The description table: "path" or "scope:path" (scope: a `config show --for` name or an agent
// name, for a key whose meaning differs there) → one line.
const std::map<std::string, std::string>& config_docs();
// The line for `path`: its longest documented suffix of at least two components ("agent.flow.nfe"
// falls back to "flow.nfe", shared with the moons study's flow section; a one-component path
// must match whole), trying each of `scopes` (innermost first) before the unscoped entry. Empty
// if none; `matched` gets the table key used.
std::string config_doc(const std::string& path, const std::vector<std::string>& scopes,
                       std::string* matched = nullptr);

// A visitor that records the keys of a struct in visit order.
class ConfigDescriber {
 public:
  // `command`: the first doc scope. `resolved`: set on the pass over the defaults, whose
  // key-choosing values (agent.name) then follow the resolved pass (see follow()).
  explicit ConfigDescriber(std::string command, const ConfigDescriber* resolved = nullptr)
      : scopes_{std::move(command)}, resolved_(resolved) {}

  template <class T>
  void operator()(const char* key, const T& value, const Check& check = {}) {
    ConfigKey k;
    k.path = join(key);
    k.type = type_name(detail::TypeName<T>::value);
    k.value = yaml_text(value);
    constexpr bool is_list = std::is_same_v<T, std::vector<int64_t>> || std::is_same_v<T, std::vector<double>> ||
                            std::is_same_v<T, std::vector<std::string>>;
    k.constraint = is_list && !check.what.empty() ? "each " + check.what : check.what;  // checked per element
    k.description = config_doc(k.path, scopes_, &k.doc_key);
    keys_.push_back(std::move(k));
  }
  template <class S>
  void section(const char* key, S& s) {
    prefix_.push_back(key);
    s.visit(*this);
    prefix_.pop_back();
  }

  // For a key whose value decides which keys come next (agent.name: that agent's keys):
  // returns `value` on the resolved pass and remembers it; the pass over the defaults gets the
  // resolved choice instead, so that it lists the same keys, with that choice's defaults.
  std::string follow(const char* key, const std::string& value);
  // Keys visited inside `f` look for "<scope>:" descriptions first (an agent's own meanings).
  template <class F>
  void scoped(const std::string& scope, F&& f) {
    scopes_.insert(scopes_.begin(), scope);
    f();
    scopes_.erase(scopes_.begin());
  }

  const std::vector<ConfigKey>& keys() const { return keys_; }

 private:
  std::string join(const char* key) const;
  static std::string type_name(const std::string& with_article);  // "an integer" → "integer"
  template <class T>
  static std::string yaml_text(const T& value) {
    YAML::Emitter e;
    e.SetDoublePrecision(10);  // as ConfigWriter: the text reads back as the same value
    e << YAML::Flow << value;
    return e.c_str();
  }

  std::vector<std::string> prefix_, scopes_;
  std::vector<ConfigKey> keys_;
  std::map<std::string, std::string> choices_;
  const ConfigDescriber* resolved_;
};

// Every key of `resolved` (a loaded config) with the defaults of a default-constructed C.
// `command` is the doc scope (the `config show --for` name).
template <class C>
std::vector<ConfigKey> describe_config(const std::string& command, C resolved) {
  ConfigDescriber now(command);
  resolved.visit(now);
  ConfigDescriber defaults(command, &now);
  C fresh;
  fresh.visit(defaults);
  std::map<std::string, std::string> default_of;
  for (const auto& k : defaults.keys()) default_of[k.path] = k.value;
  std::vector<ConfigKey> keys = now.keys();
  for (auto& k : keys) k.default_value = default_of[k.path];
  return keys;
}

// The keys as one JSON object, key path → typed value (numbers, booleans, strings, lists): the
// "settings" of a command's --json, so the file says what produced its figures.
Json settings_json(const std::vector<ConfigKey>& keys);

// The resolved config `cfg` as settings_json.
template <class C>
Json config_settings(const std::string& command, C cfg) {
  ConfigDescriber d(command);
  cfg.visit(d);
  return settings_json(d.keys());
}

}  // namespace otql
