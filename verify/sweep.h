#pragma once
/// Sampled checks of (eq. 21) and (eq. 22): many verification states, evaluated in parallel,
/// deterministic for a seed whatever the thread count, splittable into shards that merge
/// exactly (a shard is a contiguous range of the global sample index).

#include <array>
#include <cstdint>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "controller/spec.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"
#include "verify/sampling.h"

namespace lyapac::verify {

/// Options of a sweep.
struct SweepOptions {
  std::int64_t samples_per_sampler = 10000;  ///< N per sampler kind
  std::vector<SamplerKind> samplers{SamplerKind::kUniform, SamplerKind::kHalton};
  SamplingOptions sampling;
  LyapunovOptions lyapunov;
  int threads = 1;
  int shard_index = 0, shard_count = 1;  ///< this process evaluates shard i of M
  /// Called from the calling thread about every 0.2 s with (done, total) of this shard.
  std::function<void(std::int64_t, std::int64_t)> progress;
  bool IsValid(std::string* why) const;
};

/// One evaluated sample (one samples.csv row). Global index g = sampler_slot·N + index.
struct SampleRecord {
  std::int64_t global_index = 0;
  int sampler = 0;         ///< SamplerKind as int
  std::int64_t index = 0;  ///< index within the sampler's sequence
  bool ok = false;
  double e_norm = 0, ue_norm = 0, J_norm = 0, G_minus_Gd_norm = 0, ec_norm = 0;
  double dL = 0, dL_error = 0, dL_critic = 0, dL_cost = 0, bound21 = 0, margin = 0, tolerance = 0;
  double trace_residual = 0, trace_scale = 0;
  bool bound_holds = false, decreasing = false, outside_uub = false, clamped = false;
  bool corrected_bound_holds = false;  ///< diagnostic: lyapunov::Bound21Corrected
  std::uint32_t critic_flags = 0;
  EvalFailure failure = EvalFailure::kNone;  ///< why ok is false
  /// kGroundTruth Ipopt spot check (LyapunovResult): done, and the relative cost difference
  /// (NaN when not done or when Ipopt did not converge).
  bool spot_checked = false;
  double spot_rel_diff = std::numeric_limits<double>::quiet_NaN();
};

/// Record from an evaluation.
SampleRecord MakeRecord(std::int64_t global_index, SamplerKind kind, std::int64_t index,
                        const LyapunovResult& r);

/// The [begin, end) global indices of shard i of M over total samples.
void ShardRange(std::int64_t total, int shard_index, int shard_count, std::int64_t* begin,
                std::int64_t* end);

/// Runs this shard's samples; records in global-index order. Throws std::invalid_argument on
/// invalid options. `seconds` (optional) receives the wall time of the evaluation.
std::vector<SampleRecord> RunSweep(const controller::RunSpec& run,
                                   const lyapunov::DesignConstants& constants,
                                   const SweepOptions& options, double* seconds = nullptr);

/// Rebuilds the state of a record (for falsification starts and counterexample files).
void StateOfRecord(const StateSpace& space, const SweepOptions& options, const SampleRecord& record,
                   VerifyState* state);

/// A fraction with its 95 % Wilson score interval.
struct Fraction {
  std::int64_t count = 0, total = 0;
  double value = 0, lo = 0, hi = 0;
};
/// Wilson score interval at z = 1.959964 (95 %).
Fraction WilsonFraction(std::int64_t count, std::int64_t total);
nlohmann::json ToJson(const Fraction& f);

/// Summary of records (one sampler or all).
struct SweepSummary {
  std::string sampler;  ///< "uniform", "halton" or "all"
  std::int64_t total = 0, evaluated = 0, failed_evaluations = 0;
  /// failed_evaluations by EvalFailure (index = the enum's value).
  std::array<std::int64_t, kNumEvalFailures> failures{};
  Fraction bound_holds;            ///< ΔL_c ≤ (eq. 21)
  Fraction corrected_bound_holds;  ///< diagnostic: ΔL_c ≤ lyapunov::Bound21Corrected
  std::int64_t violations_explained_by_factor = 0;  ///< (eq. 21) fails, corrected bound holds
  Fraction decreasing;                              ///< ΔL_c < 0
  std::int64_t outside_uub = 0;
  Fraction decreasing_outside_uub;  ///< ΔL_c < 0 among states outside the UUB set
  Fraction law_inactive;            ///< ‖G − G_d‖ ≤ 1e-12 m: the Lyapunov law cannot act
  Fraction trace_condition;  ///< |trace residual| ≤ 1e-6·max(scale, 1e-12) among active states
  Fraction clamped;
  double worst_margin = -1e300;          ///< max (ΔL_c − bound21)
  std::int64_t worst_margin_index = -1;  ///< global index
  double worst_dL_outside = -1e300;      ///< max ΔL_c outside the UUB set
  std::int64_t worst_dL_outside_index = -1;
  double max_trace_rel_residual = 0.0;
  double mean_dL = 0, mean_dL_error = 0, mean_dL_critic = 0, mean_dL_cost = 0;
  /// kGroundTruth Ipopt spot checks among the evaluated states: how many, how many Ipopt did not
  /// converge on, and the largest relative cost difference (with its global index). JSON block
  /// `ground_truth_spot_checks`, present when some state was checked.
  std::int64_t spot_checks = 0, spot_check_ipopt_failures = 0;
  double spot_max_rel_diff = 0.0;
  std::int64_t spot_max_rel_diff_index = -1;
};
/// Summaries for `all` and per sampler; records must be in global-index order (sums and ties
/// are taken in that order, so a merge of shards gives identical numbers).
std::vector<SweepSummary> Summarize(const std::vector<SampleRecord>& records,
                                    const std::vector<SamplerKind>& samplers);
nlohmann::json ToJson(const SweepSummary& s);

/// CSV header and rows (doubles with 17 significant digits: they read back exactly).
std::string SamplesCsvHeader();
std::string SamplesCsvRow(const SampleRecord& r);
/// Parses a samples.csv text; throws std::invalid_argument naming the line on bad input.
std::vector<SampleRecord> ParseSamplesCsv(const std::string& text);

}  // namespace lyapac::verify
