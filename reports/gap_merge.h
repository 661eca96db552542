#pragma once
/// The files of a sharded multi-start ground truth: `lyapac gap --shard i/M` writes
/// DIR/gap-shard.json (the shard's solves, losslessly, and the fingerprint of everything that
/// determines the result); `lyapac gap-merge` reads every shard, checks that they agree and
/// cover the start set once, and concludes the gap exactly as the unsharded run does
/// (verify::ConcludeOptimalityGap), so its gap.json equals the unsharded one but for the timings
/// and the shard bookkeeping (README "Optimality gap", "Sharded").

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "verify/optimality_gap.h"

namespace lyapac::reports {

/// The file a shard writes into its directory.
inline constexpr const char* kGapShardFile = "gap-shard.json";

/// Where a gap's scenario came from: the path as given and the --set overrides, so that the
/// merge loads the same scenario.
struct GapScenarioSource {
  std::string path;
  std::vector<std::string> overrides;
};

/// FNV-1a (64 bit) of the resolved scenario (scenarios::ToYaml) as 16 hex digits.
std::string ScenarioHash(const scenarios::Scenario& scenario);

/// What determines a shard's result and must agree across the shards of one merge: the
/// scenario (name, path, overrides, ScenarioHash), the options (verify::ToJson(GapOptions)),
/// the resolved seed, the start set (count and names) and the git revision of the binary.
nlohmann::json GapFingerprint(const scenarios::Scenario& scenario, const GapScenarioSource& source,
                              const verify::GapOptions& options, const verify::GapShard& shard);

/// gap-shard.json: format, fingerprint, shard {index, count}, threads, solve wall time and the
/// shard's solved starts (verify::ToJson(SolvedStart), lossless).
nlohmann::json GapShardJson(const nlohmann::json& fingerprint, const verify::GapShard& shard,
                            double wall_time_s);

/// Writes out_dir/gap-shard.json atomically (RunDirectory).
void WriteGapShard(const std::filesystem::path& out_dir, const nlohmann::json& shard_json);

/// The checked input of a merge.
struct MergedGapShards {
  scenarios::Scenario scenario;
  verify::GapOptions options;
  /// Every start once, ascending index.
  std::vector<verify::SolvedStart> solved;
  /// The largest thread count a shard used (gap.json ground_truth.threads).
  int threads = 1;
  /// gap.json "shards": count, merged_from (the directories in shard order), threads and
  /// wall_time_s per shard.
  nlohmann::json bookkeeping;
};

/// Reads DIR/gap-shard.json of every directory and checks, before any solve: the same
/// fingerprint (naming the first field that differs and both directories), the same shard
/// count, each shard 0..M−1 given once (a duplicated or missing one is named), each shard
/// holding exactly its starts (StartShard) under the start set's names, the scenario at the
/// recorded path unchanged (ScenarioHash) and this binary's git revision the shards'. Throws
/// std::invalid_argument "gap-merge: …" naming the cause; what LoadScenario throws.
MergedGapShards ReadGapShards(const std::vector<std::string>& dirs);

/// The merged gap: verify::ConcludeOptimalityGap over the shards' solves, named after the
/// scenario (as ComputeScenarioGap names it).
verify::GapResult ConcludeMergedGap(MergedGapShards merged);

}  // namespace lyapac::reports
