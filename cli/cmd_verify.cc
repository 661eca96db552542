// lyapac verify / verify-merge / verify-replay: the verification layer's command line.
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/commands.h"
#include "cli/expectations.h"
#include "reports/run_directory.h"
#include "reports/verify_report.h"
#include "reports/verify_run.h"
#include "scenarios/scenario.h"
#include "verify/checks.h"
#include "verify/claims.h"
#include "verify/falsify.h"
#include "verify/run.h"

namespace lyapac::cli {

namespace {

struct VerifyArgs {
  std::string scenario, out, shard = "0/1", sampler = "both", cost_to_go = "rollout";
  long long samples = 10000, seed = 1;
  int threads = 1, horizon = 100, jacobian_samples = 20000, discretization_states = 200;
  double error_radius = 1.5, weight_half_width = 1.0, gamma = 0.0, gamma_factor = 2.0;
  double phi = -1.0, eps = -1.0, trajectory_duration = 0.0, ground_truth_tol = 1e-10,
         ground_truth_spot_checks = 0.01;
  int trajectory_stride = 50, falsify_starts = 3, falsify_local = 300, falsify_global = 1500;
  int ground_truth_starts = verify::LyapunovOptions{}.ground_truth_starts;
  bool quiet = false;
  std::map<std::string, bool> skip;  ///< by stage name (verify/checks.h): its --no-... flag
  std::vector<std::string> overrides;
  ExpectationArgs expectations;  ///< --expect, --junit
};

// Options of the sampled region, the J(k) estimate and the falsification search.
void AddSweepOptions(CLI::App* v, VerifyArgs* a) {
  v->add_option("--error-radius-m", a->error_radius, "Radius of the error ball [m] (default 1.5)");
  v->add_option("--weight-half-width", a->weight_half_width,
                "Weights uniform in [-w, w] (default 1)");
  v->add_option("--cost-to-go", a->cost_to_go,
                "J(k) estimate: rollout|critic|bellman|ground_truth (ground_truth: two "
                "optimal-control solves per state, by the Riccati backend)");
  v->add_option("--horizon-steps", a->horizon,
                "Horizon N [steps] of rollout and ground_truth (default 100)");
  v->add_option("--ground-truth-tol", a->ground_truth_tol,
                "Stationarity tol of the ground_truth solves (default 1e-10)");
  v->add_option("--ground-truth-spot-checks", a->ground_truth_spot_checks,
                "ground_truth: fraction of states re-solved by Ipopt, the difference recorded in "
                "verify.json (0..1, default 0.01)");
  v->add_option("--ground-truth-starts", a->ground_truth_starts,
                "ground_truth: starts per problem, 1 (zero; J(k+1) warm from J(k)), 2 (also the "
                "Bellman start u(k) then J(k+1)'s solution; default) or 3 (also the IK reference "
                "path)");
  v->add_option("--trajectory-stride", a->trajectory_stride,
                "ground_truth: trajectory check at every stride-th step (default 50)");
  v->add_option("--falsify-starts", a->falsify_starts,
                "Falsification: worst samples used as local starts per objective (default 3)");
  v->add_option("--falsify-local-evals", a->falsify_local,
                "Falsification: evaluations per local search (default 300)");
  v->add_option("--falsify-global-evals", a->falsify_global,
                "Falsification: global-search evaluations per objective (default 1500)");
}

// Options of the design constants and the later stages; one --no-... flag per stage.
void AddConstantsAndStageOptions(CLI::App* v, VerifyArgs* a) {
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
  for (const verify::CheckStage& stage : verify::CheckStages()) {
    v->add_flag(std::string(stage.skip_flag), a->skip[std::string(stage.name)],
                std::string(stage.skip_help));
  }
}

void AddVerifyOptions(CLI::App* v, VerifyArgs* a) {
  v->add_option("scenario", a->scenario, "Scenario YAML file")->required();
  v->add_option("--samples", a->samples, "Total samples (split evenly over the samplers)");
  v->add_option("--seed", a->seed, "Seed of every draw");
  v->add_option("--out", a->out, "Run directory to write")->required();
  v->add_option("--threads", a->threads, "Worker threads (results do not depend on it)");
  v->add_option("--shard", a->shard, "Evaluate shard i of M (i/M); merge with verify-merge");
  v->add_option("--sampler", a->sampler, "uniform|halton|both");
  AddSweepOptions(v, a);
  AddConstantsAndStageOptions(v, a);
  v->add_flag("--quiet", a->quiet, "No progress on stderr");
  v->add_option("--set", a->overrides, "key.path=value scenario override (repeatable)")
      ->allow_extra_args(false);
  AddWeightsOption(v, &a->overrides);
  AddExpectationOptions(v, &a->expectations);
}

// The sampled region, the J(k) estimate and the falsification search of the arguments.
void ApplySweepArgs(const VerifyArgs& a, verify::VerifyRunConfig* cfg) {
  cfg->samples = a.samples;
  if (a.sampler == "both") {
    cfg->samplers = {verify::SamplerKind::kUniform, verify::SamplerKind::kHalton};
  } else {
    cfg->samplers = {verify::SamplerKindFromString(a.sampler)};
  }
  cfg->sampling.error_radius_m = a.error_radius;
  cfg->sampling.weight_half_width = a.weight_half_width;
  cfg->lyapunov.cost_to_go = lyapunov::CostToGoFromString(a.cost_to_go);
  cfg->lyapunov.horizon_steps = a.horizon;
  cfg->lyapunov.ground_truth_tol = a.ground_truth_tol;
  cfg->lyapunov.ground_truth_spot_check_fraction = a.ground_truth_spot_checks;
  cfg->lyapunov.ground_truth_starts = a.ground_truth_starts;
  cfg->trajectory_ground_truth_stride = a.trajectory_stride;
  cfg->falsify.starts = a.falsify_starts;
  cfg->falsify.local_max_evaluations = a.falsify_local;
  cfg->falsify.global_max_evaluations = a.falsify_global;
}

// The design constants' options and the stages of the arguments.
void ApplyConstantsAndStageArgs(const VerifyArgs& a, verify::VerifyRunConfig* cfg) {
  cfg->constants.gamma = a.gamma;
  cfg->constants.gamma_factor = a.gamma_factor;
  cfg->constants.jacobian_samples = a.jacobian_samples;
  if (a.phi >= 0.0 || a.eps >= 0.0) {
    if (a.phi < 0.0 || a.eps < 0.0)
      throw std::invalid_argument("--phi-cM/--eps-cM: expected both, got one");
    cfg->constants.critic_bound_method = verify::CriticBoundMethod::kGiven;
    cfg->constants.phi_cM = a.phi;
    cfg->constants.eps_cM = a.eps;
  }
  for (const auto& [stage, skipped] : a.skip) {
    if (skipped) cfg->skipped_stages.insert(stage);
  }
  cfg->trajectory_duration_s = a.trajectory_duration;
  cfg->discretization_states = a.discretization_states;
}

// The validated run configuration of the arguments.
verify::VerifyRunConfig ConfigOfArgs(const VerifyArgs& a) {
  verify::VerifyRunConfig cfg;
  cfg.scenario_path = a.scenario;
  cfg.overrides = a.overrides;
  if (a.seed < 0)
    throw std::invalid_argument("--seed: expected >= 0, got " + std::to_string(a.seed));
  cfg.SetSeed(static_cast<std::uint64_t>(a.seed));
  ApplySweepArgs(a, &cfg);
  ApplyConstantsAndStageArgs(a, &cfg);
  cfg.Validate();
  return cfg;
}

void RunVerify(const VerifyArgs& a) {
  const StageTimer timer;  // the stage's wall time, JUnit's `time`
  verify::VerifyRunConfig cfg = ConfigOfArgs(a);
  int si = 0, sm = 1;
  ParseShard(a.shard, &si, &sm);
  // Expectations are checked before any work: a shard has no verdicts (verify-merge has).
  const std::vector<Expectation> expect =
      ParseExpectations(a.expectations.expect, verify::ClaimSource::kVerify);
  CheckJunitPath(a.expectations.junit);
  if (sm > 1 && a.expectations.any()) {
    throw UsageError("--expect/--junit: a shard (--shard " + a.shard +
                     ") has no verdicts; give them to verify-merge");
  }
  const scenarios::Scenario sc = scenarios::LoadScenario(cfg.scenario_path, cfg.overrides);
  reports::SetScenarioSubject(sc, &cfg);
  const reports::ShardInfo shard{si, sm};
  verify::VerifyOutcome o = reports::RunVerifySweep(sc, cfg, a.threads, shard, !a.quiet);
  const nlohmann::json timing = reports::SweepTiming(o, a.threads, a.shard);
  std::cout << reports::FinishVerifyRun(a.out, sc, cfg, &o, shard, timing);
  std::cout << reports::SweepThroughputLine(o, a.threads);
  if (sm == 1) {
    FinishExpectations(
        JudgeExpectations("lyapac verify", a.scenario, o.verdicts, expect, a.out, timer.seconds()),
        a.expectations.junit);
  }
}

void RegisterVerifyMerge(CLI::App& app) {
  auto dirs = std::make_shared<std::vector<std::string>>();
  auto merge_out = std::make_shared<std::string>();
  auto exp = std::make_shared<ExpectationArgs>();
  CLI::App* m = app.add_subcommand(
      "verify-merge", "Merge verify shards into one report (identical to an unsharded run)");
  m->add_option("dirs", *dirs, "Shard run directories")->required();
  m->add_option("--out", *merge_out, "Merged run directory")->required();
  AddExpectationOptions(m, exp.get());
  m->callback([dirs, merge_out, exp] {
    const StageTimer timer;
    const std::vector<Expectation> expect =
        ParseExpectations(exp->expect, verify::ClaimSource::kVerify);
    CheckJunitPath(exp->junit);
    reports::MergedShards merged = reports::MergeVerifyShards(*dirs);
    const nlohmann::json timing{{"merged_from", *dirs}};
    std::cout << reports::FinishVerifyRun(*merge_out, merged.scenario, merged.config,
                                          &merged.outcome, reports::ShardInfo{0, 1}, timing);
    FinishExpectations(
        JudgeExpectations("lyapac verify", merged.config.scenario_path, merged.outcome.verdicts,
                          expect, *merge_out, timer.seconds()),
        exp->junit);
  });
}

void RegisterVerifyReplay(CLI::App& app) {
  auto file = std::make_shared<std::string>();
  CLI::App* r = app.add_subcommand("verify-replay",
                                   "Re-evaluate a saved verification state and print the numbers");
  r->add_option("file", *file, "State file (counterexamples/*.json of a verify run)")->required();
  r->callback([file] {
    const nlohmann::json j = nlohmann::json::parse(reports::ReadInputFile(*file));
    const verify::CounterexampleSource source = verify::CounterexampleSourceOf(j);
    const verify::Replay rep = verify::ReplayCounterexample(
        j, scenarios::LoadScenario(source.scenario_path, source.overrides));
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

}  // namespace

void RegisterVerifyCommands(CLI::App& app) {
  auto a = std::make_shared<VerifyArgs>();
  CLI::App* v =
      app.add_subcommand("verify", "Check the paper's Lyapunov claims on sampled states and runs");
  AddVerifyOptions(v, a.get());
  v->callback([a] { RunVerify(*a); });
  RegisterVerifyMerge(app);
  RegisterVerifyReplay(app);
  app.add_subcommand("claims",
                     "List every claim lyapac judges (ids for --expect), as README's table")
      ->callback([] { std::cout << verify::ClaimTableMarkdown(); });
}

}  // namespace lyapac::cli
