#pragma once
/// The sampled check of the verified controller's guarantee (controller/lyapunov_filter.h):
/// at states drawn from its certified region, the exact one-step difference of V(e) = ½eᵀQe on
/// the TRUE plant, ΔV = V(x_d(k+1) − f(q + T u)) − V(e), u the controller's filtered command.
/// The claim: ΔV < 0 at every state with r ≤ ‖e‖ ≤ E, and V(e(k+1)) ≤ max((1 − α)V, ½b_f²).
///
/// States: q uniform in the region's joint box (a scenario's `certificate:`), kept when the float
/// σ_min(J_pos(q)) ≥ s (a superset of the certified union of proved leaves, so a pass here
/// covers the certificate's region); e uniform in direction with ‖e‖ half log-uniform and half
/// volume-uniform on [r, E]; the reference step G = x_d(t + T) − x_d(t) at a uniform t of the
/// scenario's duration; the actor's command, for half the states, the controller's own (its
/// networks set to weights drawn from the scenario's initialisation range widened 10×) and,
/// for the other half, any û uniform in ±2 × the speed limits (the guarantee holds for any
/// actor output). Then a falsification search (NLopt LN_BOBYQA from the worst states over
/// q2..q5, e and t) for the largest ΔV / V. Deterministic for a seed whatever the threads.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "controller/spec.h"
#include "lyapunov/certificate.h"

namespace lyapac::verify {

struct CertifiedDecreaseOptions {
  std::int64_t samples = 10000;
  std::uint64_t seed = 1;
  int threads = 2;
  int falsify_starts = 8;   ///< worst states the local search starts from
  int falsify_evals = 400;  ///< evaluations per start
  double weight_range_factor = 10.0;
  /// The controller checked: a registered one with a Lyapunov filter (ac-certified and its
  /// ablations).
  std::string controller = "ac-certified";
  /// Where the states are drawn: the certificate's joint box, s and E (a scenario's
  /// `certificate:`).
  lyapunov::RegionSpec region;
};

/// One evaluated state (the worst ones are kept).
struct CertifiedDecreaseState {
  std::int64_t index = -1;
  Vector6d q = Vector6d::Zero();
  Vector3d e = Vector3d::Zero();
  double t = 0.0;
  bool network_actor = false;
  double V = 0.0, dV = 0.0, ratio = 0.0;  ///< ratio = ΔV / V
  std::uint32_t filter_flags = 0;
};

struct CertifiedDecreaseSummary {
  std::string controller;
  double radius_m = 0.0, error_max_m = 0.0, sigma_min_m = 0.0, alpha = 0.0;
  std::int64_t drawn = 0;              ///< states drawn
  std::int64_t outside_region = 0;     ///< rejected: float σ_min(J_pos) < s
  std::int64_t evaluated = 0;          ///< states of the region evaluated
  std::int64_t infeasible = 0;         ///< the filter found no admissible command
  std::int64_t filter_active = 0;      ///< the filter changed û
  std::int64_t violations = 0;         ///< ΔV ≥ 0 (every state has ‖e‖ ≥ r)
  std::int64_t factor_violations = 0;  ///< V(k+1) > max((1 − α)V, ½b_f²)(1 + 1e-12)
  double max_ratio = -1.0;             ///< max ΔV / V (negative: V decreases everywhere)
  std::optional<CertifiedDecreaseState> worst;
  double falsify_best_ratio = -1.0;  ///< best ΔV / V the search found
  int falsify_evaluations = 0;
  std::optional<CertifiedDecreaseState> falsify_best;
};

/// True for the controllers the stage applies to: registered with a Lyapunov filter
/// (ControllerEntry::filtered; ac-certified and its variants).
bool HasLyapunovFilter(const std::string& name);

/// Runs the check for options.controller on the run. Throws std::invalid_argument when that
/// controller has no Lyapunov filter.
CertifiedDecreaseSummary RunCertifiedDecrease(const controller::RunSpec& run,
                                              const CertifiedDecreaseOptions& options);

nlohmann::json ToJson(const CertifiedDecreaseSummary& summary);

}  // namespace lyapac::verify
