// lyapac verify / verify-merge / verify-replay: the verification layer's command line.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "reports/progress.h"
#include "reports/run_directory.h"
#include "reports/verify_report.h"
#include "scenarios/scenario.h"
#include "verify/falsify.h"
#include "verify/run.h"

namespace lyapac::cli {

namespace {

struct VerifyArgs {
  std::string scenario, out, shard = "0/1", sampler = "both", cost_to_go = "rollout";
  long long samples = 10000, seed = 1;
  int threads = 1, horizon = 100, jacobian_samples = 20000, discretization_states = 200;
  double error_radius = 1.5, weight_half_width = 1.0, gamma = 0.0, gamma_factor = 2.0;
  double phi = -1.0, eps = -1.0, trajectory_duration = 0.0, ground_truth_tol = 1e-10;
  int trajectory_stride = 50, falsify_starts = 3, falsify_local = 300, falsify_global = 1500;
  bool no_trajectory = false, no_falsify = false, no_discretization = false, quiet = false;
  std::vector<std::string> overrides;
};

std::string ReadFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::invalid_argument("cannot read '" + path + "'");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void ParseShard(const std::string& s, int* i, int* m) {
  const auto slash = s.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("");
    *i = std::stoi(s.substr(0, slash));
    *m = std::stoi(s.substr(slash + 1));
  } catch (const std::exception&) {
    throw std::invalid_argument("--shard: expected i/M, got '" + s + "'");
  }
  if (*m < 1 || *i < 0 || *i >= *m)
    throw std::invalid_argument("--shard: expected 0 <= i < M, got '" + s + "'");
}

void Finish(const std::string& out_dir, const scenarios::Scenario& sc,
            const verify::VerifyRunConfig& cfg, verify::VerifyOutcome* o,
            const reports::ShardInfo& shard, nlohmann::json timing) {
  verify::Postprocess(sc, cfg, o);
  timing["postprocess_s"] = o->post_seconds;
  reports::RunDirectory dir(out_dir);
  reports::WriteVerifyRun(&dir, sc, cfg, *o, shard, timing);
  dir.Commit();
  const auto& c = o->constants;
  std::printf("lyapac verify: %s, %lld samples, seed %llu, J(k) estimate '%s'\n", sc.name.c_str(),
              static_cast<long long>(o->records.size()), static_cast<unsigned long long>(cfg.seed),
              std::string(lyapunov::ToString(cfg.lyapunov.cost_to_go)).c_str());
  std::printf(
      "  lambda_J = %.9g m/rad, K_J = %.6g, Gamma_min = %.12g, Gamma = %.12g, r_e = %.6g m, r_ue = "
      "%.6g rad/s\n",
      c.lambda_J, c.K_J, c.gamma_min, c.gamma, c.r_e, c.r_ue);
  std::printf("  phi_cM = %.6g, eps_cM = %.6g (%s)\n", c.phi_cM, c.eps_cM,
              c.critic_bound_method.c_str());
  if (o->complete) {
    std::cout << reports::VerdictTable(*o);
  } else {
    std::printf("  partial run (shard %d/%d): merge with `lyapac verify-merge`\n", shard.index,
                shard.count);
  }
  std::cout << "  wrote " << out_dir << "/{verify.json,verify.md,samples.csv,...}\n";
}

}  // namespace

void RegisterVerifyCommands(CLI::App& app) {
  auto a = std::make_shared<VerifyArgs>();
  CLI::App* v =
      app.add_subcommand("verify", "Check the paper's Lyapunov claims on sampled states and runs");
  v->add_option("scenario", a->scenario, "Scenario YAML file")->required();
  v->add_option("--samples", a->samples, "Total samples (split evenly over the samplers)");
  v->add_option("--seed", a->seed, "Seed of every draw");
  v->add_option("--out", a->out, "Run directory to write")->required();
  v->add_option("--threads", a->threads, "Worker threads (results do not depend on it)");
  v->add_option("--shard", a->shard, "Evaluate shard i of M (i/M); merge with verify-merge");
  v->add_option("--sampler", a->sampler, "uniform|halton|both");
  v->add_option("--error-radius-m", a->error_radius, "Radius of the error ball [m] (default 1.5)");
  v->add_option("--weight-half-width", a->weight_half_width,
                "Weights uniform in [-w, w] (default 1)");
  v->add_option("--cost-to-go", a->cost_to_go,
                "J(k) estimate: rollout|critic|bellman|ground_truth (ground_truth: two Ipopt "
                "solves per state, for small sweeps)");
  v->add_option("--horizon-steps", a->horizon,
                "Horizon N [steps] of rollout and ground_truth (default 100)");
  v->add_option("--ground-truth-tol", a->ground_truth_tol,
                "Ipopt tol of the ground_truth solves (default 1e-10)");
  v->add_option("--trajectory-stride", a->trajectory_stride,
                "ground_truth: trajectory check at every stride-th step (default 50)");
  v->add_option("--falsify-starts", a->falsify_starts,
                "Falsification: worst samples used as local starts per objective (default 3)");
  v->add_option("--falsify-local-evals", a->falsify_local,
                "Falsification: evaluations per local search (default 300)");
  v->add_option("--falsify-global-evals", a->falsify_global,
                "Falsification: global-search evaluations per objective (default 1500)");
  v->add_option("--gamma", a->gamma, "Gamma of (16) (default: gamma-factor x Gamma_min)");
  v->add_option("--gamma-factor", a->gamma_factor,
                "Gamma = factor x Gamma_min when --gamma is not given");
  v->add_option("--phi-cM", a->phi, "Give phi_cM (with --eps-cM) instead of fitting it");
  v->add_option("--eps-cM", a->eps, "Give eps_cM (with --phi-cM)");
  v->add_option("--jacobian-samples", a->jacobian_samples,
                "Draws for lambda_J before NLopt refinement");
  v->add_option("--trajectory-duration-s", a->trajectory_duration,
                "Closed-loop run length (default: scenario)");
  v->add_option("--discretization-states", a->discretization_states, "States of the CVODE check");
  v->add_flag("--no-trajectory", a->no_trajectory, "Skip the trajectory check");
  v->add_flag("--no-falsify", a->no_falsify, "Skip falsification");
  v->add_flag("--no-discretization", a->no_discretization, "Skip the CVODE discretisation check");
  v->add_flag("--quiet", a->quiet, "No progress on stderr");
  v->add_option("--set", a->overrides, "key.path=value scenario override (repeatable)")
      ->allow_extra_args(false);
  v->callback([a] {
    verify::VerifyRunConfig cfg;
    cfg.scenario_path = a->scenario;
    cfg.overrides = a->overrides;
    if (a->seed < 0)
      throw std::invalid_argument("--seed: expected >= 0, got " + std::to_string(a->seed));
    cfg.seed = static_cast<std::uint64_t>(a->seed);
    cfg.samples = a->samples;
    if (a->sampler == "both") {
      cfg.samplers = {verify::SamplerKind::kUniform, verify::SamplerKind::kHalton};
    } else {
      cfg.samplers = {verify::SamplerKindFromString(a->sampler)};
    }
    cfg.sampling.error_radius_m = a->error_radius;
    cfg.sampling.weight_half_width = a->weight_half_width;
    cfg.sampling.seed = cfg.seed;
    cfg.lyapunov.cost_to_go = lyapunov::CostToGoFromString(a->cost_to_go);
    cfg.lyapunov.horizon_steps = a->horizon;
    cfg.lyapunov.ground_truth_tol = a->ground_truth_tol;
    cfg.trajectory_ground_truth_stride = a->trajectory_stride;
    cfg.falsify.starts = a->falsify_starts;
    cfg.falsify.local_max_evaluations = a->falsify_local;
    cfg.falsify.global_max_evaluations = a->falsify_global;
    cfg.constants.seed = cfg.seed;
    cfg.constants.gamma = a->gamma;
    cfg.constants.gamma_factor = a->gamma_factor;
    cfg.constants.jacobian_samples = a->jacobian_samples;
    if (a->phi >= 0.0 || a->eps >= 0.0) {
      if (a->phi < 0.0 || a->eps < 0.0)
        throw std::invalid_argument("--phi-cM/--eps-cM: expected both, got one");
      cfg.constants.critic_bound_method = verify::CriticBoundMethod::kGiven;
      cfg.constants.phi_cM = a->phi;
      cfg.constants.eps_cM = a->eps;
    }
    cfg.falsify.seed = cfg.seed;
    cfg.run_trajectory = !a->no_trajectory;
    cfg.run_falsification = !a->no_falsify;
    cfg.run_discretization = !a->no_discretization;
    cfg.trajectory_duration_s = a->trajectory_duration;
    cfg.discretization_states = a->discretization_states;
    cfg.Validate();
    int si = 0, sm = 1;
    ParseShard(a->shard, &si, &sm);
    const scenarios::Scenario sc = scenarios::LoadScenario(cfg.scenario_path, cfg.overrides);
    verify::VerifyOutcome o;
    o.constants = verify::ComputeDesignConstants(sc, cfg.constants);
    verify::SweepOptions so = cfg.MakeSweepOptions(a->threads, si, sm);
    // Progress on stderr (reports::Progress: a bar with rate and ETA on a terminal, periodic
    // lines otherwise).
    std::int64_t begin = 0, end = 0;
    verify::ShardRange(cfg.samples, si, sm, &begin, &end);
    reports::Progress progress(static_cast<double>(end - begin), !a->quiet);
    progress.Stage("verify sweep (samples)", static_cast<double>(end - begin));
    so.progress = [&progress](std::int64_t d, std::int64_t) {
      progress.Update(static_cast<double>(d));
    };
    o.records = verify::RunSweep(sc, o.constants, so, &o.sweep_seconds);
    progress.Finish();
    o.complete = sm == 1;
    nlohmann::json timing{
        {"threads", a->threads},
        {"shard", a->shard},
        {"sweep_s", o.sweep_seconds},
        {"samples", o.records.size()},
        {"samples_per_s", o.sweep_seconds > 0 ? o.records.size() / o.sweep_seconds : 0.0}};
    Finish(a->out, sc, cfg, &o, reports::ShardInfo{si, sm}, timing);
    std::printf("  sweep: %zu samples in %.2f s = %.0f samples/s with %d thread(s)\n",
                o.records.size(), o.sweep_seconds,
                o.sweep_seconds > 0 ? o.records.size() / o.sweep_seconds : 0.0, a->threads);
  });

  auto dirs = std::make_shared<std::vector<std::string>>();
  auto merge_out = std::make_shared<std::string>();
  CLI::App* m = app.add_subcommand(
      "verify-merge", "Merge verify shards into one report (identical to an unsharded run)");
  m->add_option("dirs", *dirs, "Shard run directories")->required();
  m->add_option("--out", *merge_out, "Merged run directory")->required();
  m->callback([dirs, merge_out] {
    std::vector<nlohmann::json> jsons;
    for (const auto& d : *dirs)
      jsons.push_back(nlohmann::json::parse(ReadFile(d + "/verify.json")));
    const nlohmann::json& cfg_json = jsons.front().at("config");
    const int count = jsons.front().at("shard").at("count");
    std::set<int> seen;
    for (size_t i = 0; i < jsons.size(); ++i) {
      if (jsons[i].at("config") != cfg_json) {
        throw std::invalid_argument(
            "verify-merge: expected identical configurations, got a different one in '" +
            (*dirs)[i] + "'");
      }
      if (jsons[i].at("constants") != jsons.front().at("constants")) {
        throw std::invalid_argument("verify-merge: design constants differ in '" + (*dirs)[i] +
                                    "'");
      }
      if (jsons[i].at("shard").at("count") != count)
        throw std::invalid_argument("verify-merge: shard counts differ");
      if (!seen.insert(jsons[i].at("shard").at("index").get<int>()).second) {
        throw std::invalid_argument("verify-merge: shard " +
                                    jsons[i].at("shard").at("index").dump() + " given twice");
      }
    }
    if (static_cast<int>(seen.size()) != count) {
      throw std::invalid_argument("verify-merge: expected " + std::to_string(count) +
                                  " shards, got " + std::to_string(seen.size()));
    }
    const verify::VerifyRunConfig cfg = verify::VerifyRunConfig::FromJson(cfg_json);
    const scenarios::Scenario sc = scenarios::LoadScenario(cfg.scenario_path, cfg.overrides);
    verify::VerifyOutcome o;
    o.constants = lyapunov::DesignConstantsFromJson(jsons.front().at("constants"));
    for (const auto& d : *dirs) {
      auto recs = verify::ParseSamplesCsv(ReadFile(d + "/samples.csv"));
      o.records.insert(o.records.end(), recs.begin(), recs.end());
    }
    std::sort(o.records.begin(), o.records.end(),
              [](const auto& x, const auto& y) { return x.global_index < y.global_index; });
    for (size_t i = 0; i < o.records.size(); ++i) {
      if (o.records[i].global_index != static_cast<std::int64_t>(i)) {
        throw std::invalid_argument("verify-merge: sample " + std::to_string(i) +
                                    " missing or duplicated");
      }
    }
    if (static_cast<std::int64_t>(o.records.size()) != cfg.samples) {
      throw std::invalid_argument("verify-merge: expected " + std::to_string(cfg.samples) +
                                  " samples, got " + std::to_string(o.records.size()));
    }
    o.complete = true;
    nlohmann::json timing{{"merged_from", *dirs}};
    Finish(*merge_out, sc, cfg, &o, reports::ShardInfo{0, 1}, timing);
  });

  auto file = std::make_shared<std::string>();
  CLI::App* r = app.add_subcommand("verify-replay",
                                   "Re-evaluate a saved verification state and print the numbers");
  r->add_option("file", *file, "State file (counterexamples/*.json of a verify run)")->required();
  r->callback([file] {
    const nlohmann::json j = nlohmann::json::parse(ReadFile(*file));
    const verify::Replay rep = verify::ReplayCounterexample(j);
    const lyapunov::DesignConstants c = lyapunov::DesignConstantsFromJson(j.at("constants"));
    std::printf("lyapac verify-replay: %s (scenario %s, J(k) estimate '%s')\n", file->c_str(),
                rep.scenario_path.c_str(), rep.cost_to_go.c_str());
    std::cout << verify::DescribeResult(rep.result, c);
    if (rep.recorded.contains("dL")) {
      const double rec = rep.recorded["dL"].get<double>();
      std::printf("  recorded dL_c      %.10g (%s)\n", rec,
                  rec == rep.result.dL ? "reproduced exactly" : "DIFFERS");
    }
  });
}

}  // namespace lyapac::cli
