#pragma once
/// One verification run end to end (no file writing: reports/verify_report.h does that):
/// design constants, the sampled sweep (or a shard of it), and — for a complete sweep — the
/// stages and the verdicts registered in verify/checks.h (trajectory check, falsification,
/// discretisation check).

#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "controller/spec.h"
#include "lyapunov/certificate.h"
#include "verify/certified_decrease.h"
#include "verify/constants.h"
#include "verify/discretization.h"
#include "verify/falsify.h"
#include "verify/sweep.h"
#include "verify/trajectory_check.h"
#include "verify/verdicts.h"

namespace lyapac::verify {

/// Everything that determines a run's results (thread count and shard do not).
struct VerifyRunConfig {
  std::string scenario_path;
  std::vector<std::string> overrides;
  std::uint64_t seed = 1;  ///< fixes every draw: sampling, λ_J sampling, NLopt's CRS2
  std::int64_t samples =
      10000;  ///< total over the samplers (split evenly; a multiple of their count)
  std::vector<SamplerKind> samplers{SamplerKind::kUniform, SamplerKind::kHalton};
  SamplingOptions sampling;
  LyapunovOptions lyapunov;
  ConstantsOptions constants;
  FalsifyOptions falsify;
  /// Names of the stages (verify/checks.h) not to run; every registered stage runs by default.
  std::set<std::string, std::less<>> skipped_stages;
  double trajectory_duration_s = 0.0;  ///< ≤ 0 → the scenario's duration
  /// cost_to_go ground_truth: the trajectory check evaluates every stride-th step.
  int trajectory_ground_truth_stride = 50;
  int discretization_states = 200;
  /// The scenario's `controller` and `certificate:` region: the certified-decrease stage runs
  /// when that controller has a Lyapunov filter. Not in ToJson: they follow from the scenario
  /// that scenario_path and overrides name (the caller sets them when it loads it).
  std::string scenario_controller = "ac";
  lyapunov::RegionSpec certificate_region;

  /// Sets seed and the seeds of the draws it fixes: the sampling, the design constants' λ_J
  /// sampling and the falsification's CRS2 (what `lyapac verify --seed` and lyapac.verify set).
  void SetSeed(std::uint64_t s) {
    seed = s;
    sampling.seed = s;
    constants.seed = s;
    falsify.seed = s;
  }
  /// Whether the stage of verify/checks.h named `stage` runs.
  bool RunsStage(std::string_view stage) const { return !skipped_stages.contains(stage); }
  /// Throws std::invalid_argument naming the field on an invalid configuration.
  void Validate() const;
  /// Sweep options for this config (seed applied), for threads/shard given.
  SweepOptions MakeSweepOptions(int threads, int shard_index, int shard_count) const;
  nlohmann::json ToJson() const;
  /// Throws std::invalid_argument on a malformed block.
  static VerifyRunConfig FromJson(const nlohmann::json& j);
};

/// Results of a run.
struct VerifyOutcome {
  lyapunov::DesignConstants constants;
  std::vector<SampleRecord> records;  ///< global-index order
  bool complete = false;              ///< records cover every sample (not a partial shard)
  std::vector<SweepSummary> summaries;
  double max_sample_J_norm = 0.0;
  std::optional<TrajectoryCheckSummary> trajectory;
  std::optional<FalsifySummary> falsification;
  std::vector<std::string> counterexample_files;  ///< per falsification->best entry
  std::vector<nlohmann::json> counterexample_json;
  std::optional<DiscretizationSummary> discretization;
  /// The certified controller's true-plant ΔV check (scenario controller ac-certified*).
  std::optional<CertifiedDecreaseSummary> certified_decrease;
  std::vector<Verdict> verdicts;
  double sweep_seconds = 0.0, post_seconds = 0.0;
};

/// Computes summaries and, when the records are complete, every later check and the verdicts.
void Postprocess(const controller::RunSpec& run, const VerifyRunConfig& config,
                 VerifyOutcome* outcome);

}  // namespace lyapac::verify
