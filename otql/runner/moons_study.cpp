#include "otql/runner/moons_study.h"

#include <spdlog/spdlog.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <map>
#include <sstream>

#include "envs/moons/moons.h"
#include "otql/core/files.h"
#include "otql/data/h5.h"
#include "otql/nn/losses.h"
#include "otql/core/machine.h"
#include "otql/core/run_dir.h"

namespace otql::moons {

std::vector<std::string> quick_overrides() {
  return {"train.steps=800", "eval.conditions=4", "eval.samples=1000", "eval.ref_samples=40000",
          "eval.projections=128"};
}

namespace {

const std::vector<std::string> kMethods{"icfm", "otcfm", "ewfm", "wcot"};

MoonsProblem make_problem(const MoonsStudyConfig& cfg, bool energy_inside) {
  if (cfg.moons.circles.size() % 3 != 0)
    throw ConfigError("moons.circles: expected x, y, r triples, got " + std::to_string(cfg.moons.circles.size()) +
                      " numbers");
  MoonsProblem p;
  p.source_radius = cfg.moons.source_radius;
  p.source_std = cfg.moons.source_std;
  p.moon_scale = cfg.moons.moon_scale;
  p.moon_noise = cfg.moons.moon_noise;
  for (size_t k = 0; k < cfg.moons.circles.size(); k += 3)
    p.circles.push_back({cfg.moons.circles[k], cfg.moons.circles[k + 1], cfg.moons.circles[k + 2]});
  p.energy_inside = energy_inside;
  return p;
}

// One training run of `method`; `run_id` tags its rows in metrics.csv.
// Data are sampled on the CPU (the same draws on every device) and moved to `dev`, where the
// network, the coupling and the loss run.
VectorField train_method(const std::string& method, const MoonsProblem& prob, const MoonsStudyConfig& cfg,
                         RunDir& run_dir, int run_id, const std::string& label, const torch::Device& dev) {
  VectorField field(2, 2, cfg.flow);
  field->to(dev);
  torch::optim::Adam opt(field->parameters(), torch::optim::AdamOptions(cfg.train.lr));
  CouplingConfig cc = cfg.coupling;
  cc.kind = method == "otcfm" ? "ot" : method == "wcot" ? "wcot" : "independent";
  const int64_t B = cfg.train.batch;
  Progress progress("train " + label, cfg.train.steps, 10.0);
  double loss_acc = 0, ess_acc = 0, distinct_acc = 0, iters_acc = 0, err_acc = 0;
  int64_t acc_n = 0;
  for (int64_t step = 1; step <= cfg.train.steps; ++step) {
    auto theta = torch::rand({B}) * (2 * M_PI);
    auto a_cpu = prob.sample_target(theta);
    auto adv = (-prob.energy(a_cpu)).to(dev);  // A = −E
    auto a = a_cpu.to(dev);
    auto c = MoonsProblem::condition(theta).to(dev);
    auto z = prob.sample_source(B).to(dev);
    auto t = torch::rand({B}).to(dev);
    torch::Tensor weights;
    CouplingBatch batch{z, a, c, method == "wcot" ? adv : torch::Tensor()};
    auto pairs = couple(cc, batch);
    auto zs = z.index_select(0, pairs.z_idx);
    auto as = a.index_select(0, pairs.a_idx);
    auto cs = c.index_select(0, pairs.a_idx);  // the flow is conditioned on the drawn target's c_j
    if (method == "ewfm") weights = ewfm_weights(adv, cc.lambda, cc.w_max);
    auto loss = cfm_loss(field, zs, as, cs, t, weights);
    check_finite(loss, label + " CFM loss at step " + std::to_string(step));
    opt.zero_grad();
    loss.backward();
    opt.step();
    loss_acc += loss.item<double>();
    ess_acc += method == "ewfm" ? 1.0 / (weights / B).pow(2).sum().item<double>() : pairs.ess;
    distinct_acc += pairs.distinct_frac;
    iters_acc += double(pairs.sinkhorn_iters);
    err_acc += pairs.sinkhorn_err;
    ++acc_n;
    if (step % cfg.train.log_every == 0 || step == cfg.train.steps) {
      run_dir.log_metrics(step, {{"run", run_id},
                                 {"loss", loss_acc / acc_n},
                                 {"ess", ess_acc / acc_n},
                                 {"distinct_frac", distinct_acc / acc_n},
                                 {"sinkhorn_iters", iters_acc / acc_n},
                                 {"sinkhorn_err", err_acc / acc_n}});
      progress.update(step, fmt::format("loss {:.4f}", loss_acc / acc_n));
      loss_acc = ess_acc = distinct_acc = iters_acc = err_acc = 0;
      acc_n = 0;
    }
  }
  return field;
}

struct Row {
  std::string energy, method;
  int64_t nfe = 0;
  double frac_low = 0, exact_frac = 0, base_frac = 0, frac_err = 0, sw_tilted = 0, sw_base = 0, gap = 0;
};

std::vector<float> to_vec(const torch::Tensor& t) {
  auto c = t.detach().to(torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

}  // namespace

void run_study(const MoonsStudyConfig& cfg, const torch::Device& dev, RunDir& run_dir, const std::string& json_path) {
  std::vector<std::pair<std::string, bool>> energies;
  if (cfg.moons.energy != "outside") energies.push_back({"inside", true});
  if (cfg.moons.energy != "inside") energies.push_back({"outside", false});
  const double lambda = cfg.coupling.lambda;
  const int64_t nfe_max = *std::max_element(cfg.eval.nfe.begin(), cfg.eval.nfe.end());

  // I-CFM and OT-CFM ignore the energy: train them once, evaluate them under both energies.
  std::map<std::string, VectorField> shared;
  int run_id = 0;
  for (const auto& m : {"icfm", "otcfm"}) {
    torch::manual_seed(uint64_t(cfg.runtime.seed) * 1000 + run_id);
    shared.emplace(m, train_method(m, make_problem(cfg, true), cfg, run_dir, run_id++, m, dev));
  }

  std::vector<Row> rows;
  H5Writer h5(run_dir.file("samples.h5"));
  for (const auto& [ename, inside] : energies) {
    const auto prob = make_problem(cfg, inside);
    std::map<std::string, VectorField> fields = shared;
    for (const auto& m : {"ewfm", "wcot"}) {
      torch::manual_seed(uint64_t(cfg.runtime.seed) * 1000 + run_id);
      fields.emplace(m, train_method(m, prob, cfg, run_dir, run_id++, std::string(m) + "/" + ename, dev));
    }
    torch::NoGradGuard no_grad;
    std::map<std::pair<std::string, int64_t>, Row> acc;
    const int64_t K = cfg.eval.conditions, N = cfg.eval.samples;
    for (int64_t k = 0; k < K; ++k) {
      // Held-out conditions: off the grid of any training draw (training θ is continuous).
      const double th = 2 * M_PI * (double(k) + 0.37) / double(K);
      torch::manual_seed(uint64_t(cfg.runtime.seed) * 7919 + uint64_t(k) + 17);
      auto theta_ref = torch::full({cfg.eval.ref_samples}, th);
      auto ref = prob.sample_target(theta_ref);
      auto e_ref = prob.energy(ref);
      const double q = (e_ref == 0).to(torch::kFloat).mean().item<double>();
      const double exact = q / (q + (1 - q) * std::exp(-lambda));  // tilted mass of E = 0
      // Importance-resampled reference of the tilted target π e^{−λE}.
      auto idx = torch::multinomial(torch::exp(-lambda * e_ref), N, /*replacement=*/true);
      auto ref_tilted = ref.index_select(0, idx);
      auto ref_base = ref.narrow(0, 0, N);
      auto z = prob.sample_source(N);
      auto zd = z.to(dev);
      auto c = MoonsProblem::condition(torch::full({N}, th)).to(dev);
      for (const auto& method : kMethods) {
        auto& field = fields.at(method);
        auto x_max = euler_sample(field, zd, c, nfe_max).to(torch::kCPU);
        for (int64_t nfe : cfg.eval.nfe) {
          auto x = nfe == nfe_max ? x_max : euler_sample(field, zd, c, nfe).to(torch::kCPU);
          check_finite(x, method + " samples");
          Row& r = acc[{method, nfe}];
          r.energy = ename, r.method = method, r.nfe = nfe;
          const double frac = (prob.energy(x) == 0).to(torch::kFloat).mean().item<double>();
          r.frac_low += frac / K;
          r.exact_frac += exact / K;
          r.base_frac += q / K;
          r.frac_err += std::fabs(frac - exact) / K;
          r.sw_tilted += sliced_wasserstein(x, ref_tilted, cfg.eval.projections) / K;
          r.sw_base += sliced_wasserstein(x, ref_base, cfg.eval.projections) / K;
          r.gap += (x - x_max).norm(2, 1).mean().item<double>() / K;
          if (k == 0) h5.write(ename + "/" + method + "/nfe" + std::to_string(nfe), to_vec(x), {N, 2});
        }
      }
      if (k == 0) {
        h5.write(ename + "/reference_tilted", to_vec(ref_tilted), {N, 2});
        h5.write(ename + "/reference_base", to_vec(ref_base), {N, 2});
        if (ename == energies.front().first) {
          h5.write("source", to_vec(z), {N, 2});
          h5.write("theta", std::vector<double>{th}, {1});
        }
      }
    }
    for (const auto& method : kMethods)
      for (int64_t nfe : cfg.eval.nfe) rows.push_back(acc.at({method, nfe}));
  }
  h5.write("circles", cfg.moons.circles, {int64_t(cfg.moons.circles.size() / 3), 3});
  h5.attr("lambda", std::to_string(lambda));
  h5.close();

  // Table, CSV, JSON.
  std::ostringstream table, csv;
  table << "| energy  | method | NFE | frac low-E | exact tilted | |err| | SW to tilted | SW to base | ‖x_NFE − x_" << nfe_max
        << "‖ |\n|---|---|---:|---:|---:|---:|---:|---:|---:|\n";
  csv << "energy,method,nfe,frac_low,exact_tilted_frac,base_frac,frac_abs_err,sw_tilted,sw_base,gap_to_nfe_max\n";
  Json jrows = Json::array();
  for (const auto& r : rows) {
    table << fmt::format("| {:7} | {:6} | {:3} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} | {:.3f} |\n", r.energy,
                         r.method, r.nfe, r.frac_low, r.exact_frac, r.frac_err, r.sw_tilted, r.sw_base, r.gap);
    csv << fmt::format("{},{},{},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f},{:.6f}\n", r.energy, r.method, r.nfe,
                       r.frac_low, r.exact_frac, r.base_frac, r.frac_err, r.sw_tilted, r.sw_base, r.gap);
    Json j = Json::object();
    j.set("energy", r.energy);
    j.set("method", r.method);
    j.set("nfe", r.nfe);
    j.set("frac_low", r.frac_low);
    j.set("exact_tilted_frac", r.exact_frac);
    j.set("base_frac", r.base_frac);
    j.set("frac_abs_err", r.frac_err);
    j.set("sw_tilted", r.sw_tilted);
    j.set("sw_base", r.sw_base);
    j.set("gap_to_nfe_max", r.gap);
    jrows.push(j);
  }
  std::cout << table.str();
  write_file_atomic(run_dir.file("results.csv"), csv.str());
  Json results = Json::object();
  results.set("machine", machine_info());
  results.set("rows", jrows);
  write_file_atomic(run_dir.file("results.json"), results.dump() + "\n");
  if (!json_path.empty()) write_report_json(json_path, jrows);

  if (cfg.plot) {
    const std::string cmd = cfg.python + " " + std::string(OTQL_SOURCE_DIR) + "/scripts/plot_moons.py " +
                            run_dir.file("samples.h5") + " " + run_dir.path();
    if (std::system(cmd.c_str()) != 0) spdlog::warn("plot failed (results are written): {}", cmd);
  }
  Json summary = Json::object();
  summary.set("wall_time_s", run_dir.elapsed_s());
  summary.set("sinkhorn_nonconverged", sinkhorn_nonconverged_count());
  summary.set("rows", jrows);
  run_dir.write_summary(summary);
  spdlog::info("study done in {:.1f} s", run_dir.elapsed_s());
}

}  // namespace otql::moons
