#pragma once
/// The Lyapunov candidate L_c(k) (eq. 16), its exact first difference ΔL_c(k) (eq. 17, eq. 18) on
/// the true one-step plant with the true critic update, the bound (eq. 21 = eq. 26), the
/// intermediate bound (eq. 25), the appendix expansion (eq. 24) and the UUB test (eq. 22).
///
/// A verification state is (q(k), e(k), reference time t_k, actor weights, critic weights):
/// x_d(k) = f(q(k)) + e(k), and the reference increments are those of the scenario's curve at
/// t_k, x_d(k+i) = x_d(k) + x_ref(t_k + iT) − x_ref(t_k) (G(k) exact differences, DESIGN.md).
/// One exact step runs the scenario's own ActorCriticController (actor, clamping, critic and
/// actor updates exactly as in a run), then q(k+1) = q(k) + T u(k) and x(k+1) = f(q(k+1)) by
/// forward kinematics (not the Euler output map of eq. 1); the controller's step k+1 at the
/// updated weights gives e_c(k+1).

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "controller/actor_critic.h"
#include "controller/trajectory.h"
#include "scenarios/scenario.h"
#include "solvers/ipopt_solver.h"
#include "solvers/task_map.h"
#include "verify/constants.h"

namespace lyapac::verify {

/// Which estimate replaces the infinite-horizon cost J(k) (eq. 5) in L_c (eq. 16).
enum class CostToGo {
  /// J_N(k) = Σ_{i=k}^{k+N−1} ψ(i) along a rollout of the scenario's own AC controller (learning
  /// included) from the state, N = horizon_steps; then ΔJ = ψ(k+N) − ψ(k).
  kRollout,
  /// The critic's own estimate: λ̂ ≈ ∂J/∂q (eq. 7), so J(k+1) − J(k) ≈ ½(λ̂(k) + λ̂'(k+1))ᵀ
  /// (q(k+1) − q(k)) (trapezoid, λ̂' at the updated weights); J(k) := 0 (a common constant).
  kCritic,
  /// The identity the appendix uses, J(k) = ψ(k) + J(k+1) (eq. 6), i.e. ΔJ = −ψ(k) exactly;
  /// J(k+1) := 0 (a common constant).
  kBellman,
  /// The finite-horizon optimal cost-to-go from the ground truth (solvers/, Ipopt):
  /// J(k) = V_N(q(k)) and J(k+1) = V_N(q(k+1)), the minimum of Σ_{i<N} ψ over N steps of the
  /// plant (eq. 1) from the state, N = horizon_steps, joint speed limits enforced when the
  /// scenario limits speeds, no position limits (the verified closed loop has none). Both
  /// problems track the state's shifted reference and share one feed-forward sequence: u_d of
  /// the scenario's rule along one IK joint path q_r(0..N+1) from q(k) (solvers/ground_truth.h),
  /// J(k) on u_d(0..N−1) and J(k+1) on u_d(1..N), so that V_N(k) ≤ ψ̃(k) + V_N(k+1) holds for
  /// every command (ψ̃: ψ with u_d(0)). Two Ipopt solves per state: for small sweeps.
  kGroundTruth,
};
std::string_view ToString(CostToGo c);
CostToGo CostToGoFromString(std::string_view name);

/// Why an evaluation produced no ΔL_c.
enum class EvalFailure {
  kNone = 0,
  kHiddenSize,      ///< the state's networks do not have the scenario's h
  kControllerStep,  ///< a controller step returned a non-ok status (non-finite state/command)
  kUnreachable,     ///< ground_truth: the state's reference is not reachable by IK from q(k)
  kSolverJk,        ///< ground_truth: Ipopt did not converge on J(k)
  kSolverJk1,       ///< ground_truth: Ipopt did not converge on J(k+1)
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
  CostToGo cost_to_go = CostToGo::kRollout;
  int horizon_steps = 100;  ///< N of kRollout and kGroundTruth (100 steps = 0.2 s at T = 2 ms)
  /// Ipopt "tol" of the kGroundTruth solves (the ground truth's own default).
  double ground_truth_tol = 1e-10;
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

/// Rounding tolerance for comparisons of ΔL_c: L_c is a sum of a few non-negative terms of
/// size ≤ scale, each rounded to ~eps relative, so differences below 1e3·eps·scale are noise.
double ComparisonTolerance(double scale);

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
  double tolerance = 0.0;    ///< ComparisonTolerance(|L_k| + |L_k1| + |bound21|)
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
  // ΔJ + ψ̃(k) ≥ 0 (up to solver tolerance, see CostToGo::kGroundTruth), and Ipopt iterations
  // of the two solves.
  double psi_ground_truth = 0.0;
  double bellman_slack = 0.0;
  int solver_iterations = 0;
  bool ok = false;  ///< false if a controller step (or a ground-truth solve) failed
  EvalFailure failure = EvalFailure::kNone;  ///< why ok is false
};

/// Right side of (eq. 21) (identical to eq. 26): −2‖e‖²[Γ‖Q‖ − 2 − 2‖Q‖²‖D‖²‖J‖²]
/// + 4‖D‖²[φ_cM²σ_M² + ε_cM²] − 2Γ‖R‖‖u_e‖², with ‖J(k)‖, ‖D(k)‖ of the state.
/// As printed, the last term uses 2Γ‖R‖, although 2Γψ = Γ(eᵀQe + u_eᵀRu_e) supplies only
/// Γλ_min(R)‖u_e‖² (eq. 25 doubles it); lyapac evaluates the printed form — the claim under test.
double Bound21(const DesignConstants& c, double e_norm, double ue_norm, double J_norm,
               double D_norm);

/// (eq. 21) with the factor of (eq. 25)'s last term corrected: −2‖e‖²[Γλ_min(Q)/2 − 2 −
/// 2‖Q‖²‖D‖²‖J‖²] + 4‖D‖²[φ_cM²σ_M² + ε_cM²] − Γλ_min(R)‖u_e‖². Departs from the printed (eq. 21)
/// on purpose, to tell violations caused by that factor from the others.
double Bound21Corrected(const DesignConstants& c, double lambda_min_Q, double lambda_min_R,
                        double e_norm, double ue_norm, double J_norm, double D_norm);

/// Right side of (eq. 25): 2‖e‖²‖I + DJᵀQ‖² + 2‖D‖²‖W_cᵀσ + ε_c‖² − 2Γ(‖Q‖‖e‖² + ‖R‖‖u_e‖²),
/// with D = T² J R⁻¹ and ideal_costate = W_cᵀσ + ε_c. The printed "e(k)(1 + DJᵀQ)" is read as
/// (I_n + DJᵀQ)e(k) (the only product with matching dimensions).
double Bound25(const Matrix36d& J, const Matrix6d& R_inv, const Matrix3d& Q, double T,
               const Vector6d& ideal_costate, double e_norm, double ue_norm, double gamma,
               double norm_Q, double norm_R);

/// Right side of (eq. 24) before the trace term is set to zero:
/// ‖(I + DJᵀQ)e + D(W_cᵀσ + ε_c)‖² + [Ξ e_cᵀΔe_c + 2 e(k+1)ᵀ(G − G_d)] − 2Γψ(k).
/// (tr(Δe_c Ξ e_cᵀ) = Ξ e_cᵀΔe_c and tr(e(k+1)(G − G_d)ᵀ) = e(k+1)ᵀ(G − G_d) for vectors.)
double Expansion24(const Matrix36d& J, const Matrix6d& R_inv, const Matrix3d& Q, double T,
                   const Vector3d& e, const Vector6d& ideal_costate, double xi, const Vector6d& e_c,
                   const Vector6d& delta_ec, const Vector3d& e_next, const Vector3d& G_minus_Gd,
                   double gamma, double psi);

/// The kGroundTruth estimate (see CostToGo::kGroundTruth): J(k) and J(k+1) by Ipopt at one
/// state. Compute may be called from several threads (the solves themselves run one at a time,
/// see solvers::IpoptSolver).
class GroundTruthCostToGo {
 public:
  struct Result {
    double J_k = 0.0, J_k1 = 0.0;
    double psi = 0.0;  ///< ψ̃(k): the problem's stage cost at the applied command
    int iterations = 0;
    EvalFailure failure = EvalFailure::kNone;  ///< why Compute returned false
  };
  /// Throws std::invalid_argument on horizon_steps < 1 or tol ≤ 0.
  GroundTruthCostToGo(const scenarios::Scenario& scenario, int horizon_steps, double tol);
  /// At q(k) with x_d(k) = x_d and the scenario's reference increments from t_ref_s (as in
  /// VerifyState), q(k+1) = q_next and the applied command u(k). False, with r->failure, when
  /// the IK path of the feed-forward or a solve fails.
  bool Compute(const Vector6d& q, const Vector3d& x_d, double t_ref_s, const Vector6d& q_next,
               const Vector6d& u, Result* r) const;

 private:
  scenarios::Scenario scenario_;
  int horizon_steps_;
  std::unique_ptr<controller::Trajectory> reference_;
  std::shared_ptr<const solvers::TaskMap> task_map_;
  solvers::IpoptSolver ipopt_;
};

/// Exact evaluation of ΔL_c at verification states for one scenario. Holds its own controller,
/// so use one evaluator per thread. Evaluate is deterministic: it depends on the state only.
class LyapunovEvaluator {
 public:
  /// Throws std::invalid_argument on invalid options, or if the scenario's feed-forward is
  /// reference_joint (its joint path is tied to the run's start, not to a sampled state).
  LyapunovEvaluator(const scenarios::Scenario& scenario, const DesignConstants& constants,
                    const LyapunovOptions& options);

  void Evaluate(const VerifyState& state, LyapunovResult* result);

  const scenarios::Scenario& scenario() const { return scenario_; }
  const DesignConstants& constants() const { return constants_; }
  const LyapunovOptions& options() const { return options_; }
  const controller::Trajectory& reference() const { return *reference_; }
  /// Forward kinematics position at q (for callers that build states).
  Vector3d Position(const Vector6d& q);

 private:
  scenarios::Scenario scenario_;
  DesignConstants constants_;
  LyapunovOptions options_;
  std::unique_ptr<controller::KinematicController> base_;
  controller::ActorCriticController* ac_ = nullptr;
  std::unique_ptr<controller::Trajectory> reference_;
  ur10::Ur10Data data_;
  std::unique_ptr<GroundTruthCostToGo> ground_truth_;  ///< kGroundTruth only
  Matrix6d R_inv_;
  double lambda_min_Q_ = 0.0, lambda_min_R_ = 0.0;
};

/// ΔL_c (eq. 18) from its pieces, for callers that have them (the trajectory check).
double LyapunovValue(double e_sq, double ec_sq, double J, double gamma, double xi);

}  // namespace lyapac::verify
