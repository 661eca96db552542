#pragma once
/// The registry of `lyapac verify`'s stages, run after the sweep: a stage (trajectory check,
/// falsification, discretisation check, certified decrease) gives its CLI skip flag (`lyapac
/// verify --no-...`), its VerifyRunConfig JSON key (`run_...`), when and how it runs in
/// Postprocess, and its verify.json block. The claims judged on their evidence are registered in
/// verify/claims.h.
///
/// Adding a stage: its own file (options, summary, ToJson, the computation) and its test, a
/// member for its summary in VerifyOutcome, one CheckStages() row in verify/checks.cc and its
/// claims in verify/claims.cc; a Markdown section of its own, if it wants one, goes to
/// reports/verify_report.cc.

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

/// Every stage, in the order they run.
const std::vector<CheckStage>& CheckStages();
/// The stage named `name`, or nullptr.
const CheckStage* FindCheckStage(std::string_view name);

}  // namespace lyapac::verify
