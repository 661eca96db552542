#pragma once
/// The Lyapunov candidate L_c(k) (eq. 16), its exact first difference ΔL_c(k) (eq. 17, eq. 18) on
/// the true one-step plant with the true critic update, the bound (eq. 21 = eq. 26), the
/// intermediate bound (eq. 25), the appendix expansion (eq. 24) and the UUB test (eq. 22).
///
/// A verification state is (q(k), e(k), reference time t_k, actor weights, critic weights):
/// x_d(k) = f(q(k)) + e(k), and the reference increments are those of the scenario's curve at
/// t_k, x_d(k+i) = x_d(k) + x_ref(t_k + iT) − x_ref(t_k) (G(k) exact differences, docs/design.md
/// "Notation"). One exact step runs the scenario's own ActorCriticController (actor, clamping,
/// critic and actor updates exactly as in a run), then q(k+1) = q(k) + T u(k) and x(k+1) =
/// f(q(k+1)) by forward kinematics (not the Euler output map of eq. 1); the controller's step k+1
/// at the updated weights gives e_c(k+1).

#include <cstdint>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "controller/actor_critic.h"
#include "controller/spec.h"
#include "controller/trajectory.h"
#include "lyapunov/bounds.h"
#include "lyapunov/constants.h"
#include "lyapunov/cost_to_go.h"
#include "solvers/ipopt_solver.h"
#include "solvers/riccati_solver.h"
#include "solvers/task_map.h"
#include "verify/constants.h"

namespace lyapac::verify {

/// Why an evaluation produced no ΔL_c.
enum class EvalFailure {
  kNone = 0,
  kHiddenSize,      ///< the state's networks do not have the scenario's h
  kControllerStep,  ///< a controller step returned a non-ok status (non-finite state/command)
  kUnreachable,     ///< ground_truth: the state's reference is not reachable by IK from q(k)
  kSolverJk,        ///< ground_truth: the solver did not converge on J(k)
  kSolverJk1,       ///< ground_truth: the solver did not converge on J(k+1)
  kInvalidProblem,  ///< ground_truth: the tracking problem at the state was rejected
  kNonFinite,       ///< ΔL_c or the bound came out non-finite
};
inline constexpr int kNumEvalFailures = 8;
/// Short key ("none", "hidden_size", "controller_step", "unreachable_ik", "solver_J_k",
/// "solver_J_k1", "invalid_problem", "non_finite").
std::string_view ToString(EvalFailure f);
/// One sentence for reports.
std::string_view Describe(EvalFailure f);

/// Options of the exact evaluation.
struct LyapunovOptions {
  lyapunov::CostToGo cost_to_go = lyapunov::CostToGo::kRollout;
  int horizon_steps = 100;  ///< N of kRollout and kGroundTruth (100 steps = 0.2 s at T = 2 ms)
  /// Stationarity tolerance of the kGroundTruth solves (GroundTruthCostToGo).
  double ground_truth_tol = 1e-10;
  /// Fraction of kGroundTruth states whose two solves are repeated by Ipopt (the reference
  /// backend) to record the relative cost difference (GroundTruthCostToGo). The states are
  /// chosen by a hash of the state, so the choice does not depend on threads or order; 0: none,
  /// 1: all. Cost (verify_benchmark BM_GroundTruthSweep, N = 100, 128 samples): one checked
  /// state among 77 solved raised the sweep's CPU time from 242 to 339 ms, i.e. an Ipopt pair
  /// costs about 30 Riccati pairs, so 1 % adds about 30 %.
  double ground_truth_spot_check_fraction = 0.01;
  /// Starts per problem of the kGroundTruth solves (GroundTruthCostToGo): 1, J(k) from u ≡ 0 and
  /// J(k+1) warm-started from J(k) shifted; 2 (default), also J(k) warm-started from the Bellman
  /// start (the applied command u(k), then J(k+1)'s solution) and, when that lowers J(k), J(k+1)
  /// from it shifted; 3, also both from the IK reference path chased at the speed limits
  /// (verify/multi_start.h's ik-path). The lowest converged cost of each problem is kept.
  int ground_truth_starts = 2;
  /// The registered controller whose ΔL_c is evaluated: one that learns ("ac", the paper's
  /// actor-critic with the scenario's critic law, by default).
  std::string controller = "ac";
  bool IsValid(std::string* why) const;
};

/// One verification state (see the file comment).
struct VerifyState {
  Vector6d q = Vector6d::Zero();  ///< q(k) [rad]
  Vector3d e = Vector3d::Zero();  ///< e(k) [m]
  double t_ref_s = 0.0;           ///< reference time of sample k [s]
  controller::Network actor, critic;
};

nlohmann::json ToJson(const VerifyState& s);
/// Throws std::invalid_argument naming a missing or malformed field.
VerifyState VerifyStateFromJson(const nlohmann::json& j);

/// Everything the exact evaluation produced.
struct LyapunovResult {
  // L_c (eq. 16) at k and k+1 and the pieces of ΔL_c (eq. 18), each computed as a difference
  // of like terms, so ΔL_c does not come from subtracting L_c(k+1) − L_c(k).
  double L_k = 0.0, L_k1 = 0.0;
  double J_k = 0.0, J_k1 = 0.0;  ///< cost-to-go estimate at k and k+1
  double dL = 0.0;               ///< ΔL_c(k) = dL_error + dL_critic + dL_cost
  double dL_error = 0.0;         ///< ‖e(k+1)‖² − ‖e(k)‖²
  double dL_critic = 0.0;  ///< Ξ/2 (‖e_c(k+1)‖² − ‖e_c(k)‖²) (tr(e_c Ξ e_cᵀ) = Ξ‖e_c‖²)
  double dL_cost = 0.0;  ///< 2Γ ΔJ(k)
  double bound21 = 0.0;  ///< right side of (eq. 21) at this state
  /// Diagnostic, not a claim of the paper: (eq. 21) re-derived with 2Γψ ≥ Γ(λ_min(Q)‖e‖² +
  /// λ_min(R)‖u_e‖²) instead of (eq. 25)'s 2Γ(‖Q‖‖e‖² + ‖R‖‖u_e‖²) (see Bound21Corrected).
  double bound21_corrected = 0.0;
  bool corrected_bound_holds = false;
  double margin = 0.0;       ///< dL − bound21 (> tolerance: (eq. 21) violated)
  double tolerance = 0.0;    ///< lyapunov::ComparisonTolerance(|L_k| + |L_k1| + |bound21|)
  bool bound_holds = false;  ///< dL ≤ bound21 + tolerance
  bool decreasing = false;   ///< dL < −tolerance
  bool outside_uub = false;  ///< ‖e‖ > r_e or ‖u_e‖ > r_ue (eq. 22)
  // The state's quantities.
  double e_norm = 0.0, ue_norm = 0.0, J_norm = 0.0, D_norm = 0.0;
  double G_minus_Gd_norm = 0.0;  ///< ‖G − G_d‖: 0 means the Lyapunov law cannot act
  double ec_norm = 0.0, ec_next_norm = 0.0, delta_ec_norm = 0.0;
  double psi = 0.0;
  /// Trace condition (eq. 27, consistent reading): Ξ e_cᵀΔe_c + 2(G − G_d)ᵀe(k+1) with Δe_c the
  /// change of λ̂(e(k)) the weight update actually realised and e(k+1) the prediction (eq. 3).
  double trace_residual = 0.0;
  double trace_scale = 0.0;  ///< |2(G − G_d)ᵀe(k+1)|, to judge the residual
  Vector3d e = Vector3d::Zero(), e_next = Vector3d::Zero(), e_next_predicted = Vector3d::Zero();
  Vector3d G = Vector3d::Zero(), G_minus_Gd = Vector3d::Zero();
  Vector6d u = Vector6d::Zero(), u_d = Vector6d::Zero();
  Vector6d e_c = Vector6d::Zero(), e_c_next = Vector6d::Zero(), delta_ec = Vector6d::Zero();
  Vector6d delta_ec_realized = Vector6d::Zero();
  Vector6d costate_target = Vector6d::Zero();  ///< λ(k) = −JᵀQe + λ̂(k+1) (eq. 13)
  Matrix36d J = Matrix36d::Zero();
  std::uint32_t critic_flags = 0;
  bool clamped = false;
  // kGroundTruth only: ψ̃(k), the ground-truth problem's stage cost at the applied command
  // (its u_d(0) may differ from the controller's u_d(k)), the Bellman slack
  // ΔJ + ψ̃(k) ≥ 0 (up to solver tolerance, see CostToGo::kGroundTruth), and the solver
  // iterations of the two solves.
  double psi_ground_truth = 0.0;
  double bellman_slack = 0.0;
  int solver_iterations = 0;
  /// Ipopt spot check of this state's solves (GroundTruthCostToGo::Result): the larger
  /// relative cost difference of J(k) and J(k+1), NaN when not checked or when Ipopt failed.
  bool ground_truth_spot_checked = false;
  double ground_truth_spot_rel_diff = std::numeric_limits<double>::quiet_NaN();
  bool ok = false;  ///< false if a controller step (or a ground-truth solve) failed
  EvalFailure failure = EvalFailure::kNone;  ///< why ok is false
};

/// The kGroundTruth estimate (see CostToGo::kGroundTruth): J(k) and J(k+1) at one state by the
/// lowest converged cost from `starts` starts each (LyapunovOptions::ground_truth_starts), by the
/// Riccati interior point (solvers/riccati_solver.h; it agrees with Ipopt to 1e-8 relative on
/// the solver test suite and runs tens of times faster), without its unconstrained fast path
/// (RiccatiSolver::Options::unconstrained_first, (R9)), which measured slower on sampled states
/// (their speed limits bind often). J(k) starts from u ≡ 0; J(k+1) is warm-started from J(k)'s
/// solution and bound multipliers shifted by one step (the last control and multipliers repeated).
/// Sampled states are not neighbours of one another (uniform or Halton samples in 10 dimensions),
/// so no solution is carried from one state to the next: that would make a state's result depend on
/// the order of evaluation. On a fraction of the states (spot_check_fraction, chosen by a hash of
/// (q, x_d, t_ref)) both problems are also solved by Ipopt and the relative cost difference is
/// reported. tol is the Riccati stationarity tolerance (and caps its complementarity tolerance).
/// Compute may be called from several threads; the solves run concurrently (the Ipopt spot checks
/// one at a time).
class GroundTruthCostToGo {
 public:
  struct Result {
    double J_k = 0.0, J_k1 = 0.0;
    double psi = 0.0;  ///< ψ̃(k): the problem's stage cost at the applied command
    int iterations = 0;
    EvalFailure failure = EvalFailure::kNone;  ///< why Compute returned false
    /// Ipopt spot check: done at this state; max over J(k), J(k+1) of |J_ipopt − J| / |J_ipopt|
    /// (NaN when not done or when an Ipopt solve did not converge).
    bool spot_checked = false;
    double spot_check_rel_diff = std::numeric_limits<double>::quiet_NaN();
    /// How many of J(k), J(k+1) a start beyond the first lowered (0..2, starts ≥ 2 only).
    int lowered_by_starts = 0;
  };
  /// Throws std::invalid_argument on horizon_steps < 1, tol ≤ 0, a spot-check fraction
  /// outside [0, 1] or starts outside 1..3 (LyapunovOptions::ground_truth_starts).
  GroundTruthCostToGo(const controller::RunSpec& run, int horizon_steps, double tol,
                      double spot_check_fraction = 0.0, int starts = 2);
  /// Whether Compute spot-checks the state (q, x_d, t_ref_s): a hash of the state's bits mapped
  /// to [0, 1) and compared with the fraction.
  bool SpotChecked(const Vector6d& q, const Vector3d& x_d, double t_ref_s) const;
  /// At q(k) with x_d(k) = x_d and the scenario's reference increments from t_ref_s (as in
  /// VerifyState), q(k+1) = q_next and the applied command u(k). False, with r->failure, when
  /// the IK path of the feed-forward or a solve fails.
  bool Compute(const Vector6d& q, const Vector3d& x_d, double t_ref_s, const Vector6d& q_next,
               const Vector6d& u, Result* r) const;

 private:
  controller::RunSpec run_;
  int horizon_steps_;
  std::unique_ptr<controller::Trajectory> reference_;
  std::shared_ptr<const solvers::TaskMap> task_map_;
  solvers::RiccatiSolver solver_;
  double spot_check_fraction_ = 0.0;
  int starts_ = 2;
};

/// Exact evaluation of ΔL_c at verification states for one scenario. Holds its own controller,
/// so use one evaluator per thread. Evaluate is deterministic: it depends on the state only.
class LyapunovEvaluator {
 public:
  /// Throws std::invalid_argument on invalid options, or if the scenario's feed-forward is
  /// reference_joint (its joint path is tied to the run's start, not to a sampled state).
  LyapunovEvaluator(const controller::RunSpec& run, const lyapunov::DesignConstants& constants,
                    const LyapunovOptions& options);

  void Evaluate(const VerifyState& state, LyapunovResult* result);

  const controller::RunSpec& run() const { return run_; }
  const lyapunov::DesignConstants& constants() const { return constants_; }
  const LyapunovOptions& options() const { return options_; }
  const controller::Trajectory& reference() const { return *reference_; }
  /// Forward kinematics position at q (for callers that build states).
  Vector3d Position(const Vector6d& q);

 private:
  controller::RunSpec run_;
  lyapunov::DesignConstants constants_;
  LyapunovOptions options_;
  std::unique_ptr<controller::KinematicController> base_;
  controller::KinematicController* ac_ = nullptr;
  std::unique_ptr<controller::Trajectory> reference_;
  ur::Ur10Data data_;
  std::unique_ptr<GroundTruthCostToGo> ground_truth_;  ///< kGroundTruth only
  Matrix6d R_inv_;
  double lambda_min_Q_ = 0.0, lambda_min_R_ = 0.0;
};

}  // namespace lyapac::verify
