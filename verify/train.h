#pragma once
/// `lyapac train`: fits ac-certified's trained correction (controller/trained_correction.h) to
/// the ground truth (docs/design.md "Learning toward the optimum").
///
/// The critic is the ground truth's co-state and the actor's target is (eq. 12) with it:
///   u*(k) = u_d,gap(k) − T R⁻¹ λ(k+1),
/// unclipped (the filter and the speed box act on the sum; the clipped optimal u as target gave a
/// 26 % gap on paper-sim against 0.10 %, docs/studies/issue-29), with u_d,gap the ground truth's
/// fixed feed-forward (solvers/ground_truth.h) and λ the optimum's co-state (solvers/summary.h:
/// costate[k] = λ(k+1)). The data are
///   - the best-known optimum over `horizon_s` (the multi-start of verify/multi_start.h, with no
///     weights loaded, so it does not depend on what is trained) for t ≤ data_end_s, and
///   - `perturbations_per_state` states every `perturbation_every_steps` steps of it, q₁..q₅
///     perturbed by N(0, perturbation_rad²) (seeded), each re-solved with the Riccati backend over
///     label_horizon_s (the same fixed u_d and reference from there, started from the optimum's
///     controls), their first `label_steps` states kept,
/// and A is the ridge least-squares fit of g(‖e‖) A φ to u* − prior at those states (columns scaled
/// to unit maximum, ridge λ·n on the scaled normal equations; states with g = 0 carry no
/// information and are left out). Deterministic by seed on any number of threads: the perturbed
/// states are drawn before any solve and the solves are collected in draw order.

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "controller/spec.h"
#include "controller/trained_correction.h"
#include "solvers/tracking_problem.h"
#include "verify/multi_start.h"

namespace lyapac::verify {

struct TrainOptions {
  /// Horizon H of the optimum the labels come from [s] (> 0).
  double horizon_s = 20.0;
  /// States of the optimum with t ≤ this are labels (the optimum's end, which a finite horizon
  /// distorts, is left out) [s], in (0, horizon_s].
  double data_end_s = 16.0;
  /// Horizon of each perturbed state's re-solve [s] (> 0; cut at the optimum's end).
  double label_horizon_s = 8.0;
  /// σ of the perturbation of q₁..q₅ [rad] (≥ 0).
  double perturbation_rad = 0.03;
  /// Perturbed states every this many steps of the optimum (≥ 1), this many each (≥ 0).
  int perturbation_every_steps = 50;
  int perturbations_per_state = 2;
  /// States kept from each re-solve (≥ 1).
  int label_steps = 10;
  /// Ridge λ on the scaled normal equations (> 0).
  double ridge = 1e-8;
  /// The correction's gate [m] (trained_correction.h), 0 ≤ low < high.
  double gate_low_m = 0.002;
  double gate_high_m = 0.01;
  /// Worker threads of the solves (0: the hardware's count). Does not change the result.
  int threads = 0;
  /// Seed of the perturbations and of the multi-start (the run's seed when not set).
  std::optional<std::uint64_t> seed;
  /// The ground truth's multi-start (its seed and threads are replaced by the two above).
  MultiStartOptions multi_start;

  /// On failure writes "<field>: expected X, got Y".
  bool IsValid(std::string* why) const;
};

struct TrainResult {
  /// A and the gate; provenance's model, sample time, seed, optimum cost and horizon filled (the
  /// caller adds the scenario's name and hash, the git revision and the settings).
  controller::TrainedCorrection correction;
  std::string optimum_start;        ///< the multi-start's best start
  int optimum_local_optima = 0;     ///< distinct local optima it found
  int samples_optimum = 0;          ///< labels from the optimum (g > 0)
  int samples_perturbed = 0;        ///< labels from the re-solves (g > 0)
  int solves = 0;                   ///< perturbed re-solves attempted
  int solves_failed = 0;            ///< of those, not converged (their labels left out)
  int starts_outside_limits = 0;    ///< perturbed states outside the joint limits (not solved)
  double rms_target_rad_s = 0.0;    ///< RMS ‖u* − prior‖ over the labels
  double rms_residual_rad_s = 0.0;  ///< RMS ‖u* − prior − g A φ‖ over the labels
  double optimum_time_s = 0.0, labels_time_s = 0.0, fit_time_s = 0.0;
  std::uint64_t seed = 0;
};

/// The actor's target (eq. 12) with a solve's co-state: u*(k0 + i) = u_d(k0 + i) − T R⁻¹ λ(i + 1),
/// for a solve of `problem`'s steps from k0 on (solvers/summary.h: costate[i] = λ(i + 1) of that
/// solve; u_d and R are problem's). Where no bound binds it is the solve's own u(i).
Vector6d CostateTarget(const solvers::TrackingProblemSpec& problem,
                       const std::vector<Vector6d>& costate, int k0, int i);

/// A line of progress for the terminal.
using TrainProgress = std::function<void(const std::string&)>;

/// Trains the correction for `run` (its ac-certified options: prior gain, null-space term). Throws
/// std::invalid_argument on bad options or run pieces (the feed-forward rule previous_jacobian,
/// whose u_d depends on the previous state, is not supported) and std::runtime_error when the
/// ground truth does not converge or no state carries a label.
TrainResult TrainCorrection(const controller::RunSpec& run, const TrainOptions& options,
                            const TrainProgress& progress = {});

/// The run without trained weights (ac_certified.weights and its correction cleared): what the
/// ground truth's controller starts are run on, so that it never depends on the weights.
controller::RunSpec WithoutTrainedWeights(const controller::RunSpec& run);
/// True when the run's ac-certified has a trained correction.
bool HasTrainedWeights(const controller::RunSpec& run);

}  // namespace lyapac::verify
