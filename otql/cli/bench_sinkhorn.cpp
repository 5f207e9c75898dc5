// `otql bench sinkhorn`: times the batched Sinkhorn over a grid of sizes, dimensions, relative ε
// and batch sizes, and POT's ot.sinkhorn on the very same problems in the same run. otql runs at
// each of `thread_counts` (default 1 and all usable cores); POT's loop runs single-threaded
// (its child gets OMP/OPENBLAS/MKL_NUM_THREADS=1), so each row has a speed-up at equal cores
// (otql on 1 thread vs POT on 1) next to otql's best.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "otql/cli/bench_configs.h"
#include "otql/cli/bench_report.h"
#include "otql/core/machine.h"
#include "otql/core/process_setup.h"
#include "otql/data/h5.h"
#include "otql/ot/coupling.h"
#include "otql/ot/sinkhorn.h"

namespace otql::cli {

namespace {

struct Row {
  int64_t n, d, batch;
  double eps;
  std::vector<std::pair<int, double>> times;  // (otql threads, median ms)
  double time_ms;    // the best of `times`
  int best_threads;  // where it was measured
  double time_1t;    // otql on one thread (-1 if thread_counts has no 1)
  int64_t iters;
  double err;
  bool converged;
  double pot_ms = -1, pot_err = -1;
  int64_t pot_iters = -1;
};

// Reads the CSV written by scripts/bench_pot.py.
void merge_pot(const std::string& csv, std::vector<Row>& rows) {
  std::ifstream in(csv);
  if (!in) throw std::runtime_error(csv + ": POT results missing");
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string f[4];
    for (auto& x : f) std::getline(ss, x, ',');
    const size_t k = std::stoul(f[0]);
    if (k >= rows.size()) continue;
    rows[k].pot_ms = std::stod(f[1]);
    rows[k].pot_iters = std::stoll(f[2]);
    rows[k].pot_err = std::stod(f[3]);
  }
}

int run(const RunArgs& args) {
  Bench<SinkhornBenchConfig> bench(args, "bench-sinkhorn", args.overrides);
  const auto& cfg = bench.cfg;
  const auto& device = bench.device;
  auto& run_dir = bench.report.dir();

  SinkhornOptions opt;
  opt.eps_mode = parse_eps_mode(cfg.eps_mode);
  opt.tol = cfg.tol;
  opt.max_iter = int(cfg.max_iter);
  opt.check_every = int(cfg.check_every);
  opt.check_phase = int(cfg.check_phase);  // and at the same iterations
  opt.stop_norm = StopNorm::L2;  // POT's stopping rule, so both solvers stop by the same test

  // The thread counts otql runs at, resolved (0 = all usable cores) and without repeats.
  std::vector<int> threads;
  for (int64_t t : cfg.thread_counts) {
    const int T = t > 0 ? int(t) : usable_cores();
    if (std::find(threads.begin(), threads.end(), T) == threads.end()) threads.push_back(T);
  }

  std::vector<Row> rows;
  const std::string problems = run_dir.file("problems.h5");
  H5Writer h5(problems);
  for (int64_t n : cfg.sizes)
    for (int64_t d : cfg.dims)
      for (double eps : cfg.eps)
        for (int64_t B : cfg.batches) {
          torch::manual_seed(uint64_t(cfg.runtime.seed) + uint64_t(rows.size()));
          auto x = torch::randn({B * n, d});
          auto y = torch::randn({B * n, d}) + 0.5;
          auto cost = torch::stack(
              [&] {
                std::vector<torch::Tensor> cs;
                for (int64_t b = 0; b < B; ++b)
                  cs.push_back(squared_distances(x.narrow(0, b * n, n), y.narrow(0, b * n, n)));
                return cs;
              }());
          auto la = uniform_log_weights(B, n, cost);
          auto lb = uniform_log_weights(B, n, cost);
          auto cd = cost.to(device), lad = la.to(device), lbd = lb.to(device);
          opt.eps = eps;
          SinkhornResult res;
          Row row{n, d, B, eps, {}, 1e300, 0, -1, 0, 0, true};
          for (int T : threads) {
            configure_threads(T, int(cfg.runtime.blas_threads));
            const auto times = time_ms(
                [&] {
                  res = sinkhorn(cd, lad, lbd, opt);
                  if (device.is_cuda()) torch::cuda::synchronize();
                },
                1, cfg.repeats, cfg.repeats, 0.0);
            const double med = quantile(times, 0.5);
            row.times.emplace_back(T, med);
            if (med < row.time_ms) row.time_ms = med, row.best_threads = T;
            if (T == 1) row.time_1t = med;
          }
          row.iters = res.iters.max().item<int64_t>();
          row.err = res.marginal_err.max().item<double>();
          row.converged = res.converged.all().item<bool>();
          const std::string key = "p" + std::to_string(rows.size());
          auto cc = cost.contiguous();
          h5.write(key + "/cost", std::vector<float>(cc.data_ptr<float>(), cc.data_ptr<float>() + cc.numel()),
                   {B, n, n});
          auto e = res.eps.to(torch::kCPU).contiguous();
          h5.write(key + "/eps_abs", std::vector<double>(e.data_ptr<double>(), e.data_ptr<double>() + B), {B});
          rows.push_back(row);
          spdlog::info("n={} d={} eps={} B={}: {:.3f} ms (best, {} threads), {} iters, err {:.2e}", n, d, eps, B,
                       row.time_ms, row.best_threads, row.iters, row.err);
        }
  h5.attr("tol", std::to_string(cfg.tol));
  h5.attr("max_iter", cfg.max_iter);
  h5.attr("repeats", cfg.repeats);
  h5.close();

  if (cfg.pot) {
    const std::string script = std::string(OTQL_SOURCE_DIR) + "/scripts/bench_pot.py";
    const std::string csv = run_dir.file("pot.csv");
    // POT's loop on one core: its numpy's OpenBLAS would otherwise split the larger
    // matrix-vector products over every core.
    const std::string cmd = "OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1 " + cfg.python + " " + script +
                            " " + problems + " " + csv;
    spdlog::info("timing POT on the same problems (one thread): {}", cmd);
    if (std::system(cmd.c_str()) != 0) throw std::runtime_error("POT benchmark failed: " + cmd);
    merge_pot(csv, rows);
  }

  auto& table = bench.report.table();
  table << "POT: one thread. Speed-up at equal cores: otql on 1 thread vs POT; best: otql's fastest thread count vs POT.\n"
        << "|    n |  d |   eps |  B |";
  for (int T : threads) table << fmt::format(" otql ms T={} |", T);
  table << " iters | marginal err | POT ms T=1 | POT iters | POT err | x equal cores | x best (T) |\n|-----:|---:|------:|---:|";
  for (size_t k = 0; k < threads.size(); ++k) table << "------------:|";
  table << "------:|-------------:|-----------:|----------:|--------:|--------------:|-----------:|\n";
  for (const auto& r : rows) {
    const double speedup = r.pot_ms > 0 ? r.pot_ms / r.time_ms : -1;
    const double speedup_1t = r.pot_ms > 0 && r.time_1t > 0 ? r.pot_ms / r.time_1t : -1;
    Json j = Json::object();
    j.set("n", r.n);
    j.set("d", r.d);
    j.set("eps", r.eps);
    j.set("batch", r.batch);
    j.set("time_ms", r.time_ms);
    j.set("best_threads", int64_t(r.best_threads));
    Json by_threads = Json::object();
    for (const auto& [T, ms] : r.times) by_threads.set(std::to_string(T), ms);
    j.set("time_ms_by_threads", by_threads);
    j.set("time_ms_1thread", r.time_1t > 0 ? Json(r.time_1t) : Json());
    j.set("iters", r.iters);
    j.set("marginal_err", r.err);
    j.set("converged", r.converged);
    j.set("pot_time_ms", r.pot_ms > 0 ? Json(r.pot_ms) : Json());
    j.set("pot_iters", r.pot_iters >= 0 ? Json(r.pot_iters) : Json());
    j.set("pot_marginal_err", r.pot_err >= 0 ? Json(r.pot_err) : Json());
    j.set("pot_threads", int64_t(1));
    j.set("speedup_vs_pot", speedup > 0 ? Json(speedup) : Json());
    j.set("speedup_vs_pot_equal_cores", speedup_1t > 0 ? Json(speedup_1t) : Json());
    bench.report.add(j);
    table << fmt::format("| {:4} | {:2} | {:5} | {:2} |", r.n, r.d, r.eps, r.batch);
    for (const auto& t : r.times) table << fmt::format(" {:11.3f} |", t.second);
    table << fmt::format(" {:5} | {:12.2e} | {:10.2f} | {:9} | {:7.1e} | {:12.1f}x | {:6.1f}x ({}) |\n", r.iters, r.err,
                         r.pot_ms, r.pot_iters, r.pot_err, speedup_1t, speedup, r.best_threads);
  }
  Json settings = Json::object();
  settings.set("tol", cfg.tol);
  settings.set("eps_mode", cfg.eps_mode);
  settings.set("repeats", cfg.repeats);
  settings.set("pot_threads", int64_t(1));
  settings.set("device", cfg.runtime.device);
  return bench.report.finish(settings);
}

}  // namespace

void register_bench(CLI::App& app, std::function<int()>& action) {
  auto* bench = app.add_subcommand("bench", "benchmarks (speed figures; not tests)");
  bench->require_subcommand(1);
  static RunArgs args;  // CLI11 binds options to storage that outlives parsing
  auto* sk = bench->add_subcommand("sinkhorn", "batched Sinkhorn vs POT on the same problems");
  add_run_options(sk, args, "bench-sinkhorn");
  sk->callback([&action] { action = [] { return run(args); }; });
  register_bench_rl(bench, action);
  register_bench_serve(bench, action);
}

}  // namespace otql::cli
