// HDF5 datasets: round trip, determinism of collection, relabelling, and every rejection case.
#include <catch2/catch.hpp>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "envs/pointmaze/collect.h"
#include "envs/registry.h"
#include "otql/data/dataset.h"
#include "otql/data/h5.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {
std::string tmp(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "otql_dataset_test";
  fs::create_directories(dir);
  return (dir / name).string();
}

TransitionData small_data() {
  return pointmaze::collect_navigate("pointmaze-medium-task1", {3, 50, 0.5, 11});
}

// Writes `d` but lets `edit` change what goes into the file.
void write_raw(const std::string& path, const TransitionData& d, const std::string& skip = "",
               const std::string& short_key = "") {
  H5Writer w(path);
  const auto rows = [&](const std::string& k) { return k == short_key ? d.n - 1 : d.n; };
  const auto put2 = [&](const std::string& k, const std::vector<float>& v, int64_t width) {
    if (k == skip) return;
    std::vector<float> c(v.begin(), v.begin() + rows(k) * width);
    w.write(k, c, {rows(k), width});
  };
  put2("observations", d.observations, d.obs_dim);
  put2("actions", d.actions, d.act_dim);
  put2("next_observations", d.next_observations, d.obs_dim);
  put2("qpos", d.qpos, d.nq);
  put2("qvel", d.qvel, d.nv);
  if (skip != "rewards") w.write("rewards", std::vector<float>(d.rewards.begin(), d.rewards.begin() + rows("rewards")), {rows("rewards")});
  if (skip != "terminals") w.write("terminals", d.terminals, {d.n});
  if (skip != "timeouts") w.write("timeouts", d.timeouts, {d.n});
  w.close();
}
}  // namespace

TEST_CASE("dataset round trip and deterministic collection", "[dataset]") {
  const auto d = small_data();
  REQUIRE(d.n == 150);
  const auto p = tmp("round.h5");
  write_dataset(p, d);
  const auto back = read_dataset(p, 2, 2);
  CHECK(back.n == d.n);
  CHECK(back.observations == d.observations);
  CHECK(back.actions == d.actions);
  CHECK(back.next_observations == d.next_observations);
  CHECK(back.timeouts == d.timeouts);
  CHECK(back.task == "pointmaze-medium-task1");
  CHECK(std::count(d.timeouts.begin(), d.timeouts.end(), 1) == 3);
  // next_observations[t] == observations[t+1] inside an episode.
  for (int64_t t = 0; t + 1 < d.n; ++t)
    if (!d.timeouts[size_t(t)]) REQUIRE(d.next_observations[size_t(2 * t)] == d.observations[size_t(2 * t + 2)]);
  const auto again = small_data();
  CHECK(again.actions == d.actions);
  const auto other = pointmaze::collect_navigate("pointmaze-medium-task1", {3, 50, 0.5, 12});
  CHECK(other.actions != d.actions);
  for (float a : d.actions) REQUIRE(std::fabs(a) <= 1.0f);
}

TEST_CASE("single-task relabelling uses the task's success test on stored states", "[dataset]") {
  auto d = small_data();
  auto env = make_task("pointmaze-medium-task1");
  // Put one state exactly on the goal cell's centre (6,6) → (20, 20).
  d.observations[10] = 20.f, d.observations[11] = 20.f;
  relabel_single_task(
      d, [&](const float* o) { return env->reward_from_obs(o); }, [&](const float* o) { return env->success_from_obs(o); });
  CHECK(d.rewards[5] == 0.f);
  CHECK(d.terminals[5] == 1);
  CHECK(d.rewards[0] == -1.f);
  CHECK(d.terminals[0] == 0);
}

TEST_CASE("corrupt datasets are rejected naming the file and the key", "[dataset]") {
  const auto d = small_data();
  const auto missing = tmp("missing.h5");
  write_raw(missing, d, "actions");
  CHECK_THROWS_WITH(read_dataset(missing), Catch::Contains(missing) && Catch::Contains("missing dataset 'actions'"));
  const auto shorter = tmp("short.h5");
  write_raw(shorter, d, "", "rewards");
  CHECK_THROWS_WITH(read_dataset(shorter), Catch::Contains("'rewards' has 149 rows"));
  const auto p = tmp("shape.h5");
  write_dataset(p, d);
  CHECK_THROWS_WITH(read_dataset(p, 3, 2), Catch::Contains("'observations' has width 2, the task's is 3"));
  CHECK_THROWS_WITH(read_dataset(p, 2, 4), Catch::Contains("'actions' has width 2"));
  auto bad = d;
  bad.actions[7] = NAN;
  const auto nan = tmp("nan.h5");
  write_dataset(nan, bad);
  CHECK_THROWS_WITH(read_dataset(nan), Catch::Contains("'actions' has a NaN/Inf value at flat index 7"));
  const auto empty = tmp("empty.h5");
  std::ofstream(empty).close();
  CHECK_THROWS_WITH(read_dataset(empty), Catch::Contains(empty + ": file is empty"));
  const auto text = tmp("text.h5");
  std::ofstream(text) << "observations,actions\n1,2\n";
  CHECK_THROWS_WITH(read_dataset(text), Catch::Contains(text + ": not an HDF5 file"));
  CHECK_THROWS_WITH(read_dataset(tmp("nope.h5")), Catch::Contains("file not found"));
  auto zero = d;
  zero.n = 0;
  for (auto* v : {&zero.observations, &zero.actions, &zero.next_observations, &zero.qpos, &zero.qvel, &zero.rewards})
    v->clear();
  zero.terminals.clear(), zero.timeouts.clear();
  const auto z = tmp("zero.h5");
  write_dataset(z, zero);
  CHECK_THROWS_WITH(read_dataset(z), Catch::Contains("'observations' is empty"));
}

namespace {
// A file whose 'observations' declares `rows` rows without storing them (chunked: sparse chunks;
// contiguous: never written), next to valid small datasets: a forged header.
void write_forged(const std::string& path, hsize_t rows, bool chunked) {
  const auto d = small_data();
  write_dataset(path, d);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  H5Ldelete(f, "observations", H5P_DEFAULT);
  hsize_t dims[2] = {rows, 2}, chunk[2] = {1024, 2};
  hid_t space = H5Screate_simple(2, dims, nullptr);
  hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
  if (chunked) H5Pset_chunk(dcpl, 2, chunk);
  hid_t ds = H5Dcreate2(f, "observations", H5T_NATIVE_FLOAT, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  H5Dclose(ds);
  H5Pclose(dcpl);
  H5Sclose(space);
  H5Fclose(f);
}
}  // namespace

TEST_CASE("hostile datasets are refused before allocating, naming the file and the key", "[dataset]") {
  const auto d = small_data();
  // 10^11 declared rows in a few KB: refused by the memory budget, at once.
  const auto huge = tmp("huge.h5");
  write_forged(huge, hsize_t(1e11), true);
  CHECK(fs::file_size(huge) < 200000);
  CHECK_THROWS_WITH(read_dataset(huge), Catch::Contains(huge) && Catch::Contains("'observations'") &&
                                            Catch::Contains("memory budget"));
  // 3·10^8 declared rows (2.4 GB, inside the budget) that the file does not hold.
  const auto forged = tmp("forged.h5");
  write_forged(forged, hsize_t(3e8), false);
  CHECK_THROWS_WITH(read_dataset(forged), Catch::Contains("'observations'") && Catch::Contains("file stores 0"));
  const auto sparse = tmp("sparse.h5");
  write_forged(sparse, hsize_t(3e8), true);
  CHECK_THROWS_WITH(read_dataset(sparse), Catch::Contains("'observations'"));
  // int8 observations are refused, not converted.
  {
    const auto p = tmp("int8.h5");
    H5Writer w(p);
    w.write("observations", std::vector<uint8_t>(size_t(d.n * 2), 1), {d.n, 2});
    w.write("actions", d.actions, {d.n, 2});
    w.write("next_observations", d.next_observations, {d.n, 2});
    w.write("rewards", d.rewards, {d.n});
    w.write("terminals", d.terminals, {d.n});
    w.write("timeouts", d.timeouts, {d.n});
    w.write("qpos", d.qpos, {d.n, 2});
    w.write("qvel", d.qvel, {d.n, 2});
    w.close();
    CHECK_THROWS_WITH(read_dataset(p), Catch::Contains("'observations' must be stored as floats"));
  }
  // Flags other than 0/1, actions outside [-1, 1], a broken episode.
  auto flags = d;
  flags.timeouts[17] = 255;
  write_dataset(tmp("flags.h5"), flags);
  CHECK_THROWS_WITH(read_dataset(tmp("flags.h5")), Catch::Contains("'timeouts' has value 255 at row 17"));
  auto big = d;
  for (auto& a : big.actions) a *= 1e6f;
  write_dataset(tmp("big.h5"), big);
  CHECK_THROWS_WITH(read_dataset(tmp("big.h5")), Catch::Contains("'actions'") && Catch::Contains("[-1, 1]"));
  auto broken = d;
  broken.next_observations[2 * 12] += 12.f;
  write_dataset(tmp("broken.h5"), broken);
  CHECK_THROWS_WITH(read_dataset(tmp("broken.h5")), Catch::Contains("row 12") && Catch::Contains("next_observations"));
  // A flipped byte in stored data fails its checksum instead of loading damaged values.
  const auto good = tmp("good.h5");
  write_dataset(good, d);
  haddr_t addr = 0;
  hsize_t size = 0;
  {
    hid_t f = H5Fopen(good.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t ds = H5Dopen2(f, "next_observations", H5P_DEFAULT);
    hid_t space = H5Dget_space(ds);
    hsize_t offset[2];
    unsigned mask = 0;
    REQUIRE(H5Dget_chunk_info(ds, space, 0, offset, &mask, &addr, &size) >= 0);
    H5Sclose(space);
    H5Dclose(ds);
    H5Fclose(f);
  }
  std::fstream io(good, std::ios::in | std::ios::out | std::ios::binary);
  io.seekg(std::streamoff(addr + size / 2));
  char c = 0;
  io.read(&c, 1);
  c ^= 0x10;
  io.seekp(std::streamoff(addr + size / 2));
  io.write(&c, 1);
  io.close();
  CHECK_THROWS_WITH(read_dataset(good), Catch::Contains("'next_observations'") && Catch::Contains("checksum"));
}
