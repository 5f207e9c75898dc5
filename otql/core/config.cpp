#include "otql/core/config.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

namespace fs = std::filesystem;

namespace otql {

std::string ConfigOrigin::str() const {
  if (line <= 0) return file;
  return file + ":" + std::to_string(line);
}

namespace {

constexpr int kMaxIncludeDepth = 16;
// Bounds on what one config file may hold. yaml-cpp shares aliased nodes, so a small file of
// aliases of aliases ("billion laughs") expands without end when walked: the walk counts every
// visit and stops at these limits, naming the one that was hit.
constexpr int64_t kMaxNodes = 100000;
constexpr int kMaxDepth = 64;

// Rejects alias bombs, deep nesting and duplicate keys (yaml-cpp keeps both and reads the first).
void check_tree(const YAML::Node& n, const std::string& path, int depth, int64_t& visited) {
  if (++visited > kMaxNodes)
    throw ConfigError(path + ": more than " + std::to_string(kMaxNodes) +
                      " YAML nodes after alias expansion (an alias bomb?): refused");
  if (depth > kMaxDepth)
    throw ConfigError(path + ":" + std::to_string(n.Mark().line + 1) + ": nested deeper than " +
                      std::to_string(kMaxDepth) + " levels: refused");
  if (n.IsMap()) {
    std::set<std::string> keys;
    for (const auto& kv : n) {
      // A key must be a plain word ("? [a, b]: 1" makes a sequence or map a key).
      if (!kv.first.IsScalar())
        throw ConfigError(path + ":" + std::to_string(kv.first.Mark().line + 1) +
                          ": a key must be a plain name, not a list or a mapping");
      if (!keys.insert(kv.first.Scalar()).second)
        throw ConfigError(path + ":" + std::to_string(kv.first.Mark().line + 1) + ": duplicate key '" +
                          kv.first.Scalar() + "'");
      check_tree(kv.second, path, depth + 1, visited);
    }
  } else if (n.IsSequence()) {
    for (const auto& v : n) check_tree(v, path, depth + 1, visited);
  }
}

YAML::Node parse_file(const std::string& path) {
  if (!fs::exists(path)) throw ConfigError(path + ": config file not found");
  if (!fs::is_regular_file(path))
    throw ConfigError(path + ": not a regular file (a FIFO, device or directory is refused as a config)");
  try {
    // One document per config: a second `---` document would be ignored silently.
    const auto docs = YAML::LoadAllFromFile(path);
    if (docs.size() > 1)
      throw ConfigError(path + ":" + std::to_string(docs[1].Mark().line + 1) +
                        ": a second YAML document ('---'); a config is one document");
    YAML::Node root = docs.empty() ? YAML::Node() : docs.front();
    int64_t visited = 0;
    check_tree(root, path, 0, visited);
    return root;
  } catch (const YAML::ParserException& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ": cannot read config: " + e.what());
  }
}

void load_recursive(ConfigTree& tree, const std::string& path, int depth,
                    std::vector<std::string>& chain,
                    const std::function<void(const YAML::Node&, const std::string&)>& merge) {
  const std::string canon = fs::weakly_canonical(path).string();
  for (const auto& c : chain)
    if (c == canon) throw ConfigError(path + ": 'base' include cycle");
  if (depth > kMaxIncludeDepth) throw ConfigError(path + ": 'base' includes nested too deeply");
  YAML::Node root = parse_file(path);
  if (root.IsNull()) return;  // an empty file is a valid (empty) config
  if (!root.IsMap())
    throw ConfigError(path + ":" + std::to_string(root.Mark().line + 1) + ": top level must be a mapping");
  chain.push_back(canon);
  if (YAML::Node base = root["base"]) {
    std::vector<std::string> bases;
    if (base.IsScalar()) {
      bases.push_back(base.as<std::string>());
    } else if (base.IsSequence()) {
      for (const auto& b : base) {
        if (!b.IsScalar())
          throw ConfigError(path + ":" + std::to_string(b.Mark().line + 1) + ": base: list entries must be file names");
        bases.push_back(b.as<std::string>());
      }
    } else {
      throw ConfigError(path + ":" + std::to_string(base.Mark().line + 1) +
                        ": base: expected a file name or a list of file names");
    }
    for (const auto& b : bases) {
      fs::path p = fs::path(b).is_absolute() ? fs::path(b) : fs::path(path).parent_path() / b;
      load_recursive(tree, p.string(), depth + 1, chain, merge);
    }
  }
  chain.pop_back();
  YAML::Node own(YAML::NodeType::Map);
  for (const auto& kv : root)
    if (kv.first.as<std::string>() != "base") own[kv.first] = kv.second;
  merge(own, path);
}

}  // namespace

ConfigTree ConfigTree::load_file(const std::string& path) {
  ConfigTree tree;
  tree.source_ = path;
  std::vector<std::string> chain;
  try {
    load_recursive(tree, path, 0, chain,
                   [&](const YAML::Node& n, const std::string& file) { tree.merge_node(n, "", file); });
  } catch (const YAML::Exception& e) {  // whatever the checks above missed: still a config error
    throw ConfigError(path + ": cannot read config: " + e.what());
  }
  return tree;
}

void ConfigTree::merge_node(const YAML::Node& node, const std::string& prefix, const std::string& file) {
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    const std::string path = prefix.empty() ? key : prefix + "." + key;
    const YAML::Node& value = kv.second;
    if (value.IsMap()) {
      // A later file replaces a leaf with a section: drop the leaf so the section wins.
      entries_.erase(path);
      merge_node(value, path, file);
    } else {
      // A later file replaces a section with a leaf: drop the section's keys.
      for (auto it = entries_.lower_bound(path + "."); it != entries_.end() && it->first.rfind(path + ".", 0) == 0;)
        it = entries_.erase(it);
      entries_[path] = Entry{value, ConfigOrigin{file, value.Mark().line + 1}};
    }
  }
}

void ConfigTree::apply_override(const std::string& assignment, int arg_index) {
  const auto eq = assignment.find('=');
  const ConfigOrigin origin{"command line (argument '" + assignment + "')", 0};
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(origin.str() + ": expected key=value, e.g. train.steps=1000");
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  YAML::Node value;
  try {
    value = text.empty() ? YAML::Node(YAML::NodeType::Null) : YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(origin.str() + ": " + key + ": cannot parse value '" + text + "'");
  }
  YAML::Node wrapped(YAML::NodeType::Map);
  // Re-nest "a.b.c" so that merge_node applies the same replace rules as for files.
  std::vector<std::string> parts;
  std::stringstream ss(key);
  for (std::string p; std::getline(ss, p, '.');) {
    if (p.empty()) throw ConfigError(origin.str() + ": empty key component in '" + key + "'");
    parts.push_back(p);
  }
  YAML::Node cur = wrapped;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    cur[parts[i]] = YAML::Node(YAML::NodeType::Map);
    cur.reset(cur[parts[i]]);  // rebind (operator= would overwrite the node's content)
  }
  cur[parts.back()] = value;
  // `runner=` or `runner=3` would silently replace a whole section by a leaf.
  if (!value.IsMap()) {
    const auto it = entries_.lower_bound(key + ".");
    if (it != entries_.end() && it->first.rfind(key + ".", 0) == 0)
      throw ConfigError(origin.str() + ": '" + key + "' is a section (e.g. " + it->first +
                        "); set its keys one by one, " + it->first + "=...");
  }
  merge_node(wrapped, "", origin.file);
  (void)arg_index;
  // Override entries have no line of their own: the origin text names the argument.
  for (auto& [k, e] : entries_)
    if (e.origin.file == origin.file) e.origin.line = 0, e.origin.command_line = true;
}

void ConfigTree::apply_overrides(const std::vector<std::string>& assignments) {
  int i = 0;
  for (const auto& a : assignments) apply_override(a, ++i);
}

const ConfigTree::Entry* ConfigTree::find(const std::string& key) const {
  auto it = entries_.find(key);
  return it == entries_.end() ? nullptr : &it->second;
}

// ---- checks --------------------------------------------------------------------------------
namespace {
std::string num(double x) {
  std::ostringstream o;
  o << x;
  return o.str();
}
}  // namespace

Check in_range(double lo, double hi) {
  return {[=](double x) -> std::optional<std::string> {
            if (std::isfinite(x) && x >= lo && x <= hi) return std::nullopt;
            return "value " + num(x) + " out of range [" + num(lo) + ", " + num(hi) + "]";
          },
          {},
          "in [" + num(lo) + ", " + num(hi) + "]"};
}
Check positive() {
  return {[](double x) -> std::optional<std::string> {
            if (std::isfinite(x) && x > 0) return std::nullopt;
            return "value " + num(x) + " must be > 0";
          },
          {},
          "> 0"};
}
Check at_least(double lo) {
  return {[=](double x) -> std::optional<std::string> {
            if (std::isfinite(x) && x >= lo) return std::nullopt;
            return "value " + num(x) + " must be >= " + num(lo);
          },
          {},
          ">= " + num(lo)};
}
Check even_at_least(double lo) {
  return {[=](double x) -> std::optional<std::string> {
            if (std::isfinite(x) && x >= lo && std::fmod(x, 2.0) == 0) return std::nullopt;
            return "value " + num(x) + " must be an even number >= " + num(lo);
          },
          {},
          "even, >= " + num(lo)};
}
Check one_of(std::vector<std::string> choices) {
  std::string what;  // "one of a|b|c"; the empty choice shown as ""
  for (const auto& c : choices) what += (what.empty() ? "one of " : "|") + (c.empty() ? std::string("\"\"") : c);
  return {{},
          [=](const std::string& s) -> std::optional<std::string> {
            for (const auto& c : choices)
              if (c == s) return std::nullopt;
            std::string list;
            for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
            return "'" + s + "' is not one of: " + list;
          },
          what};
}

Check readable_file_or_empty() {
  // Checked when the config is read, so that `otql train` stops before it creates a run
  // directory (the file is opened for real later, by whatever reads it).
  return {{}, [](const std::string& s) -> std::optional<std::string> {
            if (s.empty()) return std::nullopt;
            std::error_code ec;
            if (fs::exists(s, ec) && !fs::is_regular_file(s, ec))
              return "'" + s + "' is not a regular file (a FIFO, device or directory would block or fail)";
            if (std::ifstream(s).good()) return std::nullopt;
            return "cannot open '" + s + "' for reading";
          },
          "a readable file, or empty (relative: to the config file's folder)", true};
}

Check file_path() {
  Check c;
  c.what = "a path (relative: to the config file's folder, or to the current one on the command line)";
  c.path = true;
  return c;
}

std::string closest_match(const std::string& word, const std::vector<std::string>& candidates) {
  const size_t limit = word.size() <= 4 ? 1 : word.size() / 3;
  std::string best;
  size_t best_d = limit + 1;
  for (const auto& c : candidates) {
    // Edit distance with transpositions (optimal string alignment): "trian" is 1 from "train".
    const size_t n = word.size(), m = c.size();
    std::vector<std::vector<size_t>> d(n + 1, std::vector<size_t>(m + 1));
    for (size_t a = 0; a <= n; ++a) d[a][0] = a;
    for (size_t b = 0; b <= m; ++b) d[0][b] = b;
    for (size_t a = 1; a <= n; ++a)
      for (size_t b = 1; b <= m; ++b) {
        d[a][b] = std::min({d[a - 1][b] + 1, d[a][b - 1] + 1, d[a - 1][b - 1] + (word[a - 1] == c[b - 1] ? 0 : 1)});
        if (a > 1 && b > 1 && word[a - 1] == c[b - 2] && word[a - 2] == c[b - 1])
          d[a][b] = std::min(d[a][b], d[a - 2][b - 2] + 1);
      }
    const std::vector<size_t> row = d[n];
    if (row[c.size()] < best_d) best_d = row[c.size()], best = c;
  }
  return best_d <= limit ? best : "";
}

// ---- reader --------------------------------------------------------------------------------
std::string ConfigReader::join(const char* key) const {
  std::string p;
  for (const auto& s : prefix_) p += s + ".";
  return p + key;
}

std::string ConfigReader::resolve_path(const std::string& p, const ConfigOrigin& o) const {
  if (p.empty() || fs::path(p).is_absolute()) return p;
  std::error_code ec;
  const fs::path base = o.command_line || tree_.file_paths_from_cwd ? fs::current_path(ec)
                                                                    : fs::absolute(o.file, ec).parent_path();
  return (base / p).lexically_normal().string();
}

void ConfigReader::fail(const ConfigOrigin& o, const std::string& path, const std::string& what) {
  throw ConfigError(o.str() + ": " + path + ": " + what);
}

void ConfigReader::reject_unknown() const {
  for (const auto& [key, e] : tree_.entries()) {
    if (known_.count(key)) continue;
    // Suggest the known keys of the same section.
    const auto dot = key.rfind('.');
    const std::string section = dot == std::string::npos ? "" : key.substr(0, dot + 1);
    std::string hint;
    for (const auto& k : known_) {
      if (k.rfind(section, 0) != 0) continue;
      std::string rest = k.substr(section.size());
      if (auto d = rest.find('.'); d != std::string::npos) rest = rest.substr(0, d) + ".*";
      if (hint.find(rest) == std::string::npos) hint += (hint.empty() ? "" : ", ") + rest;
    }
    const std::string guess = closest_match(key, std::vector<std::string>(known_.begin(), known_.end()));
    fail(e.origin, key, "unknown key" + (guess.empty() ? std::string() : "; did you mean " + guess + "?") +
                            (hint.empty() ? std::string() : " (known here: " + hint + ")"));
  }
}

namespace detail {
std::string describe(const YAML::Node& n) {
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  return "nothing (null)";
}
}  // namespace detail

}  // namespace otql
