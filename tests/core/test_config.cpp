// Typed YAML configs: defaults, base includes, overrides and the error messages.
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>

#include "otql/core/config.h"
#include "otql/core/json.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {
struct Inner {
  int64_t steps = 10;
  double lr = 1e-3;
  std::vector<int64_t> hidden{4, 4};
  template <class V>
  void visit(V& v) {
    v("steps", steps, at_least(1));
    v("lr", lr, positive());
    v("hidden", hidden, at_least(1));
  }
};
struct Outer {
  std::string kind = "a";
  bool flag = false;
  Inner train;
  template <class V>
  void visit(V& v) {
    v("kind", kind, one_of({"a", "b"}));
    v("flag", flag);
    v.section("train", train);
  }
};

std::string write(const std::string& name, const std::string& text) {
  const auto dir = fs::temp_directory_path() / "otql_config_test";
  fs::create_directories(dir);
  const auto p = (dir / name).string();
  std::ofstream(p) << text;
  return p;
}

std::string error_of(const std::string& file, const std::vector<std::string>& overrides = {}) {
  try {
    load_config<Outer>(file, overrides);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("defaults, file values and overrides", "[config]") {
  const auto f = write("ok.yaml", "kind: b\ntrain:\n  steps: 50\n  hidden: [8, 16]\n");
  auto c = load_config<Outer>(f, {"train.lr=0.01", "flag=true"});
  CHECK(c.kind == "b");
  CHECK(c.train.steps == 50);
  CHECK(c.train.hidden == std::vector<int64_t>{8, 16});
  CHECK(c.train.lr == Approx(0.01));
  CHECK(c.flag);
  auto d = load_config<Outer>("", {});
  CHECK(d.train.steps == 10);
}

TEST_CASE("base files are merged under the including file", "[config]") {
  write("base.yaml", "kind: b\ntrain:\n  steps: 7\n  lr: 0.5\n");
  const auto f = write("child.yaml", "base: base.yaml\ntrain:\n  steps: 9\n");
  auto c = load_config<Outer>(f, {});
  CHECK(c.kind == "b");
  CHECK(c.train.steps == 9);
  CHECK(c.train.lr == Approx(0.5));
  const auto loop = write("loop.yaml", "base: loop.yaml\n");
  CHECK_THAT(error_of(loop), Catch::Contains("cycle"));
}

TEST_CASE("unknown keys name the file, line and key path", "[config]") {
  const auto f = write("unknown.yaml", "kind: a\ntrain:\n  steps: 5\n  stpes: 6\n");
  const auto e = error_of(f);
  CHECK_THAT(e, Catch::Contains(f + ":4: train.stpes: unknown key"));
  CHECK_THAT(e, Catch::Contains("steps"));  // the known keys are listed
}

TEST_CASE("wrong types and out-of-range values are rejected", "[config]") {
  const auto f = write("type.yaml", "train:\n  steps: abc\n");
  CHECK_THAT(error_of(f), Catch::Contains(f + ":2: train.steps: expected an integer, got 'abc'"));
  const auto g = write("range.yaml", "train:\n  lr: -1\n");
  CHECK_THAT(error_of(g), Catch::Contains(g + ":2: train.lr: value -1 must be > 0"));
  const auto h = write("choice.yaml", "kind: zzz\n");
  CHECK_THAT(error_of(h), Catch::Contains(h + ":1: kind: 'zzz' is not one of: a, b"));
  const auto s = write("section.yaml", "train: 3\n");
  CHECK_THAT(error_of(s), Catch::Contains("train: expected a mapping"));
  const auto y = write("syntax.yaml", "train:\n  steps: [1, 2\n");
  CHECK_THAT(error_of(y), Catch::Contains("YAML syntax error"));
}

TEST_CASE("overrides are validated like files", "[config]") {
  CHECK_THAT(error_of("", {"train.steps=0"}), Catch::Contains("train.steps: value 0 must be >= 1"));
  CHECK_THAT(error_of("", {"train.nope=1"}), Catch::Contains("command line"));
  CHECK_THAT(error_of("", {"train.nope=1"}), Catch::Contains("train.nope: unknown key"));
  CHECK_THAT(error_of("", {"novalue"}), Catch::Contains("expected key=value"));
}

TEST_CASE("the resolved config dumps and reloads to the same values", "[config]") {
  Outer c;
  c.kind = "b";
  c.train.lr = 0.125;
  const auto f = write("dump.yaml", dump_config(c));
  auto back = load_config<Outer>(f, {});
  CHECK(back.kind == "b");
  CHECK(back.train.lr == Approx(0.125));
  CHECK(back.train.hidden == c.train.hidden);
}

TEST_CASE("JSON writer escapes and writes non-finite numbers as null", "[json]") {
  Json j = Json::object();
  j.set("s", "a\"b\n");
  j.set("x", std::nan(""));
  j.set("n", int64_t(3));
  Json arr = Json::array();
  arr.push(1.5);
  j.set("a", arr);
  CHECK(j.dump(0) == "{\"s\":\"a\\\"b\\n\",\"x\":null,\"n\":3,\"a\":[1.5]}");
}

TEST_CASE("hostile YAML: alias bombs, deep nesting, duplicate keys, second documents, section resets", "[config]") {
  // 9 levels of 9 aliases: 9^9 nodes when walked. Refused at the node limit, fast, naming it.
  std::string bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 9; ++i) {
    bomb += "a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 9; ++k) bomb += std::string(k ? ", " : "") + "*a" + std::to_string(i - 1);
    bomb += "]\n";
  }
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THAT(error_of(write("bomb.yaml", bomb)), Catch::Contains("alias bomb"));
  CHECK(std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5));
  std::string deep = "train:\n  hidden: ";
  for (int i = 0; i < 200; ++i) deep += "[";
  for (int i = 0; i < 200; ++i) deep += "]";
  CHECK_THAT(error_of(write("deep.yaml", deep + "\n")), Catch::Contains("nested deeper than 64"));
  CHECK_THAT(error_of(write("dup.yaml", "kind: a\ntrain:\n  steps: 5\nkind: b\n")),
             Catch::Contains("dup.yaml:4: duplicate key 'kind'"));
  CHECK_THAT(error_of(write("two.yaml", "kind: a\n---\nkind: b\n")), Catch::Contains("a second YAML document"));
  const auto ok = write("ok2.yaml", "train:\n  steps: 5\n");
  CHECK_THAT(error_of(ok, {"train="}), Catch::Contains("'train' is a section") && Catch::Contains("train.steps=..."));
  CHECK_THAT(error_of(ok, {"train=3"}), Catch::Contains("'train' is a section"));
  CHECK(error_of(ok, {"train.steps=7"}).empty());
}

namespace {
struct Paths {
  std::string data, unset;
  std::vector<std::string> more;
  template <class V>
  void visit(V& v) {
    v("data", data, file_path());
    v("unset", unset, file_path());
    v("more", more, file_path());
  }
};
}  // namespace

TEST_CASE("path keys resolve against their config file's folder, the command line's against the current one",
          "[config]") {
  const auto root = fs::temp_directory_path() / "otql_config_paths";
  fs::remove_all(root);
  fs::create_directories(root / "configs" / "sub");
  fs::create_directories(root / "elsewhere");
  std::ofstream(root / "configs" / "base.yaml") << "more: [a.h5, /abs/b.h5]\n";
  std::ofstream(root / "configs" / "sub" / "run.yaml") << "base: ../base.yaml\ndata: ../../datasets/x.h5\n";
  const auto file = (root / "configs" / "sub" / "run.yaml").string();
  const auto cwd = fs::current_path();
  fs::current_path(root / "elsewhere");  // where the command runs does not matter for file values
  const auto c = load_config<Paths>(file, {});
  CHECK(c.data == (root / "datasets" / "x.h5").string());  // normalized, absolute
  REQUIRE(c.more.size() == 2);
  CHECK(c.more[0] == (root / "configs" / "a.h5").string());  // the base file's own folder
  CHECK(c.more[1] == "/abs/b.h5");                           // absolute stays as written
  CHECK(c.unset.empty());                                    // empty stays unset
  // A key=value argument is the caller's: relative to the current directory.
  const auto o = load_config<Paths>(file, {"data=here/y.h5"});
  CHECK(o.data == (root / "elsewhere" / "here" / "y.h5").string());
  // The dumped config holds the absolute paths, so it loads the same from anywhere.
  const auto dumped = (root / "dumped.yaml").string();
  std::ofstream(dumped) << dump_config(c);
  fs::current_path(root / "configs");
  CHECK(load_config<Paths>(dumped, {}).data == c.data);
  // A run's config.yaml from before paths were stored absolute: relative to the current
  // directory, as it was written.
  std::ofstream(root / "elsewhere" / "old.yaml") << "data: datasets/z.h5\n";
  CHECK(load_run_config<Paths>((root / "elsewhere" / "old.yaml").string(), {}).data ==
        (root / "configs" / "datasets" / "z.h5").string());
  fs::current_path(cwd);
}

TEST_CASE("closest_match suggests a typo's intended word, and nothing for a different word", "[config]") {
  const std::vector<std::string> keys{"runner.steps", "runner.batch", "runner.eval_every"};
  CHECK(closest_match("runner.stesp", keys) == "runner.steps");  // a transposition is one edit
  CHECK(closest_match("runner.step", keys) == "runner.steps");
  CHECK(closest_match("runner.bach", keys) == "runner.batch");
  CHECK(closest_match("trian", {"train", "eval", "toy"}) == "train");
  CHECK(closest_match("gamma", keys).empty());
  CHECK(closest_match("x", {"y"}) == "y");       // one edit on a short word
  CHECK(closest_match("ab", {"xyz"}).empty());
  CHECK(closest_match("anything", {}).empty());
}
