#pragma once
/// Falsification: from the worst sampled states, NLopt searches (local LN_BOBYQA from each start,
/// and the global GN_CRS2_LM over the whole box) for states that maximise ΔL_c − bound (eq. 21),
/// and ΔL_c outside the UUB set (eq. 22). Every counterexample is a replayable state file.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "controller/spec.h"
#include "verify/lyapunov.h"
#include "verify/sweep.h"

namespace lyapac::verify {

enum class FalsifyObjective {
  kBoundViolation,      ///< maximise ΔL_c − bound (eq. 21)
  kIncreaseOutsideUub,  ///< maximise ΔL_c over states outside the UUB set (eq. 22)
};
std::string_view ToString(FalsifyObjective o);

struct FalsifyOptions {
  int starts = 3;                     ///< worst samples used as local starts, per objective
  int local_max_evaluations = 300;    ///< per local search
  int global_max_evaluations = 1500;  ///< per objective
  std::uint64_t seed = 1;             ///< NLopt's generator (GN_CRS2_LM is randomised)
  /// Search space: q (joint box), e (error ball) and t_ref; the weights stay those of the start
  /// (the global search uses the weights of the worst sample).
  bool IsValid(std::string* why) const;
};

struct Counterexample {
  FalsifyObjective objective = FalsifyObjective::kBoundViolation;
  std::string method;  ///< "sample", "local:LN_BOBYQA", "global:GN_CRS2_LM"
  std::int64_t start_global_index = -1;
  double value = 0.0;     ///< objective at the state
  bool violates = false;  ///< the claim fails at this state (value > tolerance)
  int evaluations = 0;
  VerifyState state;
  LyapunovResult result;
};

struct FalsifySummary {
  std::vector<Counterexample> best;  ///< best per (objective, method), worst first per objective
  int evaluations = 0;
  double seconds = 0.0;
};

/// Runs the searches from the records of a sweep (all of it, in global-index order).
FalsifySummary Falsify(const controller::RunSpec& run, const lyapunov::DesignConstants& constants,
                       const SweepOptions& sweep, const std::vector<SampleRecord>& records,
                       const FalsifyOptions& options);

/// A replayable counterexample file (JSON): scenario path and overrides, Lyapunov options,
/// the design constants used, the state, and the numbers found.
nlohmann::json CounterexampleJson(const Counterexample& c, const std::string& scenario_path,
                                  const std::vector<std::string>& overrides,
                                  const lyapunov::DesignConstants& constants,
                                  const LyapunovOptions& lyapunov);

/// Result of replaying a state file.
struct Replay {
  LyapunovResult result;
  nlohmann::json recorded;  ///< the file's "found" block, to compare
  std::string scenario_path;
  std::string cost_to_go;
};
/// The scenario a counterexample file was found in: its path and the overrides, for the
/// command that replays it to load (verify works on the run, never on the file). Throws
/// std::invalid_argument when the file lacks scenario_path, lyapunov, constants or state.
struct CounterexampleSource {
  std::string scenario_path;
  std::vector<std::string> overrides;
};
CounterexampleSource CounterexampleSourceOf(const nlohmann::json& file);
/// Re-evaluates the file's state with its recorded constants and Lyapunov options on `run`
/// (the run of CounterexampleSourceOf(file)). Throws std::invalid_argument on a malformed file.
Replay ReplayCounterexample(const nlohmann::json& file, const controller::RunSpec& run);
/// Human-readable numbers of a result.
std::string DescribeResult(const LyapunovResult& r, const lyapunov::DesignConstants& c);

}  // namespace lyapac::verify
