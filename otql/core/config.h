// Typed YAML configuration: structs describe their keys once through `visit`, and the same
// description loads (with validation), dumps (the resolved config.yaml), lists known keys and
// documents them (`otql config show`: otql/core/config_describe.h).
//
//   struct TrainConfig {
//     int64_t steps = 1000;
//     template <class V> void visit(V& v) { v("steps", steps, at_least(1)); }
//   };
//
// Errors name the file, the line and the full key path, e.g.
//   configs/toy/moons.yaml:7: train.steps: expected an integer, got 'abc'
// and are thrown as ConfigError, which the CLI turns into exit code 2 before any work starts.
#pragma once

#include <yaml-cpp/yaml.h>

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace otql {

struct ConfigError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// Where a value came from: a file and line, or the command line (line = argument number).
struct ConfigOrigin {
  std::string file;
  int line = 0;
  bool command_line = false;  // a key=value argument (file holds its text)
  std::string str() const;
};

// A YAML document flattened to key paths ("train.steps") with `base:` includes merged and
// command-line overrides applied. Leaves are scalars or sequences.
class ConfigTree {
 public:
  struct Entry {
    YAML::Node node;
    ConfigOrigin origin;
  };

  // Loads `path`; a top-level `base: other.yaml` (or a list) is loaded first, relative to the file.
  static ConfigTree load_file(const std::string& path);
  // Applies "a.b=value" (value parsed as YAML, so lists like [256,256] work).
  void apply_override(const std::string& assignment, int arg_index);
  void apply_overrides(const std::vector<std::string>& assignments);

  const std::map<std::string, Entry>& entries() const { return entries_; }
  const Entry* find(const std::string& key) const;
  std::string source() const { return source_; }

  // Path keys (Check::path) in a file resolve against that file's directory; the run's own
  // config.yaml from before paths were stored absolute resolves them against the current
  // directory, as they were written (load_run_config).
  bool file_paths_from_cwd = false;

 private:
  void merge_node(const YAML::Node& node, const std::string& prefix, const std::string& file);
  std::map<std::string, Entry> entries_;
  std::string source_ = "<defaults>";
};

// ---- value checks --------------------------------------------------------------------------
struct Check {
  std::function<std::optional<std::string>(double)> number;              // error text or none
  std::function<std::optional<std::string>(const std::string&)> text;
  std::string what;  // the rule in words ("in [0, 1]", ">= 1"), shown by `otql config show`
  // A file or folder name: a relative one resolves against the directory of the config file
  // that set it, or the current directory for a command-line key=value, and is kept absolute
  // (so the run's config.yaml works from anywhere).
  bool path = false;
};
Check in_range(double lo, double hi);      // lo <= x <= hi
Check positive();                          // x > 0
Check at_least(double lo);                 // x >= lo
Check even_at_least(double lo);            // an even integer >= lo
Check one_of(std::vector<std::string> choices);
Check readable_file_or_empty();            // a path that opens for reading (empty: unset)
Check file_path();                         // a path (file or folder; may not exist yet)

// The candidate closest to `word` by edit distance, if close enough to be a typo (at most 1 edit
// for words up to 4 characters, else a third of the word's length); "" otherwise.
std::string closest_match(const std::string& word, const std::vector<std::string>& candidates);

// ---- visitors ------------------------------------------------------------------------------
// Fills a struct from a ConfigTree; remembers which keys it consumed.
class ConfigReader {
 public:
  explicit ConfigReader(const ConfigTree& tree) : tree_(tree) {}

  template <class T>
  void operator()(const char* key, T& value, const Check& check = {}) {
    const std::string path = join(key);
    known_.insert(path);
    const auto* e = tree_.find(path);
    if (!e) {  // keep the default (a relative default path: the current directory's)
      if constexpr (std::is_same_v<T, std::string>)
        if (check.path) value = resolve_path(value, ConfigOrigin{"", 0, true});
      return;
    }
    value = convert<T>(*e, path);
    if (check.path) {
      if constexpr (std::is_same_v<T, std::string>) value = resolve_path(value, e->origin);
      if constexpr (std::is_same_v<T, std::vector<std::string>>)
        for (auto& p : value) p = resolve_path(p, e->origin);
    }
    validate(value, check, *e, path);
  }

  template <class S>
  void section(const char* key, S& s) {
    const std::string path = join(key);
    known_.insert(path);  // an empty `key:` section is allowed
    if (const auto* e = tree_.find(path); e && !e->node.IsNull())
      fail(e->origin, path, "expected a mapping (a section), got a value");
    prefix_.push_back(key);
    s.visit(*this);
    prefix_.pop_back();
  }

  // Throws for the first key in the tree that no visited struct knows.
  void reject_unknown() const;

 private:
  std::string join(const char* key) const;
  std::string resolve_path(const std::string& p, const ConfigOrigin& o) const;
  [[noreturn]] static void fail(const ConfigOrigin& o, const std::string& path, const std::string& what);
  template <class T>
  T convert(const ConfigTree::Entry& e, const std::string& path) const;
  template <class T>
  void validate(const T& v, const Check& c, const ConfigTree::Entry& e, const std::string& path) const;

  const ConfigTree& tree_;
  std::vector<std::string> prefix_;
  std::set<std::string> known_;
};

// A run's own config.yaml (`<run>/config.yaml`) with overrides: as load_config, except that a
// relative path in the file (a run from before paths were stored absolute) resolves against the
// current directory, as it did when the run was made.
template <class C>
C load_run_config(const std::string& file, const std::vector<std::string>& overrides);

// Emits a struct as YAML (the resolved config.yaml of a run).
class ConfigWriter {
 public:
  ConfigWriter() { out_ << YAML::BeginMap; }
  template <class T>
  void operator()(const char* key, const T& value, const Check& = {}) {
    out_ << YAML::Key << key << YAML::Value;
    if constexpr (std::is_same_v<T, double>) out_ << YAML::Precision(10);
    out_ << value;
  }
  template <class S>
  void section(const char* key, S& s) {
    out_ << YAML::Key << key << YAML::Value << YAML::BeginMap;
    s.visit(*this);
    out_ << YAML::EndMap;
  }
  std::string str() {
    out_ << YAML::EndMap;
    return std::string(out_.c_str()) + "\n";
  }

 private:
  YAML::Emitter out_;
};

// Applies overrides to `tree`, fills a C from it, rejects unknown keys.
template <class C>
C config_from_tree(ConfigTree tree, const std::vector<std::string>& overrides) {
  tree.apply_overrides(overrides);
  C cfg;
  ConfigReader reader(tree);
  cfg.visit(reader);
  reader.reject_unknown();
  return cfg;
}

// Loads `file` (may be empty: defaults only), applies overrides, fills `cfg`, rejects unknown keys.
template <class C>
C load_config(const std::string& file, const std::vector<std::string>& overrides) {
  return config_from_tree<C>(file.empty() ? ConfigTree{} : ConfigTree::load_file(file), overrides);
}

template <class C>
C load_run_config(const std::string& file, const std::vector<std::string>& overrides) {
  ConfigTree tree = ConfigTree::load_file(file);
  tree.file_paths_from_cwd = true;
  return config_from_tree<C>(std::move(tree), overrides);
}

template <class C>
std::string dump_config(C cfg) {
  ConfigWriter w;
  cfg.visit(w);
  return w.str();
}

// ---- template definitions ------------------------------------------------------------------
namespace detail {
template <class T> struct TypeName { static constexpr const char* value = "a value"; };
template <> struct TypeName<bool> { static constexpr const char* value = "a boolean"; };
template <> struct TypeName<int> { static constexpr const char* value = "an integer"; };
template <> struct TypeName<int64_t> { static constexpr const char* value = "an integer"; };
template <> struct TypeName<double> { static constexpr const char* value = "a number"; };
template <> struct TypeName<std::string> { static constexpr const char* value = "a string"; };
template <> struct TypeName<std::vector<int64_t>> { static constexpr const char* value = "a list of integers"; };
template <> struct TypeName<std::vector<double>> { static constexpr const char* value = "a list of numbers"; };
template <> struct TypeName<std::vector<std::string>> { static constexpr const char* value = "a list of strings"; };
std::string describe(const YAML::Node& n);
}  // namespace detail

template <class T>
T ConfigReader::convert(const ConfigTree::Entry& e, const std::string& path) const {
  const auto& n = e.node;
  constexpr bool is_list = std::is_same_v<T, std::vector<int64_t>> || std::is_same_v<T, std::vector<double>> ||
                          std::is_same_v<T, std::vector<std::string>>;
  const bool shape_ok = is_list ? n.IsSequence() : n.IsScalar();
  if (shape_ok) {
    try {
      return n.as<T>();
    } catch (const YAML::Exception&) {
    }
  }
  fail(e.origin, path, std::string("expected ") + detail::TypeName<T>::value + ", got " + detail::describe(n));
}

template <class T>
void ConfigReader::validate(const T& v, const Check& c, const ConfigTree::Entry& e,
                            const std::string& path) const {
  std::optional<std::string> err;
  if constexpr (std::is_arithmetic_v<T> && !std::is_same_v<T, bool>) {
    if (c.number) err = c.number(static_cast<double>(v));
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (c.text) err = c.text(v);
  } else if constexpr (std::is_same_v<T, std::vector<int64_t>> || std::is_same_v<T, std::vector<double>>) {
    if (c.number)
      for (auto x : v)
        if (!err) err = c.number(static_cast<double>(x));
  }
  if (err) fail(e.origin, path, *err);
}

}  // namespace otql
