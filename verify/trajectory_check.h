#pragma once
/// Trajectory checks: along a closed-loop run of the scenario, ΔL_c(k) (eq. 18) per step, the
/// bound (eq. 21), Assumption 1 along the run, and whether and when ‖e‖ enters the UUB ball
/// of radius r_e (eq. 22) and whether it stays.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "controller/spec.h"
#include "verify/constants.h"
#include "verify/lyapunov.h"
#include "verify/sweep.h"

namespace lyapac::verify {

struct TrajectoryCheckOptions {
  std::string controller = "ac";  ///< a registered controller that learns (controller/registry.h)
  double duration_s = 0.0;        ///< ≤ 0 → the scenario's duration
  LyapunovOptions lyapunov;       ///< cost-to-go estimate; kRollout uses the run's own future ψ
  /// kGroundTruth: ΔL_c at every stride-th step only (two Ipopt solves each), ≥ 1.
  int ground_truth_stride = 50;
};

/// One step of the run.
struct TrajectoryStep {
  double t = 0.0;
  double e_norm = 0.0, ue_norm = 0.0, J_norm = 0.0, ec_norm = 0.0, G_minus_Gd_norm = 0.0;
  double dL = 0.0, bound21 = 0.0;  ///< NaN where ΔL_c needs steps past the run's end
  bool in_uub_ball = false;        ///< ‖e‖ ≤ r_e
};

struct TrajectoryCheckSummary {
  std::string controller;
  std::string cost_to_go;
  int steps = 0;
  int evaluated_steps = 0;      ///< steps with a ΔL_c (rollout: all but the last N + 1;
                                ///< ground_truth: every stride-th step whose solves converged)
  int failed_steps = 0;         ///< ground_truth: steps whose IK path or solves failed
  int ground_truth_stride = 0;  ///< ground_truth: the stride used (0 otherwise)
  Fraction decreasing;          ///< ΔL_c < 0
  Fraction bound_holds;         ///< ΔL_c ≤ (eq. 21)
  Fraction decreasing_outside_uub;
  double worst_margin = -1e300;
  double worst_margin_t = 0.0;
  double max_J_norm = 0.0;  ///< Assumption 1 along the run: ≤ λ_J?
  bool assumption1_holds = false;
  double r_e = 0.0;
  double min_e_norm = 0.0, final_e_norm = 0.0, rms_e_last20 = 0.0;
  std::optional<double> first_entry_s;         ///< first time ‖e‖ ≤ r_e
  std::optional<double> entered_and_stayed_s;  ///< time after which ‖e‖ ≤ r_e to the end
  std::vector<TrajectoryStep> rows;
};

/// Runs the check. Throws std::invalid_argument on a non-actor-critic controller name.
TrajectoryCheckSummary RunTrajectoryCheck(const controller::RunSpec& run,
                                          const lyapunov::DesignConstants& constants,
                                          const TrajectoryCheckOptions& options);
nlohmann::json ToJson(const TrajectoryCheckSummary& s);
/// trajectory.csv text.
std::string TrajectoryCsv(const TrajectoryCheckSummary& s);

}  // namespace lyapac::verify
