#pragma once
/// Where a closed-loop run of `ac-certified` lies with respect to a scenario's `certificate:` joint
/// BOX (not the certified region: that is the union of the proved leaves, and
/// certify::RunCoverageOf in certify/certify.h checks a run against it), the error shell
/// ‖e‖ ≤ E, and the ball ‖e‖ < r. A state is covered when q is in the box and ‖e‖ ≤ E, or
/// when ‖e‖ < r (inside the ball the certificate claims invariance of the ball's level, not
/// membership of the box). The run is covered from its first covered step when every later
/// step is covered too.

#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "controller/simulation.h"
#include "lyapunov/certificate.h"
#include "ur/model.h"

namespace lyapac::certify {

struct RegionCheck {
  int steps = 0;
  /// First step from which every step is covered (nullopt: the run ends outside).
  std::optional<int> covered_from_step;
  std::optional<double> covered_from_s;
  int uncovered_after_entry = 0;  ///< covered steps followed by an uncovered one (0 if covered)
  std::optional<double> first_in_box_s;  ///< first time q is in the box
  double min_sigma_after_entry = 0.0;    ///< min σ_min(J_pos) over covered steps (float)
  double max_error_after_entry_m = 0.0;
  Vector6d q_min_seen = Vector6d::Zero();  ///< joint range over the covered steps
  Vector6d q_max_seen = Vector6d::Zero();
};

/// Checks the logged run against the scenario's `certificate:` region and ball radius r.
RegionCheck CheckRegion(const lyapunov::RegionSpec& region, const ur::UrModel& model,
                        const std::vector<controller::StepRecord>& steps, double radius_m);

nlohmann::json ToJson(const RegionCheck& check);

}  // namespace lyapac::certify
