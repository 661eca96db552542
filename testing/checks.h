#pragma once
/// The checks behind the GoogleTest matchers of the lyapac::testing library (namespace
/// lyapac::bounds) (testing/matchers.h), usable on their
/// own: each takes a small, overridable budget, is deterministic for its seed, and returns its
/// numbers and, on failure, the worst state found, written as a replayable JSON file.
///
/// A controller is given as a factory (the controller is stepped, so it cannot be a const
/// reference); each state is evaluated on the controller after Reset(), so a learning
/// controller is judged at its initial weights.

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "controller/controller.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "solvers/ipopt_solver.h"
#include "solvers/summary.h"
#include "solvers/tracking_problem.h"

namespace lyapac::bounds {

/// Builds the controller under test (a fresh one, or the same one: it is Reset() before use).
using ControllerFactory = std::function<std::unique_ptr<controller::KinematicController>()>;

/// Where counterexample files go: $LYAPAC_COUNTEREXAMPLE_DIR when set, else
/// <temp>/lyapac_counterexamples. Created when missing.
std::string DefaultCounterexampleDir();
/// `dir`/`stem`.json written atomically (temporary file + rename); the stem is made of the
/// running GoogleTest test's suite and name (when there is one) and `check`, with characters
/// other than [A-Za-z0-9_.-] replaced by '_'. Returns the path. Throws std::runtime_error when
/// the file cannot be written.
std::string WriteCounterexampleFile(const std::string& dir, const std::string& check,
                                    const nlohmann::json& content);

// ---- One-step Lyapunov decrease ------------------------------------------------------------

/// The states DecreasesLyapunovOn draws: q uniform in the joint box, e(k) uniform in direction
/// with ‖e‖ uniform in [error_min_m, error_max_m], the reference step G(k) = x_ref(t + T) −
/// x_ref(t) of `reference` at t uniform in [0, duration_s), x_d(k) = f(q) + e(k).
struct LyapunovRegion {
  Vector6d q_min_rad = Vector6d::Zero();  ///< joint box, lower [rad]
  Vector6d q_max_rad = Vector6d::Zero();  ///< joint box, upper [rad]
  double error_min_m = 0.01;  ///< r [m], > 0: V must decrease for ‖e‖ ≥ r (a UUB ball inside)
  double error_max_m = 0.05;  ///< E [m], ≥ r
  controller::TrajectoryOptions reference;  ///< the curve G(k) comes from (the paper's ellipse)
  double duration_s = 20.0;                 ///< t ∈ [0, duration_s) [s], > 0
  /// The box q ± half_width_rad around q (e.g. a scenario's q0), the other fields as given.
  static LyapunovRegion AroundJoints(const Vector6d& q, double half_width_rad);
  /// Names the first invalid field ("expected X, got Y") in *why.
  bool IsValid(std::string* why) const;
};

/// Budget and output of the decrease check.
struct LyapunovDecreaseOptions {
  std::int64_t samples = 2000;     ///< states drawn; one controller step each (ms per thousand)
  std::uint64_t seed = 1;          ///< fixes every draw
  std::string counterexample_dir;  ///< "" → DefaultCounterexampleDir()
  bool IsValid(std::string* why) const;
};

/// One evaluated state: V(e) = ½ eᵀQe with the controller's Q (eq. 5), the controller's command
/// u from Step(0, q, x_d, x_d + G) after Reset(), and the true plant q(k+1) = q + T u (eq. 1),
/// e(k+1) = x_d + G − f(q(k+1)) by forward kinematics.
struct DecreaseState {
  std::int64_t index = -1;  ///< draw index
  Vector6d q = Vector6d::Zero();
  Vector3d e = Vector3d::Zero(), e_next = Vector3d::Zero();
  Vector3d x_d = Vector3d::Zero(), x_d_next = Vector3d::Zero();
  double t_s = 0.0;
  Vector6d u = Vector6d::Zero();
  double V = 0.0, dV = 0.0, ratio = 0.0;  ///< ratio = ΔV / V
  controller::StepStatus status = controller::StepStatus::kOk;
};

struct LyapunovDecreaseResult {
  std::string controller;
  std::int64_t evaluated = 0;
  std::int64_t violations = 0;  ///< ΔV ≥ 0, or a step that did not return kOk
  double max_ratio = 0.0;       ///< max ΔV / V over the states (< 0: V decreases everywhere)
  DecreaseState worst;          ///< the state with max ΔV / V (a failed step counts first)
  double sample_time_s = 0.0;
  Matrix3d Q = Matrix3d::Zero();
  LyapunovRegion region;
  std::string counterexample_file;  ///< written when violations > 0
  bool holds() const { return evaluated > 0 && violations == 0; }
  /// The numbers in a few lines (what the matcher prints).
  std::string Describe() const;
};

/// Runs the decrease check. Throws std::invalid_argument naming the field on invalid region or
/// options (or when the factory returns null).
LyapunovDecreaseResult CheckLyapunovDecrease(const ControllerFactory& make,
                                             const LyapunovRegion& region,
                                             const LyapunovDecreaseOptions& options);
/// Re-evaluates a counterexample file of CheckLyapunovDecrease (or of StaysInsideUubBall, whose
/// file has the same state keys) on `controller` (after Reset()). Throws std::invalid_argument
/// naming a missing field.
DecreaseState ReplayLyapunovDecrease(const std::string& file,
                                     controller::KinematicController* controller);

// ---- Ultimate boundedness of a run ---------------------------------------------------------

/// Whether a run's error enters the ball ‖e‖ ≤ r and stays (the UUB claim of (eq. 22)).
struct UubBallResult {
  double radius_m = 0.0;
  int steps = 0;
  int entry_step = -1;        ///< first step with ‖e‖ ≤ r (−1: never)
  int exits_after_entry = 0;  ///< steps after the entry with ‖e‖ > r
  int worst_step = -1;        ///< after the entry: max ‖e‖; never entered: min ‖e‖
  double worst_e_norm_m = 0.0;
  controller::StepRecord worst;  ///< that step
  std::string counterexample_file;
  bool holds() const { return entry_step >= 0 && exits_after_entry == 0; }
  std::string Describe() const;
};
/// Judges the logged steps; writes the worst step (q, x_d, x_d(k+1), e, u) as a state file when
/// the claim fails ("" dir: DefaultCounterexampleDir()). Throws std::invalid_argument when r ≤ 0
/// or there are no steps.
UubBallResult CheckUubBall(const std::vector<controller::StepRecord>& steps, double radius_m,
                           const std::string& counterexample_dir = "");

// ---- First-order optimality of a tracking-problem solution --------------------------------

struct KktResult {
  double tol = 0.0;
  double dynamics_residual = 0.0;  ///< max ‖q(k+1) − q(k) − T u(k)‖_∞ [rad] (eq. 1)
  double bound_violation = 0.0;    ///< [rad or rad/s]
  double stationarity = 0.0;  ///< ‖u − Π(u − ∇V(u))‖_∞, or the backend's KKT residual
  std::string stationarity_source;  ///< "projected reduced gradient" or "backend KKT residual"
  int worst_step = -1;              ///< step k of the largest stationarity entry
  int worst_joint = -1;
  Vector6d worst_u = Vector6d::Zero(), worst_gradient = Vector6d::Zero();
  std::string counterexample_file;
  std::string why_not;  ///< when the point cannot be judged (position limits, no multipliers)
  bool holds() const {
    return why_not.empty() && dynamics_residual <= tol && bound_violation <= tol &&
           stationarity <= tol;
  }
  std::string Describe() const;
};
/// Checks a trajectory against `problem` with the backend-independent projected reduced
/// gradient (TrackingProblem::ProjectedReducedGradient, co-states of (eq. 7)). With position
/// limits enforced that measure needs multipliers: `backend_kkt_residual` (a Summary's
/// kkt_residual; NaN when there is none) is used instead, or the point is not judged.
KktResult CheckKkt(const solvers::TrackingProblem& problem, const solvers::Trajectory& trajectory,
                   double tol, double backend_kkt_residual, const std::string& counterexample_dir);
/// Reads the trajectory of a KKT counterexample file (q and u arrays).
solvers::Trajectory ReadTrajectoryFile(const std::string& file);

// ---- Optimality gap ------------------------------------------------------------------------

/// The horizon the gap is taken over: the scenario's model, q(0), reference, T, Q, R and
/// feed-forward rule, N = round(horizon_s / T) steps (verify/optimality_gap.h's problem).
struct GapHorizon {
  scenarios::Scenario scenario;
  double horizon_s = 0.5;  ///< a short horizon keeps the Ipopt solve under a second
};
struct GapCheckOptions {
  bool enforce_position_limits = true;
  solvers::IpoptSolver::Options ipopt;  ///< budgets (max_iter, tol) overridable
  std::string counterexample_dir;
};
struct GapCheckResult {
  std::string controller;
  int horizon_steps = 0;
  double sample_time_s = 0.0;
  double cost = 0.0, optimum_cost = 0.0, relative_gap = 0.0;
  solvers::SolverStatus optimum_status = solvers::SolverStatus::kFailed;
  int optimum_iterations = 0;
  double threshold = 0.0;
  int worst_step = -1;  ///< the step whose stage cost exceeds the optimum's the most
  double worst_excess = 0.0;
  Vector6d worst_q = Vector6d::Zero();
  Vector3d worst_e = Vector3d::Zero();
  std::string counterexample_file;
  bool holds() const { return solvers::IsConverged(optimum_status) && relative_gap < threshold; }
  std::string Describe() const;
};
/// Simulates the controller over the horizon, scores it with the ground-truth cost and compares
/// with the Ipopt optimum warm-started from its trajectory. Throws std::invalid_argument on an
/// invalid horizon or threshold.
GapCheckResult CheckOptimalityGap(const ControllerFactory& make, double threshold,
                                  const GapHorizon& horizon, const GapCheckOptions& options);

}  // namespace lyapac::bounds

// Deprecated: the namespace was lyapac::testing, which `using namespace lyapac;` makes ambiguous
// with GoogleTest's ::testing. Write lyapac::bounds; the alias goes in a later release. Define
// LYAPAC_NO_DEPRECATED_TESTING_NAMESPACE before the first lyapac include to drop it now (then
// `using namespace lyapac;` and `testing::` mean GoogleTest's). C++ has no [[deprecated]] on a
// namespace alias, so the compiler cannot warn about uses.
#ifndef LYAPAC_NO_DEPRECATED_TESTING_NAMESPACE
namespace lyapac {
namespace testing = bounds;
}  // namespace lyapac
#endif
