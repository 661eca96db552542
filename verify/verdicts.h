#pragma once
/// Verdicts: one per claim of the paper, each holds / fails / not applicable, computed from the
/// evidence (sweep summaries, trajectory check, falsification, discretisation check).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "verify/constants.h"
#include "verify/discretization.h"
#include "verify/falsify.h"
#include "verify/sweep.h"
#include "verify/trajectory_check.h"

namespace lyapac::verify {

enum class VerdictStatus { kHolds, kFails, kNotApplicable };
std::string_view ToString(VerdictStatus s);
VerdictStatus VerdictStatusFromString(std::string_view name);

struct Verdict {
  std::string id;     ///< stable name, e.g. "bound_21"
  std::string claim;  ///< the paper's claim, with its equation
  VerdictStatus status = VerdictStatus::kNotApplicable;
  std::string evidence;             ///< counts, worst case
  std::string counterexample_file;  ///< relative to the run directory ("" if none)
};
nlohmann::json ToJson(const Verdict& v);

/// Everything the verdicts are computed from. Pointers may be null (check not run).
struct VerdictInputs {
  const lyapunov::DesignConstants* constants = nullptr;
  const std::vector<SweepSummary>* sweep = nullptr;  ///< [0] = all samplers
  double max_sample_J_norm = 0.0;
  const TrajectoryCheckSummary* trajectory = nullptr;
  const FalsifySummary* falsify = nullptr;
  /// Counterexample file name for each entry of falsify->best ("" if not written).
  const std::vector<std::string>* counterexample_files = nullptr;
  const DiscretizationSummary* discretization = nullptr;
};

/// Computes the verdicts (fixed order, one per claim).
std::vector<Verdict> ComputeVerdicts(const VerdictInputs& in);

}  // namespace lyapac::verify
