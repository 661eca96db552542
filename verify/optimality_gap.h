#pragma once
/// Optimality gap: each controller's accumulated cost over a horizon against the ground-truth
/// optimum (Ipopt) from the same initial state, reference and cost ψ (docs/design.md "The
/// optimality gap and the ground truth").
///
/// Every controller is simulated in closed loop for N = round(H/T) steps from the scenario's
/// q(0); its trajectory is scored with the ground-truth problem's ψ (solvers/ground_truth.h:
/// u_d is the scenario's feed-forward rule along the IK reference joint path, the same fixed
/// sequence for every controller and for the optimum). The optimum is solved with the joint
/// speed limits the controllers are held to (unless the scenario's speed_limit_mode is none)
/// and the joint position limits. By default it is the best known optimum of a multi-start
/// (verify/multi_start.h): the start set includes every registered controller's run, not only
/// the listed ones, so the optimum does not depend on which controllers are compared.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/enum_names.h"
#include "controller/simulation.h"
#include "controller/spec.h"
#include "solvers/ipopt_solver.h"
#include "solvers/riccati_solver.h"
#include "solvers/summary.h"
#include "solvers/tracking_problem.h"
#include "verify/multi_start.h"

namespace lyapac::verify {

/// How the optimum is started.
enum class GapInitialGuess {
  kMultiStart,      ///< the multi-start of verify/multi_start.h (default)
  kBestController,  ///< one start: the lowest-cost listed controller's trajectory (projected)
  kZero,            ///< one start: u ≡ 0
};
/// The names of GapInitialGuess values (common/enum_names.h).
inline constexpr common::EnumName<GapInitialGuess> kGapInitialGuessNames[] = {
    {GapInitialGuess::kMultiStart, "multi-start"},
    {GapInitialGuess::kBestController, "best"},
    {GapInitialGuess::kZero, "zero"},
};
std::string_view ToString(GapInitialGuess g);
GapInitialGuess GapInitialGuessFromString(std::string_view name);

struct GapOptions {
  /// Horizon H [s] (> 0); N = round(H / T) steps.
  double horizon_s = 1.0;
  /// Controllers to score (registered names, controller/registry.h), at least one.
  std::vector<std::string> controllers;
  /// Speed limits in the ground truth: nullopt follows the scenario (on unless
  /// speed_limit_mode is none).
  std::optional<bool> enforce_speed_limits;
  /// Joint position limits in the ground truth.
  bool enforce_position_limits = true;
  GapInitialGuess initial_guess = GapInitialGuess::kMultiStart;
  /// The multi-start's options (initial_guess kMultiStart); its seed is replaced by `seed`, or by
  /// the scenario's seed when `seed` is not set.
  MultiStartOptions multi_start;
  std::optional<std::uint64_t> seed;
  /// The backend that computes the optimum: kRiccati (default; solvers/riccati_solver.h),
  /// kIpopt, or kCeres (unconstrained in one kind of bound: it cannot hold speed and position
  /// limits together, so that combination is rejected by IsValid's caller before any work).
  solvers::Backend backend = solvers::Backend::kRiccati;
  solvers::IpoptSolver::Options ipopt;
  solvers::RiccatiSolver::Options riccati;
  /// With a backend other than Ipopt, also solve the same problem with Ipopt — from the same
  /// guess (one start) or from the best known optimum's solution (multi-start) — and report the
  /// two side by side (GapResult::ipopt_check).
  bool cross_check_ipopt = true;
  /// Also solve with NLopt L-BFGS (speed limits as bounds, gradient by the co-state recursion)
  /// from where the Ipopt check starts (above), as an independent check of the optimum. Position
  /// limits are dropped for NLopt (L-BFGS takes bounds only); the check is marked inapplicable when
  /// Ipopt has a position limit active (within 1e-6 rad).
  bool cross_check_nlopt = false;
  /// An error deadline in the ground truth: ‖e(k)‖ ≤ deadline_radius_m at every step with
  /// kT ≥ deadline_s (a settling requirement as a hard constraint: "the best plan that is
  /// within 1 cm from 2 s on"; nullopt: none). Needs the Ipopt backend, the only one that holds
  /// state constraints, and no NLopt check.
  std::optional<double> deadline_s;
  double deadline_radius_m = 0.01;

  bool IsValid(std::string* why) const;
};

/// One scored controller.
struct ControllerGap {
  std::string name;
  /// Σ ψ over the horizon with the ground-truth ψ.
  double cost = 0.0;
  /// cost − optimal cost, and that over the optimal cost. Meaningful only when
  /// GapResult::optimum_converged().
  double absolute_gap = 0.0;
  double relative_gap = 0.0;
  /// The controller's own accumulated cost (its own u_d along its own states), for reference.
  double own_cost = 0.0;
  /// Largest violation of the ground truth's bounds along the run (0: feasible for it).
  double bound_violation = 0.0;
  controller::SimulationSummary simulation;
  solvers::Trajectory trajectory;
  /// ‖e(k)‖, k = 0..N.
  std::vector<double> error_norm;
  /// The run's cost is below the best known optimum by more than its solver's tolerance
  /// (impossible when the run is one of the starts; a warning, kept as a check).
  bool below_best_known = false;
};

struct GapResult {
  std::string scenario_name;  ///< set by the caller that knows the scenario (reports/)
  double horizon_s = 0.0;
  int horizon_steps = 0;
  double sample_time_s = 0.0;
  std::string feedforward_rule;
  bool speed_limits = false;
  bool position_limits = false;
  /// The error deadline the ground truth held (GapOptions::deadline_s): its time, its first
  /// step and its radius; nullopt: none.
  std::optional<double> deadline_s;
  int deadline_step = 0;
  double deadline_radius_m = 0.0;
  /// The start of the optimum: "zero", the controller name (single start), or the multi-start's
  /// best start ("controller:clik", "ik-path", …).
  std::string initial_guess;
  /// "multi-start", "best" or "zero" (GapInitialGuess).
  std::string policy;
  /// The best known optimum (multi-start) or the single start's solve.
  solvers::Summary optimum;
  /// The multi-start's outcomes, local optima and seed (policy "multi-start" only).
  std::optional<MultiStartResult> multi_start;
  std::uint64_t seed = 0;
  /// ‖e(k)‖ of the optimum, k = 0..N.
  std::vector<double> optimum_error_norm;
  std::vector<ControllerGap> controllers;
  /// Ipopt on the same problem (GapOptions::cross_check_ipopt), if run: from the same guess
  /// (single start) or from the best known optimum's solution (multi-start).
  std::optional<solvers::Summary> ipopt_check;
  /// NLopt cross-check (GapOptions::cross_check_nlopt), if run.
  std::optional<solvers::Summary> cross_check;
  /// False when Ipopt had a position limit active, so NLopt solved a different problem.
  bool cross_check_applicable = false;

  bool optimum_converged() const { return optimum.converged(); }
};

/// Simulates, solves and scores over the run's first round(H/T) steps. Throws
/// std::invalid_argument on bad options or run pieces (no or an unknown controller, an
/// unreachable reference, …) before any solve.
GapResult ComputeOptimalityGap(const controller::RunSpec& run, const GapOptions& options);

/// One shard of the multi-start ground truth (`lyapac gap --shard i/M`): the solves of the
/// starts StartShard selects, with the whole start set's names so that a merge can check that
/// the shards cover it once.
struct GapShard {
  StartShard shard;
  /// The seed the perturbed starts were drawn with (GapOptions::seed or the run's).
  std::uint64_t seed = 0;
  /// Every start of the multi-start, in order (MultiStartNames), not only this shard's.
  std::vector<std::string> start_names;
  /// This shard's solves, ascending start index.
  StartSolves solves;
};

/// Builds the start set of ComputeOptimalityGap and solves the starts of `shard` only; nothing
/// is concluded (no clustering, no Ipopt check, no gap). Throws std::invalid_argument as
/// ComputeOptimalityGap does, on a bad shard, and when options.initial_guess is not kMultiStart.
GapShard ComputeGapShard(const controller::RunSpec& run, const GapOptions& options,
                         StartShard shard);

/// The gap concluded from the solves of every start (the shards' solves merged, solved[i].index
/// == i): the start set is rebuilt and must have the solves' names, then the conclusion of
/// ComputeOptimalityGap follows (clustering, best known optimum, Ipopt and NLopt checks, the
/// controllers' gaps), so the result equals ComputeOptimalityGap's on the same run and options
/// except for the timings. `threads` is recorded as the multi-start's. Throws
/// std::invalid_argument as ComputeOptimalityGap does, when options.initial_guess is not
/// kMultiStart, or when the solves do not match the start set (count or a name).
GapResult ConcludeOptimalityGap(const controller::RunSpec& run, const GapOptions& options,
                                std::vector<SolvedStart> solved, int threads);

}  // namespace lyapac::verify
