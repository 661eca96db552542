#pragma once
/// What `lyapac verify` and `lyapac verify-merge` do once their arguments are parsed: the
/// design constants and this shard's sweep (progress on stderr), the merge of shard run
/// directories, and the end of a run (the later stages and verdicts, the run directory, the
/// console report).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "reports/verify_report.h"
#include "scenarios/scenario.h"
#include "verify/run.h"

namespace lyapac::reports {

/// What a verification run takes from its scenario besides the run: the scenario's controller
/// and certificate region (VerifyRunConfig::scenario_controller, certificate_region).
void SetScenarioSubject(const scenarios::Scenario& scenario, verify::VerifyRunConfig* config);

/// Design constants and the sweep of one shard, with a progress bar on stderr when
/// show_progress. The outcome is complete iff shard.count == 1. threads only changes the speed.
verify::VerifyOutcome RunVerifySweep(const scenarios::Scenario& scenario,
                                     const verify::VerifyRunConfig& config, int threads,
                                     const ShardInfo& shard, bool show_progress);

/// timing.json of a sweep (shard as given on the command line, "i/M").
nlohmann::json SweepTiming(const verify::VerifyOutcome& outcome, int threads,
                           const std::string& shard);
/// The console line on the sweep's throughput.
std::string SweepThroughputLine(const verify::VerifyOutcome& outcome, int threads);

/// A verify-merge input: the configuration, its scenario and the outcome (design constants and
/// every record in global-index order, complete) of the shard run directories `dirs`.
struct MergedShards {
  verify::VerifyRunConfig config;
  scenarios::Scenario scenario;
  verify::VerifyOutcome outcome;
};
/// Reads verify.json and samples.csv of every shard directory. Throws std::invalid_argument
/// when the shards differ in configuration, design constants or shard count, when a shard is
/// given twice or missing, or when a sample is missing or duplicated; what LoadScenario throws.
MergedShards MergeVerifyShards(const std::vector<std::string>& dirs);

/// Ends a run: verify::Postprocess, then every file of the run into out_dir (committed; timing
/// gets postprocess_s). Returns the console report: constants, then the verdict table (or, for
/// a partial run, how to merge it) and the files written.
std::string FinishVerifyRun(const std::string& out_dir, const scenarios::Scenario& scenario,
                            const verify::VerifyRunConfig& config, verify::VerifyOutcome* outcome,
                            const ShardInfo& shard, nlohmann::json timing);

}  // namespace lyapac::reports
