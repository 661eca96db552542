#pragma once
/// The ground truth as the best optimum found from a fixed start set (docs/design.md "The
/// optimality gap and the ground truth", "Multi-start").
///
/// The tracking problem is non-convex: a 6-DoF arm on a 3-D task has a 3-D null space and up
/// to eight IK branches, so a local solver from one start returns one of several KKT points.
/// The ground truth is therefore the lowest cost among the converged solves from a start set
/// that does not depend on which controllers the user asks about or on the thread count:
///   - `zero`: u ≡ 0;
///   - `ik-path`: the IK reference joint path q_r (solvers/ground_truth.h) chased from q(0) at
///     the speed limits, u(k) = clip((q_r(k+1) − q(k))/T);
///   - `ik-branch:<signs>`: the same chase of each other closed-form IK branch of the tool pose
///     along q_r (ur/ik.h; the gap builds them, verify/optimality_gap.cc BranchPaths);
///   - `controller:<name>`: every registered controller's closed-loop run (not only the listed
///     ones), its controls clipped into the speed box and rolled out;
///   - `perturbed:<i>`: seeded smooth perturbations of the deterministic starts (base i mod their
///     count): per joint, three sinusoids of random frequency (0.05–1 Hz), phase and amplitude
///     (together ≤ perturbation_fraction of the joint's speed limit), clipped and rolled out;
///   - `continuation`: the problem cut to N/4 solved from zero, extended by chasing q_r, N/2
///     solved from that, extended, then N.
/// Each start's guess depends only on the problem, the options' seed and its index, and the
/// solves are independent, so the result is the same on any number of threads. The best known
/// optimum is the lowest cluster of converged solves, represented by its first start's
/// solution (cluster members differ by solver tolerance). It is a local optimum of a
/// non-convex problem: the lowest lyapac found, not a proof of global optimality.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "solvers/summary.h"
#include "solvers/tracking_problem.h"
#include "ur/types.h"

namespace lyapac::verify {

struct MultiStartOptions {
  /// Seeded smooth perturbations added to the deterministic starts (≥ 0).
  int perturbed_starts = 8;
  /// Seed of the perturbations (the scenario's seed unless the caller overrides it).
  std::uint64_t seed = 1;
  /// Amplitude bound of a perturbation as a fraction of each joint's speed limit, in (0, 1].
  double perturbation_fraction = 0.25;
  /// Add the horizon-continuation start.
  bool continuation = true;
  /// Worker threads (0: the hardware's count). Does not change the result.
  int threads = 0;
  /// Two converged solves are the same local optimum when their costs agree to this relative
  /// tolerance and their joint trajectories to cluster_q_tol_rad (max over k and joints).
  double cluster_cost_rel_tol = 1e-7;
  double cluster_q_tol_rad = 1e-3;

  /// On failure writes "<field>: expected X, got Y".
  bool IsValid(std::string* why) const;
};

/// A start: its name and its guess (a rollout: q(0) = the problem's q0), or why it could not be
/// built (a controller that failed on the scenario) with an empty guess.
struct NamedStart {
  std::string name;
  solvers::Trajectory guess;
  std::string failure;
};

/// What one start's solve gave.
struct StartOutcome {
  std::string name;
  solvers::SolverStatus status = solvers::SolverStatus::kFailed;
  bool converged = false;
  double cost = 0.0;
  /// Cost of the start's own guess (NaN when it could not be built).
  double start_cost = 0.0;
  int iterations = 0;
  double solve_time_s = 0.0;
  /// Index into MultiStartResult::optima (−1 when not converged).
  int optimum = -1;
  /// Why the start was not solved or the solve threw (empty otherwise).
  std::string failure;
};

/// One distinct local optimum (a cluster of converged solves).
struct LocalOptimum {
  double cost = 0.0;
  int count = 0;
  /// The first start (in start order) that reached it.
  std::string first_start;
  int first_start_index = -1;
  /// ‖e(N)‖ [m], and the arm's configuration q(N) [rad] with its IK branch label (empty when no
  /// labeller was given).
  double final_error_m = 0.0;
  Vector6d q_final = Vector6d::Zero();
  std::string branch;
};

struct MultiStartResult {
  std::vector<StartOutcome> starts;
  int converged = 0;
  /// Ascending cost; optima[0] is the best known optimum.
  std::vector<LocalOptimum> optima;
  /// Index into starts of the best known optimum: the first start (in start order) that reached
  /// optima[0] (−1: none converged).
  int best = -1;
  /// The best start's full summary (solution included); when none converged, the lowest-cost
  /// unconverged one, so that callers can still report what was found.
  solvers::Summary best_summary;
  int threads = 1;
  /// The options it ran with (seed included).
  MultiStartOptions options;
};

/// Which starts one shard of a multi-start solves: those whose index i (in the order of
/// MultiStartNames, the continuation last) has i mod count == index. Round robin rather than
/// contiguous blocks, so that every shard gets a share of each kind of start (the continuation
/// costs three solves, the controller runs start far from the optimum). {0, 1}: every start.
struct StartShard {
  int index = 0;
  int count = 1;
  bool Contains(int start_index) const { return start_index % count == index; }
  /// On failure writes "shard: expected 0 <= i < M, got i/M".
  bool IsValid(std::string* why) const;
};

/// One start's solve: its index in the start order, its outcome (optimum −1: not yet
/// clustered) and the backend's summary (solution included; default for a start that was not
/// solved). What a shard computes and a merge concludes from.
struct SolvedStart {
  int index = -1;
  StartOutcome outcome;
  solvers::Summary summary;
};

/// The solves of a shard, ascending index, and the worker threads used.
struct StartSolves {
  std::vector<SolvedStart> solved;
  int threads = 1;
};

/// Solves `problem` from `start` (the problem may be a cut of the caller's, see continuation).
using StartSolver = std::function<solvers::Summary(const solvers::TrackingProblem& problem,
                                                   const solvers::Trajectory& start)>;

/// u(k) = clip((path(k+1) − q(k))/T) rolled out from q0: the path chased at the speed limits
/// (clipping only when the problem enforces them). path has N + 1 samples.
solvers::Trajectory ChasePath(const solvers::TrackingProblem& problem,
                              const std::vector<Vector6d>& path);

/// The start set of the file comment in its documented order: zero, ik-path, the branch paths
/// (name, path of N + 1 samples), the controller runs (each already a start), then
/// options.perturbed_starts perturbations. Continuation is not a guess and is added by
/// SolveMultiStart. Throws std::invalid_argument on bad options or a path of the wrong length.
std::vector<NamedStart> BuildStarts(
    const solvers::TrackingProblem& problem, const std::vector<Vector6d>& reference_path,
    const std::vector<std::pair<std::string, std::vector<Vector6d>>>& branch_paths,
    const std::vector<NamedStart>& controller_runs, const MultiStartOptions& options);

/// The names of every start SolveMultiStart solves, in order: the starts' names, then
/// "continuation" when options.continuation and the horizon has at least 8 steps.
std::vector<std::string> MultiStartNames(const std::vector<NamedStart>& starts, int horizon,
                                         const MultiStartOptions& options);

/// Solves the starts of `shard` (MultiStartNames order; in parallel when `parallel`, the solver
/// must then be safe to call from several threads). A start's result depends only on the
/// problem, the start and the solver, not on the shard or the thread count. Throws
/// std::invalid_argument on bad options, a bad shard or a reference path of the wrong length.
StartSolves SolveStarts(const solvers::TrackingProblem& problem,
                        const std::vector<Vector6d>& reference_path,
                        const std::vector<NamedStart>& starts, const StartSolver& solve,
                        bool parallel, const MultiStartOptions& options, StartShard shard = {});

/// Clusters the converged solutions of `solved` (every start once, solved[i].index == i) and
/// picks the best: the conclusion SolveMultiStart draws, shared with the merge of shards.
/// `threads` is recorded as MultiStartResult::threads; `branch_of` as in SolveMultiStart.
/// Throws std::invalid_argument when an index is missing or out of order.
MultiStartResult ConcludeMultiStart(
    const solvers::TrackingProblem& problem, std::vector<SolvedStart> solved, int threads,
    const MultiStartOptions& options,
    const std::function<std::string(const Vector6d&)>& branch_of = {});

/// SolveStarts over every start, then ConcludeMultiStart: solves every start plus the
/// continuation, clusters the converged solutions and picks the best. `branch_of` (may be
/// empty) labels a configuration with its IK branch.
MultiStartResult SolveMultiStart(const solvers::TrackingProblem& problem,
                                 const std::vector<Vector6d>& reference_path,
                                 const std::vector<NamedStart>& starts, const StartSolver& solve,
                                 bool parallel, const MultiStartOptions& options,
                                 const std::function<std::string(const Vector6d&)>& branch_of = {});

}  // namespace lyapac::verify
