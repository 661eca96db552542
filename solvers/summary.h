#pragma once
/// What every tracking-problem backend reports: one status vocabulary, the cost, counters,
/// timings, residuals, the solution and the multipliers.

#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "common/enum_names.h"
#include "solvers/tracking_problem.h"
#include "ur/types.h"

namespace lyapac::solvers {

/// Which solver produced a Summary.
enum class Backend { kIpopt, kCeres, kNlopt, kRiccati };
/// The names of Backend values (common/enum_names.h).
inline constexpr common::EnumName<Backend> kBackendNames[] = {
    {Backend::kIpopt, "ipopt"},
    {Backend::kCeres, "ceres"},
    {Backend::kNlopt, "nlopt"},
    {Backend::kRiccati, "riccati"},
};
std::string_view ToString(Backend backend);
/// Inverse of ToString; throws std::invalid_argument naming the value.
Backend BackendFromString(std::string_view name);

/// Outcome of a solve. Only kOptimal and kAcceptable count as converged.
enum class SolverStatus {
  kOptimal,           ///< the backend's convergence test passed at its requested tolerance
  kAcceptable,        ///< converged to the backend's looser "acceptable" level / round-off
  kMaxIterations,     ///< iteration or evaluation limit reached
  kMaxTime,           ///< time limit reached
  kInfeasible,        ///< the backend detected (local) infeasibility
  kNumericalFailure,  ///< step computation, restoration or line search failed
  kFailed,            ///< anything else (invalid option, internal error, no solve yet)
};
/// The names of SolverStatus values (common/enum_names.h).
inline constexpr common::EnumName<SolverStatus> kSolverStatusNames[] = {
    {SolverStatus::kOptimal, "optimal"},
    {SolverStatus::kAcceptable, "acceptable"},
    {SolverStatus::kMaxIterations, "max_iterations"},
    {SolverStatus::kMaxTime, "max_time"},
    {SolverStatus::kInfeasible, "infeasible"},
    {SolverStatus::kNumericalFailure, "numerical_failure"},
    {SolverStatus::kFailed, "failed"},
};
std::string_view ToString(SolverStatus status);
/// Inverse of ToString; throws std::invalid_argument naming the value.
SolverStatus SolverStatusFromString(std::string_view name);
/// True for kOptimal and kAcceptable.
bool IsConverged(SolverStatus status);

/// Multipliers at the solution, sign convention L = f + Σ μ(k)ᵀ(q(k+1) − q(k) − T u(k))
/// − z_lᵀ(x − x_l) + z_uᵀ(x − x_u). Vectors are empty when a backend does not produce them.
struct Multipliers {
  /// μ(k), k = 0..N−1, of the dynamics constraints (Ipopt). At a stationary point
  /// μ(k) = −λ(k+1) with λ the co-state of (eq. 7).
  std::vector<Vector6d> dynamics;
  /// Bound multipliers of q(1..N) (index k−1) and of u(0..N−1), lower and upper, all ≥ 0.
  std::vector<Vector6d> position_lower, position_upper, speed_lower, speed_upper;
  /// Multipliers ν(k) ≥ 0 of the error deadline ½‖e(k)‖² ≤ ½r_dl² (index k−1, k = 1..N; 0 before
  /// the deadline step). Empty when the problem has no deadline.
  std::vector<double> deadline;
};

/// Common result of a solve.
struct Summary {
  Backend backend = Backend::kIpopt;
  SolverStatus status = SolverStatus::kFailed;
  /// The backend's own termination text (e.g. Ipopt's return code name).
  std::string message;
  /// Σ ψ(k) + terminal term at the returned trajectory, evaluated by TrackingProblem::Cost.
  double cost = std::numeric_limits<double>::quiet_NaN();
  /// Iterations (Ipopt, Ceres) or objective evaluations (NLopt, which counts no iterations).
  int iterations = 0;
  /// Wall-clock time of the solve call [s].
  double solve_time_s = 0.0;
  /// max(dynamics residual, bound violation) of the returned trajectory [rad, rad/s].
  double constraint_violation = std::numeric_limits<double>::quiet_NaN();
  /// The backend's own first-order residual: Ipopt's unscaled KKT error (max of dual
  /// infeasibility, constraint violation, complementarity); Ceres' projected gradient max-norm
  /// of its last iteration; NLopt: the common projected reduced gradient.
  double kkt_residual = std::numeric_limits<double>::quiet_NaN();
  /// Backend-independent ‖u − Π(u − ∇V(u))‖_∞ (TrackingProblem::ProjectedReducedGradient);
  /// NaN with position limits enforced.
  double reduced_gradient = std::numeric_limits<double>::quiet_NaN();
  /// The solution (q(0..N), u(0..N−1)); for failed solves, the last iterate if any.
  Trajectory solution;
  /// Co-states λ(1..N) (eq. 7) along the solution (index k−1), from the adjoint recursion.
  std::vector<Vector6d> costate;
  Multipliers multipliers;
  /// Solver log when the backend's Options asked for it.
  std::string log;

  bool converged() const { return IsConverged(status); }
  /// One line: backend, status, cost, iterations, time, residuals.
  std::string BriefReport() const;
  /// Several lines, including the backend message.
  std::string FullReport() const;
};

/// Fills cost, constraint_violation, reduced_gradient and costate of *summary from its
/// solution (shared by every backend so the numbers are comparable).
void FillCommonFields(const TrackingProblem& problem, Summary* summary);

}  // namespace lyapac::solvers
