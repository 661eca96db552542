// lyapac gap SCENARIO --horizon-s H --out DIR [--controllers a,b,c] [--backend
// riccati|ipopt|ceres] [--starts N] [--seed S] [--shard i/M] [--deadline-s T
// [--deadline-radius-m R]]: optimality gap of each controller
// against the best known optimum of the multi-start (verify/multi_start.h,
// verify/optimality_gap.h, reports/gap_report.h), by default the Riccati backend with Ipopt
// re-solving the best from its solution (--no-ipopt-check drops that one). With --shard i/M only
// the starts i, i + M, i + 2M, … are solved and DIR/gap-shard.json written (no verdicts);
// `lyapac gap-merge DIR0 … DIR(M−1) --out DIR` concludes the gap from every shard exactly as the
// unsharded run does (reports/gap_merge.h). Exit status: 0 report (or shard) written and the
// ground truth converged; 1 report written but the ground truth did not converge (the report
// marks every gap invalid) or a run-time failure; 2 bad input.

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "cli/commands.h"
#include "cli/expectations.h"
#include "controller/registry.h"
#include "reports/gap_merge.h"
#include "reports/gap_report.h"
#include "scenarios/scenario.h"
#include "verify/optimality_gap.h"

namespace lyapac::cli {

namespace {
struct GapArgs {
  std::string scenario;
  std::string out;
  double horizon_s = 0.0;
  std::string controllers;
  std::vector<std::string> overrides;
  std::string initial_guess = "multi-start";
  int starts = verify::MultiStartOptions{}.perturbed_starts;  ///< --starts N (perturbed starts)
  std::uint64_t seed = 0;                                     ///< --seed S
  const CLI::Option* seed_option = nullptr;                   ///< counts whether it was given
  int threads = 0;
  std::string junit;  ///< --junit FILE
  bool no_speed_limits = false;
  bool no_position_limits = false;
  double tol = -1.0;
  int max_iter = -1;
  std::string hessian_approximation;
  std::string linear_solver;
  std::vector<std::string> ipopt_options;
  bool cross_check = false;
  double expect_gap_below = 0.0;                   ///< --expect-gap-below X
  const CLI::Option* expect_gap_option = nullptr;  ///< counts whether it was given
  std::string backend = "riccati";
  bool no_cross_check = false;
  int riccati_max_iter = -1;
  double riccati_tol = -1.0;
  std::string shard;                             ///< --shard i/M
  const CLI::Option* shard_option = nullptr;     ///< counts whether it was given
  double deadline_s = 0.0;                       ///< --deadline-s T
  const CLI::Option* deadline_option = nullptr;  ///< counts whether it was given
  double deadline_radius_m = verify::GapOptions{}.deadline_radius_m;
};

std::vector<std::string> SplitCommas(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// --expect-gap-below X and --junit FILE of gap and gap-merge.
struct GapExpectArgs {
  bool expect = false;  ///< --expect-gap-below was given
  double threshold = 0.0;
  std::string junit;
  bool given() const { return expect; }
};

// The threshold is valid and --junit comes with it; throws UsageError (exit 2) otherwise.
void CheckGapExpectArgs(const GapExpectArgs& e) {
  if (e.expect) CheckGapThreshold(e.threshold);
  if (!e.junit.empty() && !e.expect) {
    throw UsageError(
        "--junit: expected --expect-gap-below X beside it (the cases are gap_below:<controller> "
        "at X), got --junit alone");
  }
  CheckJunitPath(e.junit);
}

void AddGapOptions(CLI::App* gap, GapArgs* a) {
  gap->add_option("scenario", a->scenario, "Scenario YAML file")->required();
  gap->add_option("--horizon-s", a->horizon_s, "Horizon H [s]")->required();
  gap->add_option("--out", a->out, "Run directory to write")->required();
  gap->add_option("--controllers", a->controllers,
                  "Comma-separated controllers (default: the scenario's list), e.g. " +
                      controller::ControllerNameList(",", /*with_aliases=*/false));
  gap->add_option("--set", a->overrides, "key.path=value scenario override (repeatable)");
  AddWeightsOption(gap, &a->overrides);
  gap->add_option("--initial-guess", a->initial_guess,
                  "multi-start (default: the best known optimum from the fixed start set of "
                  "verify/multi_start.h), or one start: best (the cheapest listed controller's "
                  "run) or zero");
  gap->add_option("--starts", a->starts,
                  "Seeded smooth perturbations added to the multi-start's fixed starts "
                  "(default " +
                      std::to_string(verify::MultiStartOptions{}.perturbed_starts) + ")");
  a->seed_option =
      gap->add_option("--seed", a->seed, "Seed of the perturbed starts (default: the scenario's)");
  gap->add_option("--threads", a->threads,
                  "Threads for the multi-start (default: the hardware's; the result does not "
                  "depend on it)");
  gap->add_flag("--no-speed-limits", a->no_speed_limits,
                "Do not enforce joint speed limits in the ground truth");
  gap->add_flag("--no-position-limits", a->no_position_limits,
                "Do not enforce joint position limits in the ground truth");
  gap->add_option("--ipopt-tol", a->tol, "Ipopt tol (default 1e-10)");
  gap->add_option("--ipopt-max-iter", a->max_iter, "Ipopt max_iter (default 1000)");
  gap->add_option("--hessian-approximation", a->hessian_approximation,
                  "exact (default) or limited-memory");
  gap->add_option("--linear-solver", a->linear_solver, "Ipopt linear_solver (default mumps)");
  gap->add_option("--ipopt-option", a->ipopt_options,
                  "name=value passed to Ipopt (numbers as numeric options, else strings; "
                  "repeatable)");
  gap->add_flag("--nlopt-check,--cross-check", a->cross_check,
                "Also solve with NLopt L-BFGS (position limits dropped) from the optimum's start "
                "and report the difference (--cross-check: the older name)");
  a->expect_gap_option = gap->add_option(
      "--expect-gap-below", a->expect_gap_below,
      "Exit 1 unless every controller's relative gap is below X (cli/expectations.h)");
  gap->add_option("--backend", a->backend,
                  "Ground-truth solver: riccati (default), ipopt or ceres (ceres: with "
                  "--no-speed-limits or --no-position-limits)");
  gap->add_flag("--no-ipopt-check,--no-cross-check", a->no_cross_check,
                "Do not re-solve the optimum with Ipopt when the backend is not Ipopt "
                "(--no-cross-check: the older name)");
  gap->add_option("--junit", a->junit,
                  "Write JUnit XML, one case per gap_below:<controller> (needs "
                  "--expect-gap-below X)");
  gap->add_option("--riccati-max-iter", a->riccati_max_iter,
                  "Riccati backend iteration limit (default 300)");
  gap->add_option("--riccati-tol", a->riccati_tol,
                  "Riccati backend stationarity tolerance (default 1e-9)");
  a->deadline_option = gap->add_option(
      "--deadline-s", a->deadline_s,
      "Hold ||e(k)|| <= --deadline-radius-m from this time on in the ground truth (a hard "
      "constraint; needs --backend ipopt)");
  gap->add_option("--deadline-radius-m", a->deadline_radius_m,
                  "The deadline's error radius [m] (default 0.01)");
  a->shard_option = gap->add_option(
      "--shard", a->shard,
      "Solve only the multi-start's starts i, i+M, i+2M, ... (i/M) and write DIR/gap-shard.json; "
      "merge every shard with gap-merge");
}

// --ipopt-option name=value: an integer, numeric or string option by the value's spelling.
void ApplyIpoptOption(const std::string& kv, verify::GapOptions* o) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw std::invalid_argument("--ipopt-option: expected name=value, got '" + kv + "'");
  }
  const std::string k = kv.substr(0, eq), v = kv.substr(eq + 1);
  char* end = nullptr;
  const double num = std::strtod(v.c_str(), &end);
  if (end != v.c_str() && *end == '\0') {
    if (v.find_first_of(".eE") == std::string::npos) {
      // Checked before the conversion, which is undefined outside int's range (and for the
      // "nan" and "inf" that strtod also reads).
      if (!(num >= std::numeric_limits<int>::min() && num <= std::numeric_limits<int>::max())) {
        throw std::invalid_argument("--ipopt-option " + k + ": integer value '" + v +
                                    "' is not within an int's range");
      }
      o->ipopt.integer_options[k] = static_cast<int>(num);
    } else {
      o->ipopt.numeric_options[k] = num;
    }
  } else {
    o->ipopt.string_options[k] = v;
  }
}

// The validated gap options of the arguments.
verify::GapOptions GapOptionsOfArgs(const GapArgs& a) {
  verify::GapOptions o;
  o.horizon_s = a.horizon_s;
  o.controllers = SplitCommas(a.controllers);
  o.initial_guess = verify::GapInitialGuessFromString(a.initial_guess);
  o.multi_start.perturbed_starts = a.starts;
  if (a.seed_option && a.seed_option->count() > 0) o.seed = a.seed;
  o.multi_start.threads = a.threads;
  if (a.no_speed_limits) o.enforce_speed_limits = false;
  o.enforce_position_limits = !a.no_position_limits;
  o.cross_check_nlopt = a.cross_check;
  o.backend = solvers::BackendFromString(a.backend);
  o.cross_check_ipopt = !a.no_cross_check;
  if (a.riccati_max_iter >= 0) o.riccati.max_iterations = a.riccati_max_iter;
  if (a.riccati_tol > 0.0) o.riccati.tol = a.riccati_tol;
  if (a.tol > 0.0) o.ipopt.tol = a.tol;
  if (a.max_iter >= 0) o.ipopt.max_iter = a.max_iter;
  if (!a.hessian_approximation.empty()) o.ipopt.hessian_approximation = a.hessian_approximation;
  if (!a.linear_solver.empty()) o.ipopt.linear_solver = a.linear_solver;
  for (const std::string& kv : a.ipopt_options) ApplyIpoptOption(kv, &o);
  if (a.deadline_option && a.deadline_option->count() > 0) o.deadline_s = a.deadline_s;
  o.deadline_radius_m = a.deadline_radius_m;
  std::string why;
  if (!o.IsValid(&why) || !o.multi_start.IsValid(&why)) throw std::invalid_argument(why);
  return o;
}

// The end of a gap or a merge: the report, the console lines, then the exit status (1 when the
// ground truth did not converge; the expectations' verdicts when --expect-gap-below is given).
void FinishGap(const verify::GapResult& r, const scenarios::Scenario& s, const std::string& out,
               const GapExpectArgs& e, double wall_time_s, const nlohmann::json* shards) {
  const std::vector<std::string> plots = reports::WriteGapReport(r, s, out, shards);
  std::cout << reports::GapConsoleReport(r, out, plots);
  if (shards) {
    std::cout << "  merged from " << shards->at("count").get<int>()
              << " shards (gap.json \"shards\")\n";
  }
  if (!r.optimum_converged()) {
    throw std::runtime_error("the ground truth did not converge (status " +
                             std::string(solvers::ToString(r.optimum.status)) +
                             "); the report marks every gap invalid");
  }
  if (e.given()) FinishExpectations(GapExpectationReport(r, e.threshold, wall_time_s), e.junit);
}

// --shard i/M: this shard's solves into DIR/gap-shard.json.
void RunGapShard(const GapArgs& a, const scenarios::Scenario& s, const verify::GapOptions& o,
                 verify::StartShard shard) {
  const StageTimer timer;
  const verify::GapOptions resolved = reports::ScenarioGapOptions(s, o);
  const verify::GapShard g = verify::ComputeGapShard(s, resolved, shard);
  const nlohmann::json fingerprint =
      reports::GapFingerprint(s, {a.scenario, a.overrides}, resolved, g);
  const double wall_time_s = timer.seconds();
  reports::WriteGapShard(a.out, reports::GapShardJson(fingerprint, g, wall_time_s));
  std::printf(
      "gap shard %d/%d, %s, horizon %g s: %zu of %zu starts solved in %.2f s (%d thread(s))\n",
      shard.index, shard.count, s.name.c_str(), resolved.horizon_s, g.solves.solved.size(),
      g.start_names.size(), wall_time_s, g.solves.threads);
  for (const verify::SolvedStart& st : g.solves.solved) {
    std::printf("  start %d %s: %s, cost %.17g, %d iterations\n", st.index, st.outcome.name.c_str(),
                std::string(solvers::ToString(st.outcome.status)).c_str(), st.outcome.cost,
                st.outcome.iterations);
  }
  std::printf("  wrote %s/%s; merge every shard with `lyapac gap-merge DIR... --out DIR`\n",
              a.out.c_str(), reports::kGapShardFile);
}

void RunGap(const GapArgs& a) {
  // Everything is validated before anything is simulated, solved or written.
  const scenarios::Scenario s = scenarios::LoadScenario(a.scenario, a.overrides);
  const verify::GapOptions o = GapOptionsOfArgs(a);
  const GapExpectArgs e{a.expect_gap_option && a.expect_gap_option->count() > 0, a.expect_gap_below,
                        a.junit};
  const bool sharded = a.shard_option && a.shard_option->count() > 0;
  verify::StartShard shard;
  if (sharded) {
    ParseShard(a.shard, &shard.index, &shard.count);
    if (e.given() || !e.junit.empty()) {
      throw UsageError("--expect-gap-below/--junit: a shard (--shard " + a.shard +
                       ") has no verdicts; give them to gap-merge");
    }
    if (o.initial_guess != verify::GapInitialGuess::kMultiStart) {
      throw UsageError(
          "--shard: expected the multi-start (one start cannot be sharded), got "
          "--initial-guess " +
          a.initial_guess);
    }
  }
  CheckGapExpectArgs(e);
  if (sharded) {
    RunGapShard(a, s, o, shard);
    return;
  }
  const StageTimer timer;
  const verify::GapResult r = reports::ComputeScenarioGap(s, o);
  FinishGap(r, s, a.out, e, timer.seconds(), nullptr);
}

void RegisterGapMerge(CLI::App& app) {
  struct MergeArgs {
    std::vector<std::string> dirs;
    std::string out;
    double expect_gap_below = 0.0;
    const CLI::Option* expect_gap_option = nullptr;
    std::string junit;
  };
  auto a = std::make_shared<MergeArgs>();
  CLI::App* m = app.add_subcommand(
      "gap-merge",
      "Merge gap --shard directories into the gap report (identical to an unsharded run)");
  m->add_option("dirs", a->dirs, "Shard directories (each holding gap-shard.json)")->required();
  m->add_option("--out", a->out, "Run directory to write")->required();
  a->expect_gap_option = m->add_option(
      "--expect-gap-below", a->expect_gap_below,
      "Exit 1 unless every controller's relative gap is below X (cli/expectations.h)");
  m->add_option("--junit", a->junit,
                "Write JUnit XML, one case per gap_below:<controller> (needs "
                "--expect-gap-below X)");
  m->callback([a] {
    const StageTimer timer;
    const GapExpectArgs e{a->expect_gap_option->count() > 0, a->expect_gap_below, a->junit};
    CheckGapExpectArgs(e);
    reports::MergedGapShards merged = reports::ReadGapShards(a->dirs);
    const scenarios::Scenario s = merged.scenario;
    const nlohmann::json shards = merged.bookkeeping;
    const verify::GapResult r = reports::ConcludeMergedGap(std::move(merged));
    FinishGap(r, s, a->out, e, timer.seconds(), &shards);
  });
}
}  // namespace

void RegisterGapCommands(CLI::App& app) {
  auto a = std::make_shared<GapArgs>();
  CLI::App* gap = app.add_subcommand(
      "gap", "Optimality gap of controllers against the finite-horizon optimum (Riccati or Ipopt)");
  AddGapOptions(gap, a.get());
  gap->callback([a] { RunGap(*a); });
  RegisterGapMerge(app);
}

}  // namespace lyapac::cli
