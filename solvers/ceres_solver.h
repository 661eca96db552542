#pragma once
/// Cross-check 1: the tracking problem as a nonlinear least-squares problem for Ceres
/// (Levenberg–Marquardt, analytic Jacobians). Residuals are W^{1/2} e(k) (W = Q, or Q_f at k = N)
/// and R^{1/2} u_e(k), so Ceres' ½ Σ ‖r‖² plus the constant ½ e(0)ᵀQe(0) is exactly the cost.
///
/// Two parameterisations of the same problem:
///  - kControls: parameter blocks u(0..N−1) (single shooting, q(k) = q0 + T Σ_{j<k} u(j)); joint
///    speed limits are parameter bounds. The Jacobian of e(k) involves all u(j < k): dense
///    lower-triangular, O(N²) — for small and medium horizons.
///  - kStates: parameter blocks q(1..N) with u(k) = (q(k+1) − q(k))/T eliminated exactly (the
///    plant is linear and invertible in u); joint position limits are parameter bounds; the
///    Jacobian is block bidiagonal, so each iteration is O(N) — for long horizons.
/// Gauss-Newton curvature omits the Σ (We)_a ∂²f_a term, so Ceres is independent of the exact
/// Hessian Ipopt uses: agreement of the two checks the derivation as well as the solvers.

#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "solvers/summary.h"
#include "solvers/tracking_problem.h"

namespace lyapac::solvers {

/// Ceres backend.
class CeresSolver {
 public:
  enum class Parameterization { kControls, kStates };

  struct Options {
    /// See the file comment. kStates rejects problems with speed limits, kControls problems
    /// with position limits (std::invalid_argument from Solve).
    Parameterization parameterization = Parameterization::kStates;
    /// Ceres max_num_iterations.
    int max_iterations = 500;
    /// Ceres function_tolerance (relative cost decrease). 1e-15 is a few ulps of the cost: the
    /// stopping test is then the gradient one below, not a stalled decrease.
    double function_tolerance = 1e-15;
    /// Ceres gradient_tolerance on ‖x − Π(x − g)‖_∞ [cost units per rad].
    double gradient_tolerance = 1e-12;
    /// Ceres parameter_tolerance (relative step size).
    double parameter_tolerance = 1e-14;
    /// Ceres reports CONVERGENCE also when the step or the cost decrease merely stalls (with
    /// bounds, its projected trust-region steps stall at active bounds). Such a stop counts as
    /// kOptimal only if the projected gradient max-norm of the last iterate is at most this
    /// [cost units per rad]; otherwise it is kNumericalFailure ("stalled"). 1e-6 is 1e-6
    /// relative for costs of order one and two orders above what converged solves reach.
    double stall_gradient_tolerance = 1e-6;
    /// Ceres max_solver_time_in_seconds.
    double max_time_s = 3600.0;
    /// Ceres linear solver by name ("SPARSE_NORMAL_CHOLESKY", "DENSE_QR", ...).
    std::string linear_solver = "SPARSE_NORMAL_CHOLESKY";
    /// Threads for Jacobian evaluation and linear algebra.
    int num_threads = 1;
    /// Ceres minimizer_progress_to_stdout.
    bool verbose = false;

    bool IsValid(std::string* why) const;
  };

  /// Throws std::invalid_argument when options are invalid.
  explicit CeresSolver(Options options);

  /// Solves from initial_guess (null: ZeroControlGuess). Throws std::invalid_argument when the
  /// problem's bounds do not fit the parameterisation; solver outcomes go to Summary::status.
  Summary Solve(const TrackingProblem& problem, const Trajectory* initial_guess = nullptr) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

/// The names of Parameterization values (common/enum_names.h).
inline constexpr common::EnumName<CeresSolver::Parameterization> kCeresParameterizationNames[] = {
    {CeresSolver::Parameterization::kControls, "controls"},
    {CeresSolver::Parameterization::kStates, "states"},
};
std::string_view ToString(CeresSolver::Parameterization p);
/// Inverse of ToString; throws std::invalid_argument naming the value.
CeresSolver::Parameterization CeresParameterizationFromString(std::string_view name);

}  // namespace lyapac::solvers
