#pragma once
/// A backend-independent check of the first-order (KKT) conditions of TrackingProblem at a
/// returned solution and its multipliers, with the sign convention of summary.h:
///   L = f + Σ_k μ(k)ᵀ(q(k+1) − q(k) − T u(k)) − z_lᵀ(x − x_l) + z_uᵀ(x − x_u)
///       + Σ_{k ≥ k_dl} ν(k) (½‖e(k)‖² − ½r_dl²)   (the error deadline, when the problem has one).
/// The residuals are recomputed from TrackingProblem's own derivatives (StateCost, ControlCost),
/// never from a backend's internals, so the same check scores Ipopt and the Riccati backend.

#include <string>

#include "solvers/summary.h"
#include "solvers/tracking_problem.h"

namespace lyapac::solvers {

/// Residuals of the KKT conditions, all max-norms over the horizon.
struct KktResiduals {
  /// ‖∂L/∂u(k)‖_∞ = ‖∇ℓ_u(k) − T μ(k) − z_l^u(k) + z_u^u(k)‖_∞ [cost units per rad/s].
  double stationarity_u = 0.0;
  /// ‖∂L/∂q(k)‖_∞, k = 1..N: ∇ℓ_q(k) + μ(k−1) − μ(k) − z_l^q(k) + z_u^q(k) (μ(N) := 0)
  /// + ν(k)∇c(k) from the deadline step on [cost/rad].
  double stationarity_q = 0.0;
  /// max s·z over the enforced bounds (s the distance to the bound) and |ν(c − c_max)| over the
  /// deadline's steps [cost units].
  double complementarity = 0.0;
  /// max(0, −z) over all bound and deadline multipliers (they must be ≥ 0).
  double dual_sign = 0.0;
  /// max(dynamics residual, bound violation) [rad, rad/s].
  double primal = 0.0;
  /// The largest of the above (mixed units; each is compared with its own tolerance in tests).
  double max() const;
  /// "stationarity u 1e-12, q 3e-13, complementarity ..., dual sign ..., primal ...".
  std::string ToString() const;
};

/// KKT residuals of trajectory with multipliers. Throws std::invalid_argument naming the field
/// when the trajectory or a multiplier vector does not have the problem's horizon (backends that
/// return no multipliers, Ceres and NLopt, cannot be checked this way).
KktResiduals CheckKkt(const TrackingProblem& problem, const Trajectory& trajectory,
                      const Multipliers& multipliers);

}  // namespace lyapac::solvers
