#pragma once
/// The registry of verification checks: the one list where `lyapac verify`'s stages and the
/// paper's claims are registered. Everything that names a check comes from it:
/// - a stage (trajectory check, falsification, discretisation check) gives its CLI skip flag
///   (`lyapac verify --no-...`), its VerifyRunConfig JSON key (`run_...`), when and how it runs
///   in Postprocess, and its verify.json block;
/// - a claim gives its verdict (verify.json `verdicts`, the stdout verdict table, the verdict
///   rows of verify.md and of the report), in registration order.
///
/// Adding a claim judged on existing evidence: one judge function and one ClaimChecks() row in
/// verify/checks.cc, plus its expected verdict in tests/verify/verdicts_test.cc. Adding a stage:
/// its own file (options, summary, ToJson, the computation) and its test, a member for its
/// summary in VerifyOutcome, and one CheckStages() row (and its claims) in verify/checks.cc; a
/// Markdown section of its own, if it wants one, goes to reports/verify_report.cc.

#include <nlohmann/json.hpp>
#include <string_view>
#include <vector>

#include "controller/spec.h"
#include "verify/run.h"
#include "verify/verdicts.h"

namespace lyapac::verify {

/// A stage of a complete verification run, run after the sweep in registration order.
struct CheckStage {
  std::string_view name;        ///< stable id; also the key of its verify.json block
  std::string_view skip_flag;   ///< CLI flag of `lyapac verify` that skips it
  std::string_view skip_help;   ///< that flag's help text
  std::string_view config_key;  ///< VerifyRunConfig JSON key, true when the stage runs
  /// Runs the stage on a complete outcome (records, summaries, constants) and stores its results.
  void (*run)(const controller::RunSpec& run, const VerifyRunConfig& config,
              VerifyOutcome* outcome);
  /// Its verify.json block; null when the stage did not run (the block is then left out).
  nlohmann::json (*json)(const VerifyOutcome& outcome);
};

/// A claim of the paper, judged on a run's results.
struct ClaimCheck {
  std::string_view id;     ///< verify.json `verdicts[].id`; users depend on it: never rename
  std::string_view claim;  ///< the claim, starting with its equation or section of the paper
  /// Fills status, evidence and counterexample file of *verdict (id and claim are preset);
  /// returns false when the evidence the claim needs was not produced (its stage did not run),
  /// and the claim then has no verdict.
  bool (*judge)(const VerifyOutcome& outcome, Verdict* verdict);
};

/// Every stage, in the order they run.
const std::vector<CheckStage>& CheckStages();
/// Every claim, in verdict order.
const std::vector<ClaimCheck>& ClaimChecks();
/// The stage named `name`, or nullptr.
const CheckStage* FindCheckStage(std::string_view name);

/// The verdicts of a complete outcome: one per claim whose evidence exists, registry order.
std::vector<Verdict> ComputeVerdicts(const VerifyOutcome& outcome);

}  // namespace lyapac::verify
