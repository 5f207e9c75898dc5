// `otql config show --for CMD [--config F] [key=value ...]`: every key of a subcommand's
// config, resolved as that subcommand would load it, with its type, default, rule and a
// one-line description (otql/core/config_describe.h); `otql config check FILE...` loads many.
#include <algorithm>
#include <iostream>

#include "otql/cli/common.h"
#include "otql/cli/config_schemas.h"

namespace otql::cli {

namespace {

struct ShowArgs {
  std::string for_name = "train";
  std::string config;
  std::string format = "text";
  std::vector<std::string> overrides;
} g_show;

// "integer, default 20000, >= 0: gradient steps ..."
std::string comment(const ConfigKey& k) {
  std::string c = k.type + ", default " + k.default_value;
  if (!k.constraint.empty()) c += ", " + k.constraint;
  if (!k.description.empty()) c += ": " + k.description;
  return c;
}

// Pads `lines` (left part, comment) into one column of comments; a very long left part does
// not push every other comment to the right.
void print_aligned(const std::vector<std::pair<std::string, std::string>>& lines) {
  size_t width = 0;
  for (const auto& [left, c] : lines)
    if (!c.empty()) width = std::max(width, left.size());
  width = std::min<size_t>(width, 48);
  for (const auto& [left, c] : lines) {
    std::cout << left;
    if (!c.empty()) std::cout << std::string(width > left.size() ? width - left.size() : 0, ' ') << "  # " << c;
    std::cout << "\n";
  }
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) return parts;
    start = dot + 1;
  }
}

// text: `key.path = value  # ...`, one line per key (grep-able).
void print_text(const std::vector<ConfigKey>& keys) {
  std::vector<std::pair<std::string, std::string>> lines;
  for (const auto& k : keys) lines.emplace_back(k.path + " = " + k.value, comment(k));
  print_aligned(lines);
}

// yaml: the same as a nested config file with the comments (it loads back as --config).
void print_yaml(const std::vector<ConfigKey>& keys) {
  std::vector<std::pair<std::string, std::string>> lines;
  std::vector<std::string> open;  // the sections of the previous key (visit order keeps a section's keys together)
  for (const auto& k : keys) {
    auto parts = split_path(k.path);
    const std::string leaf = parts.back();
    parts.pop_back();
    size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    for (size_t i = common; i < parts.size(); ++i) lines.emplace_back(std::string(2 * i, ' ') + parts[i] + ":", "");
    open = parts;
    lines.emplace_back(std::string(2 * parts.size(), ' ') + leaf + ": " + k.value, comment(k));
  }
  print_aligned(lines);
}

int run_show() {
  const auto& schemas = config_schemas();
  const auto it =
      std::find_if(schemas.begin(), schemas.end(), [](const ConfigSchema& s) { return s.name == g_show.for_name; });
  const auto keys = it->describe(g_show.config, g_show.overrides);
  std::string source = g_show.config.empty() ? "built-in defaults" : g_show.config;
  if (!g_show.overrides.empty()) source += " + " + std::to_string(g_show.overrides.size()) + " override(s)";
  std::cout << "# " << it->command << " config: " << source << "\n";
  if (g_show.format == "yaml")
    print_yaml(keys);
  else
    print_text(keys);
  return 0;
}

// `otql config check [--for CMD] FILE...`: loads each file as CMD would (keys, types, ranges,
// `base:` chains) in one process; one line per file, exit 2 if any fails (the rest still checked).
struct CheckArgs {
  std::string for_name = "train";
  std::vector<std::string> files;
} g_check;

int run_check() {
  const auto& schemas = config_schemas();
  const auto it =
      std::find_if(schemas.begin(), schemas.end(), [](const ConfigSchema& s) { return s.name == g_check.for_name; });
  int bad = 0;
  for (const auto& f : g_check.files) {
    try {
      it->describe(f, {});
      std::cout << "ok    " << f << "\n";
    } catch (const std::exception& e) {
      std::cout << "FAIL  " << f << ": " << e.what() << "\n";
      ++bad;
    }
  }
  std::cout << g_check.files.size() - size_t(bad) << " of " << g_check.files.size() << " " << it->command
            << " configs load\n";
  return bad ? 2 : 0;
}

}  // namespace

void register_config(CLI::App& app, std::function<int()>& action) {
  auto* config = app.add_subcommand("config", "config discovery");
  config->require_subcommand(1);
  auto* show = config->add_subcommand(
      "show", "print every config key of a subcommand: resolved value, type, default, rule, description");
  std::vector<std::string> names;
  for (const auto& s : config_schemas()) names.push_back(s.name);
  show->add_option("--for", g_show.for_name, "the subcommand whose config to show (default: train)")
      ->check(CLI::IsMember(names));
  show->add_option("--config", g_show.config, "YAML config file, loaded as the subcommand would")
      ->check(CLI::ExistingFile);
  show->add_option("--format", g_show.format, "text (one line per key) | yaml (a commented config file)")
      ->check(CLI::IsMember({"text", "yaml"}));
  show->add_option("overrides", g_show.overrides, "config overrides section.key=value (agent.name=fql: fql's keys)");
  show->callback([&action] { action = run_show; });
  auto* check = config->add_subcommand(
      "check", "load config files as a subcommand would (keys, types, ranges, base: chains): one line each, exit 2 if any fails");
  check->add_option("--for", g_check.for_name, "the subcommand whose configs these are (default: train)")
      ->check(CLI::IsMember(names));
  check->add_option("files", g_check.files, "YAML config files")->required()->check(CLI::ExistingFile);
  check->callback([&action] { action = run_check; });
}

}  // namespace otql::cli
