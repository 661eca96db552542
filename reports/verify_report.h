#pragma once
/// Files of a `lyapac verify` run directory: verify.json (configuration, design constants with
/// lambda_J at top level, verdicts, summaries), verify.md, samples.csv, trajectory.csv,
/// counterexamples/*.json, scenario.yaml; and the verdict table printed on stdout.

#include <nlohmann/json.hpp>
#include <string>

#include "reports/run_directory.h"
#include "scenarios/scenario.h"
#include "verify/run.h"

namespace lyapac::reports {

/// Shard information recorded in a partial run (count 1 = complete).
struct ShardInfo {
  int index = 0, count = 1;
};

/// verify.json content. Independent of thread count and of sharding for complete runs (timings
/// go to timing.json), so a merge reproduces an unsharded run byte for byte.
nlohmann::json VerifyJson(const scenarios::Scenario& scenario,
                          const verify::VerifyRunConfig& config,
                          const verify::VerifyOutcome& outcome, const ShardInfo& shard);
/// verify.md content.
std::string VerifyMarkdown(const scenarios::Scenario& scenario,
                           const verify::VerifyRunConfig& config,
                           const verify::VerifyOutcome& outcome, const ShardInfo& shard);
/// The verdict table (plain text, one row per claim).
std::string VerdictTable(const verify::VerifyOutcome& outcome);

/// Writes every file of the run into dir (not committed). samples.csv is streamed.
void WriteVerifyRun(RunDirectory* dir, const scenarios::Scenario& scenario,
                    const verify::VerifyRunConfig& config, const verify::VerifyOutcome& outcome,
                    const ShardInfo& shard, const nlohmann::json& timing);

}  // namespace lyapac::reports
