#pragma once
/// Ground truth: the tracking problem solved by Ipopt (interior point, exact sparse Jacobian
/// and exact Hessian of the Lagrangian, MUMPS by default).
///
/// Multiple-shooting transcription: the variables are interleaved per step,
///   z = [u(0), q(1), u(1), q(2), …, u(N−1), q(N)]   (12 N variables),
/// the dynamics q(k+1) − q(k) − T u(k) = 0 are 6 N linear equality constraints, and joint
/// position / speed limits are Ipopt variable bounds. An error deadline adds one inequality
/// ½‖e(k)‖² ≤ ½r_dl² per step k ≥ k_dl (a row of six entries in q(k); its Hessian, weighted by
/// the row's multiplier, joins q(k)'s block, so the sparsity pattern is unchanged). The cost is
/// separable per variable block and the constraints couple only neighbouring blocks, so the Hessian
/// is block diagonal, the constraint Jacobian block bidiagonal and the KKT matrix banded with
/// bandwidth O(1): the factorisation cost per iteration grows linearly in N.

#include <map>
#include <string>

#include "solvers/summary.h"
#include "solvers/tracking_problem.h"

namespace lyapac::solvers {

/// Ipopt backend. Stateless apart from its options; Solve may be called repeatedly and from
/// several threads, but the calls run one at a time (Ipopt 3.11 with MUMPS is not thread-safe;
/// Summary::solve_time_s excludes the wait).
class IpoptSolver {
 public:
  struct Options {
    /// Ipopt "tol": convergence tolerance on the scaled NLP error. 1e-10 is well above round-off
    /// for costs O(1..1e3) and tight enough that the 1e-8 cross-checks are not limited by it.
    double tol = 1e-10;
    /// Ipopt "acceptable_tol" (reported as SolverStatus::kAcceptable when only this is met).
    double acceptable_tol = 1e-6;
    /// Ipopt "constr_viol_tol" [rad]: absolute dynamics / bound residual at convergence.
    double constr_viol_tol = 1e-10;
    /// Ipopt "max_iter".
    int max_iter = 1000;
    /// Ipopt "max_cpu_time" [s].
    double max_cpu_time_s = 3600.0;
    /// Ipopt "hessian_approximation": "exact" (our analytic Hessian) or "limited-memory".
    std::string hessian_approximation = "exact";
    /// Ipopt "linear_solver" ("mumps" is what Debian's Ipopt ships).
    std::string linear_solver = "mumps";
    /// Ipopt "mumps_pivot_order" (0 AMD, 2 AMF, 4 PORD, 6 QAMD, 7 automatic: Ipopt's default).
    /// MUMPS is most of Ipopt's time on these problems (print_timing_statistics: 89 %), and its
    /// fill-reducing ordering of the banded KKT matrix decides it. Measured with
    /// solvers_benchmark (CPU time, medians of 3-5 runs at N = 250, 1000; one run at 5000; load
    /// 8-17), AMD against the automatic choice: bounded paper problem −17 % (N = 250), −35 %
    /// (1000), −22 % (5000); unconstrained +22 % (250), −22 % (1000), −2 % (5000). AMF, PORD and
    /// QAMD were slower than AMD at N = 1000. README "Ground truth solvers" has the table.
    int mumps_pivot_order = 0;
    /// Ipopt "mu_strategy": "monotone" (Ipopt's default) or "adaptive".
    std::string mu_strategy = "monotone";
    /// Ipopt "print_level" of the console (0: silent).
    int print_level = 0;
    /// Capture Ipopt's output at print level 5 into Summary::log.
    bool capture_log = false;
    /// Start from the multipliers of a previous Summary (Ipopt "warm_start_init_point").
    bool warm_start = false;
    /// Ipopt "derivative_test": "none", "first-order", "second-order", "only-second-order".
    std::string derivative_test = "none";
    /// Ipopt "derivative_test_tol": relative error above which an entry is reported.
    double derivative_test_tol = 1e-4;
    /// Further options passed to Ipopt unchanged (applied last, so they override the above).
    std::map<std::string, std::string> string_options;
    std::map<std::string, double> numeric_options;
    std::map<std::string, int> integer_options;

    /// Checks ranges and names; on failure writes the reason to *why.
    bool IsValid(std::string* why) const;
  };

  /// Throws std::invalid_argument when options are invalid.
  explicit IpoptSolver(Options options);

  /// Solves from initial_guess (null: ZeroControlGuess, clipped into the bounds by Ipopt's
  /// bound push); warm_start (used only when Options::warm_start) supplies multipliers and the
  /// primal start. Never throws for solver outcomes: see Summary::status.
  Summary Solve(const TrackingProblem& problem, const Trajectory* initial_guess = nullptr,
                const Summary* warm_start = nullptr) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace lyapac::solvers
