#pragma once
/// The finite-horizon optimal tracking problem every lyapac controller is measured against:
///
///   minimise  Σ_{k=0}^{N−1} ψ(k) + ½ e(N)ᵀ Q_f e(N)
///   over      u(0..N−1), q(1..N)
///   s.t.      q(k+1) = q(k) + T u(k)                      (plant, eq. 1)
///             q_min ≤ q(k) ≤ q_max, k = 1..N              (optional)
///             |u_j(k)| ≤ qd_max_j, k = 0..N−1             (optional)
///             ‖e(k)‖ ≤ r_dl, k = k_dl..N                  (optional: an error deadline)
///
/// with ψ(k) = ½ (e(k)ᵀ Q e(k) + u_e(k)ᵀ R u_e(k)), e(k) = x_d(k) − f(q(k)),
/// u_e(k) = u_d(k) − u(k): the finite-horizon version of the cost (eq. 5).
///
/// Feed-forward. The problem takes u_d(0..N−1) as a fixed, precomputed sequence. The paper's
/// rule u_d = J(q(k))⁺ G(k)/T depends on the state; putting it inside the optimisation would
/// make ψ depend on q through a pseudo-inverse and change the problem each controller is
/// scored on. Instead whoever builds the problem (the gap tool) evaluates the rule once along
/// one stated joint path, and every controller's cost is evaluated with this same ψ
/// (Cost(trajectory)), so the comparison is apples to apples.
///
/// The problem is shared by every backend (Ipopt, Ceres, NLopt); it provides exact first and
/// second derivatives of the per-step terms and the reduced gradient by the co-state
/// recursion (eq. 7).

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "solvers/task_map.h"
#include "ur/types.h"

namespace lyapac::solvers {

/// A joint trajectory of horizon N: q(0..N) [rad] (q(0) is the initial state) and
/// u(0..N−1) [rad/s].
struct Trajectory {
  std::vector<Vector6d> q;
  std::vector<Vector6d> u;
  /// N = u.size().
  int horizon() const { return static_cast<int>(u.size()); }
};

/// Everything that defines one problem besides the task map. Units: s, rad, rad/s, m.
struct TrackingProblemSpec {
  /// T [s], > 0.
  double sample_time_s = 0.002;
  /// Task-space error weight Q (3×3, symmetric positive definite).
  Matrix3d Q = Matrix3d::Identity();
  /// Control weight R (6×6, symmetric positive definite).
  Matrix6d R = Matrix6d::Identity();
  /// Terminal weight Q_f on e(N) (3×3, symmetric positive semi-definite; zero: no term).
  Matrix3d Q_terminal = Matrix3d::Zero();
  /// q(0) [rad], fixed.
  Vector6d q0 = Vector6d::Zero();
  /// Reference x_d(0..N) [m]: N + 1 samples, N ≥ 1.
  std::vector<Vector3d> x_d;
  /// Feed-forward u_d(0..N−1) [rad/s]: N samples (see the file comment on how it is chosen).
  std::vector<Vector6d> u_d;
  /// Enforce q_min ≤ q(k) ≤ q_max for k = 1..N (q(0) must lie inside).
  bool enforce_position_limits = false;
  Vector6d q_min_rad = Vector6d::Constant(-1e3);
  Vector6d q_max_rad = Vector6d::Constant(1e3);
  /// Enforce |u_j(k)| ≤ qd_max_j for k = 0..N−1.
  bool enforce_speed_limits = false;
  Vector6d qd_max_rad_s = Vector6d::Constant(1e3);
  /// Error deadline: ‖e(k)‖ ≤ deadline_radius_m for every k = deadline_step..N (a settling
  /// requirement such as "within 1 cm from 2 s on" as a hard state constraint). 0: none;
  /// otherwise 1 ≤ deadline_step ≤ N and deadline_radius_m > 0. Only the Ipopt backend holds
  /// it; the others refuse a problem that has one.
  int deadline_step = 0;
  double deadline_radius_m = 0.0;
};

/// Validated, immutable problem. Construction throws std::invalid_argument naming the field
/// ("expected X, got Y") for: N = 0 or size mismatch of x_d/u_d, non-finite entries, T ≤ 0,
/// Q/R not symmetric positive definite, Q_f not symmetric positive semi-definite, q_min ≥ q_max,
/// q(0) outside the position limits, qd_max ≤ 0, a deadline step outside 0..N or a deadline
/// radius ≤ 0. No solver ever sees an invalid problem.
class TrackingProblem {
 public:
  TrackingProblem(std::shared_ptr<const TaskMap> task_map, TrackingProblemSpec spec);

  /// N.
  int horizon() const { return static_cast<int>(spec_.u_d.size()); }
  double sample_time_s() const { return spec_.sample_time_s; }
  const TrackingProblemSpec& spec() const { return spec_; }
  const TaskMap& task_map() const { return *task_map_; }

  /// q(k+1) = q(k) + T u(k) from q(0). Throws std::invalid_argument when u.size() ≠ N.
  Trajectory Rollout(const std::vector<Vector6d>& u) const;
  /// The rollout of u ≡ 0 (the arm stays at q(0)), the default initial guess.
  Trajectory ZeroControlGuess() const;

  /// e(k) = x_d(k) − f(q) [m], k = 0..N.
  Vector3d Error(int k, const Vector6d& q) const;
  /// Σ ψ(k) + ½ e(N)ᵀQ_f e(N) on the given q and u (not re-rolled out: pair with
  /// DynamicsResidual when q comes from elsewhere). Throws on size mismatch.
  double Cost(const Trajectory& trajectory) const;
  /// Per-step costs c(0..N): c(k) = ψ(k) for k < N, c(N) = terminal term.
  std::vector<double> StageCosts(const Trajectory& trajectory) const;

  /// State part of the cost at step k = 1..N: ½ e(k)ᵀ W e(k) with W = Q (k < N) or Q_f
  /// (k = N), its gradient −Jᵀ W e and exact Hessian JᵀWJ − Σ_a (W e)_a ∂²f_a/∂q².
  /// grad and hess may be null.
  double StateCost(int k, const Vector6d& q, Vector6d* grad, Matrix6d* hess) const;
  /// True when the spec has an error deadline (deadline_step ≥ 1).
  bool has_deadline() const { return spec_.deadline_step > 0; }
  /// The deadline's constraint function at step k = deadline_step..N: c(k) = ½‖e(k)‖², to be
  /// held ≤ ½ r_dl²; its gradient −Jᵀe and exact Hessian JᵀJ − Σ_a e_a ∂²f_a/∂q² (StateCost with
  /// W = I). grad and hess may be null.
  double DeadlineConstraint(int k, const Vector6d& q, Vector6d* grad, Matrix6d* hess) const;
  /// Throws std::invalid_argument naming `backend` when the problem has an error deadline: the
  /// backends other than Ipopt hold no state constraints.
  void RequireNoDeadline(const char* backend) const;
  /// ½ r_dl²: the constraint's upper bound.
  double DeadlineBound() const { return 0.5 * spec_.deadline_radius_m * spec_.deadline_radius_m; }
  /// Control part at step k = 0..N−1: ½ u_eᵀ R u_e; gradient −R u_e (may be null); Hessian R.
  double ControlCost(int k, const Vector6d& u, Vector6d* grad) const;
  /// ½ e(0)ᵀ Q e(0): constant, part of every cost.
  double InitialStateCost() const { return initial_state_cost_; }

  /// Reduced (single-shooting) cost V(u) and its gradient by the backward co-state recursion
  /// (eq. 7): λ(N) = −J(N)ᵀQ_f e(N), λ(k) = −J(k)ᵀQ e(k) + λ(k+1) (k = N−1..1), and
  /// ∂V/∂u(k) = −R u_e(k) + T λ(k+1). grad and costate (λ(1..N), stored at index k−1) may be
  /// null. Throws on size mismatch.
  double ReducedCostAndGradient(const std::vector<Vector6d>& u, std::vector<Vector6d>* grad,
                                std::vector<Vector6d>* costate) const;

  /// max_k ‖q(k+1) − q(k) − T u(k)‖_∞ [rad] (and ‖q(0) − q0‖_∞).
  double DynamicsResidual(const Trajectory& trajectory) const;
  /// Largest violation of the enforced bounds and of the deadline (0 when all hold) [rad,
  /// rad/s, or m for the deadline: ‖e(k)‖ − r_dl].
  double BoundViolation(const Trajectory& trajectory) const;
  /// ‖u − Π(u − ∇V(u))‖_∞ with Π the projection on the speed box (identity when speed limits are
  /// not enforced): a backend-independent first-order optimality measure of u. NaN when position
  /// limits are enforced (state constraints need their multipliers; use the backend's own KKT
  /// residual then).
  double ProjectedReducedGradient(const std::vector<Vector6d>& u) const;

 private:
  void Validate() const;
  void CheckTrajectory(const Trajectory& trajectory) const;
  double WeightedError(int k, const Vector6d& q, const Matrix3d& W, Vector6d* grad,
                       Matrix6d* hess) const;

  std::shared_ptr<const TaskMap> task_map_;
  TrackingProblemSpec spec_;
  double initial_state_cost_ = 0.0;
};

}  // namespace lyapac::solvers
