#pragma once
/// Cross-check 2: the tracking problem in single-shooting form, V(u) over u(0..N−1), minimised by
/// NLopt with the gradient from the backward co-state recursion (eq. 7,
/// TrackingProblem::ReducedCostAndGradient). Joint speed limits are bounds on u; joint position
/// limits, which are linear in u (q(k) = q0 + T Σ_{j<k} u(j)), are linear inequality constraints
/// and need LD_SLSQP. Meant for small horizons (N ≲ 200): SLSQP is dense and L-BFGS needs many
/// evaluations.

#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "solvers/summary.h"
#include "solvers/tracking_problem.h"

namespace lyapac::solvers {

/// NLopt backend.
class NloptSolver {
 public:
  enum class Algorithm { kLbfgs, kSlsqp };

  struct Options {
    /// NLopt LD_LBFGS (bounds only) or LD_SLSQP (bounds and position-limit constraints).
    Algorithm algorithm = Algorithm::kLbfgs;
    /// NLopt ftol_rel. 1e-15: stop on a stalled decrease only at a few ulps of the cost.
    double ftol_rel = 1e-15;
    /// NLopt xtol_rel.
    double xtol_rel = 1e-12;
    /// NLopt maxeval (objective + gradient evaluations).
    int max_evaluations = 20000;
    /// NLopt maxtime [s].
    double max_time_s = 600.0;
    /// NLopt vector_storage (L-BFGS memory; 0: NLopt's heuristic).
    int vector_storage = 0;

    bool IsValid(std::string* why) const;
  };

  /// Throws std::invalid_argument when options are invalid.
  explicit NloptSolver(Options options);

  /// Solves from initial_guess (null: u ≡ 0, projected on the speed box). Throws
  /// std::invalid_argument for position limits with kLbfgs.
  Summary Solve(const TrackingProblem& problem, const Trajectory* initial_guess = nullptr) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

/// The names of Algorithm values (common/enum_names.h).
inline constexpr common::EnumName<NloptSolver::Algorithm> kNloptAlgorithmNames[] = {
    {NloptSolver::Algorithm::kLbfgs, "lbfgs"},
    {NloptSolver::Algorithm::kSlsqp, "slsqp"},
};
std::string_view ToString(NloptSolver::Algorithm a);
/// Inverse of ToString; throws std::invalid_argument naming the value.
NloptSolver::Algorithm NloptAlgorithmFromString(std::string_view name);

}  // namespace lyapac::solvers
