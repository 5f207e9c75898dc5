#include "otql/core/config_describe.h"

namespace otql {

std::string ConfigDescriber::join(const char* key) const {
  std::string p;
  for (const auto& s : prefix_) p += s + ".";
  return p + key;
}

std::string ConfigDescriber::type_name(const std::string& with_article) {
  for (const char* article : {"a ", "an "})
    if (with_article.rfind(article, 0) == 0) return with_article.substr(std::char_traits<char>::length(article));
  return with_article;
}

std::string ConfigDescriber::follow(const char* key, const std::string& value) {
  const std::string path = join(key);
  if (!resolved_) return choices_[path] = value;
  const auto it = resolved_->choices_.find(path);
  return it == resolved_->choices_.end() ? value : it->second;
}

std::string config_doc(const std::string& path, const std::vector<std::string>& scopes, std::string* matched) {
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  const auto& docs = config_docs();
  // Longest suffix first, so that a full path beats a shared struct's entry.
  for (size_t i = 0; i == 0 || parts.size() - i >= 2; ++i) {
    std::string suffix;
    for (size_t j = i; j < parts.size(); ++j) suffix += (j > i ? "." : "") + parts[j];
    std::vector<std::string> candidates;
    for (const auto& s : scopes) candidates.push_back(s + ":" + suffix);
    candidates.push_back(suffix);
    for (const auto& c : candidates)
      if (const auto it = docs.find(c); it != docs.end()) {
        if (matched) *matched = c;
        return it->second;
      }
  }
  return "";
}

namespace {
Json typed(const YAML::Node& n, const std::string& type) {
  if (n.IsSequence()) {
    Json a = Json::array();
    const std::string element = type.rfind("list of ", 0) == 0 ? type.substr(8) : "";
    for (const auto& e : n) a.push(typed(e, element == "integers" ? "integer" : element == "numbers" ? "number" : "string"));
    return a;
  }
  if (!n.IsScalar()) return Json();
  try {
    if (type == "integer") return Json(n.as<int64_t>());
    if (type == "number") return Json(n.as<double>());
    if (type == "boolean") return Json(n.as<bool>());
  } catch (const YAML::Exception&) {
  }
  return Json(n.as<std::string>());
}
}  // namespace

Json settings_json(const std::vector<ConfigKey>& keys) {
  Json j = Json::object();
  for (const auto& k : keys) {
    YAML::Node n;
    try {
      n = YAML::Load(k.value);
    } catch (const YAML::Exception&) {
      j.set(k.path, k.value);
      continue;
    }
    j.set(k.path, n.IsNull() ? Json(std::string()) : typed(n, k.type));
  }
  return j;
}

}  // namespace otql
