#pragma once
/// Structure-exploiting ground truth: a primal-dual interior-point method for TrackingProblem
/// whose Newton step is one Riccati sweep over the N stages (O(N) per iteration, 6×6 blocks).
///
/// Problem (tracking_problem.h). Variables u(0..N−1), q(1..N); q(0) fixed;
///   minimise  f = Σ_{k<N} ℓ_u(k, u(k)) + Σ_{k=1..N} ℓ_q(k, q(k))        (finite-horizon eq. 5)
///   s.t.      q(k+1) = q(k) + T u(k)                                     (plant, eq. 1)
///             −v ≤ u(k) ≤ v  (speed limits),  lo ≤ q(k) ≤ hi  (position limits, k ≥ 1)
/// with ℓ_u = ½ u_eᵀ R u_e, ℓ_q = ½ eᵀ W e (W = Q, or Q_f at k = N), e(k) = x_d(k) − f(q(k)).
///
/// Method (a feasible-interior primal-dual barrier method, Ipopt's monotone variant without
/// restoration, which this problem never needs). The dynamics are linear and kept exactly:
/// every iterate is the rollout of its controls, every step satisfies Δq(k+1) = Δq(k) + T Δu(k),
/// Δq(0) = 0. Every enforced bound b(x) ≥ 0 (s_l = x − lo, s_u = hi − x, componentwise) is kept
/// strictly positive and gets a multiplier z > 0. For a barrier parameter μ > 0 the method
/// applies Newton's method to the perturbed KKT conditions of
///   min φ_μ = f − μ Σ ln s,                                                          (R1)
/// i.e.  ∇f − z_l + z_u + (dynamics terms) = 0,  s ∘ z = μ.
/// Eliminating Δz = μ/s − z − (z/s) Δs from the linearised complementarity leaves an
/// equality-constrained LQ problem in (Δu, Δq):
///   min Σ_k ½ Δu(k)ᵀ A_k Δu(k) + a_kᵀ Δu(k) + Σ_{k≥1} ½ Δq(k)ᵀ B_k Δq(k) + b_kᵀ Δq(k)       (R2)
///   A_k = R + Σ_u(k) + δI,           a_k = ∇_u ℓ_u − μ/s_l + μ/s_u   (= ∇_u φ_μ)
///   B_k = ∇²ℓ_q(k) + Σ_q(k),         b_k = ∇_q ℓ_q − μ/s_l + μ/s_u   (= ∇_q φ_μ)
///   Σ = diag(z_l/s_l + z_u/s_u),
/// with the exact Hessian ∇²ℓ_q = JᵀWJ − Σ_a (We)_a ∂²f_a/∂q² (TrackingProblem::StateCost) and
/// δ ≥ 0 an inertia correction. Dynamic programming on (R2) with V_k(Δq) = ½ ΔqᵀP_kΔq + p_kᵀΔq:
///   P_N = B_N, p_N = b_N;  for k = N−1..0:
///   M_k = A_k + T² P_{k+1},  m_k = a_k + T p_{k+1}                                      (R3)
///   K_k = −T M_k⁻¹ P_{k+1},  d_k = −M_k⁻¹ m_k                                          (R4)
///   P_k = B_k + P_{k+1} − T² P_{k+1} M_k⁻¹ P_{k+1},  p_k = b_k + p_{k+1} + T P_{k+1} d_k  (R5)
/// (k ≥ 1), then forward Δu(k) = K_k Δq(k) + d_k, Δq(k+1) = Δq(k) + T Δu(k). The plant's structure
/// (A = I, B = T I) is what makes (R3)-(R5) this short: no Aᵀ P A products. They are evaluated
/// with the Cholesky factor M_k = L Lᵀ and its inverse L⁻¹ (a 6×6 triangular inverse) as
///   X = L⁻¹ P_{k+1},  K_k = −T L⁻ᵀ X,  d_k = −L⁻ᵀ (L⁻¹ m_k),  P_k = B_k + P_{k+1} − T² XᵀX   (R8)
/// (P_{k+1} M_k⁻¹ P_{k+1} = XᵀX), i.e. four fixed-size 6×6 products per stage that vectorise, in
/// place of column-by-column triangular solves. The sweep is a block
/// LDLᵀ factorisation of the reduced Hessian of (R2): that Hessian is positive definite exactly
/// when every M_k is, so a failed 6×6 Cholesky of some M_k (or a pivot lost to cancellation) is
/// the inertia test; δ is then raised (10⁻⁴, ×10 while failing the first time, ×8 after) and the
/// sweep repeated. The next iteration starts from δ_last/3 while that is ≥ 10⁻² λ_min(R) (one
/// sweep per iteration through an indefinite phase, where Ipopt's rule tries δ = 0 first and
/// costs three), else from δ = 0 (a small δ left in place slows the last Newton iterations to a
/// linear rate). δ goes on the control blocks only: in the reduced (controls-only) space δI on
/// every q(k) block is δ SᵀS with S the map u → q, whose norm grows like (T N)², so over long
/// horizons it damped whole-trajectory corrections and stalled the iteration; δI on the u blocks is
/// a uniform Levenberg–Marquardt term in control space. With positive definite (R2) the step is a
/// descent direction of φ_μ, since (R2)'s linear term is ∇φ_μ.
///
/// Globalisation: the step length α ≤ α_max (fraction to the boundary, s + αΔs ≥ (1 − τ)s,
/// τ = max(0.99, 1 − μ)) is backtracked (halving) until the Armijo condition
/// φ_μ(α) ≤ φ_μ(0) + 10⁻⁴ α ∇φ_μᵀΔ (plus 10 ulp of |φ_μ| for round-off) holds; the duals take
/// their own fraction-to-boundary step and are then kept within [μ/(10¹⁰ s), 10¹⁰ μ/s].
/// Barrier update (monotone): once E_μ ≤ κ_ε μ, μ ← max(tol/10, min(κ_μ μ, μ^θ_μ)).
///
/// Derivatives at the first trial point (R10). The line search's first trial, at α = α_max,
/// evaluates with φ_μ(x + α_max Δ) the gradients and exact Hessians there,
///   (g_u, g_q, ∇²ℓ_q)(x + α_max Δ),  f(x + α_max Δ),
/// in place of those of x (after the sweep and the forward pass nothing reads them). When that
/// trial is accepted, which is the common case, it is the next iterate x⁺ and the next
/// iteration's evaluation is skipped: one forward kinematics (sin/cos, frames, Jacobian) per
/// stage and iteration less. The numbers are the ones a separate evaluation at x⁺ computes (the
/// same calls at the same point, summed in the same order), so the iterates are unchanged; only
/// when the first trial is rejected are the derivatives evaluated again at the accepted point.
///
/// Corrector (R11). The linearised complementarity s Δz + z Δs = μ − s z behind (R2) drops the
/// product Δs Δz. After the predictor Δ_p (the step above, with its multiplier steps Δz_p), the
/// corrector keeps the predictor's product (Mehrotra's second-order term; the target μ itself is
/// not changed, so the barrier stays monotone and the line search stays on φ_μ):
///   s Δz + z Δs = t − s z,  t = μ − Δs_p ∘ Δz_p (componentwise, per bound),
/// i.e. Δz = t/s − z − (z/s) Δs. Eliminating Δz gives (R2) again with the same A_k, B_k (Σ = z/s
/// does not depend on the target) and μ replaced by t in the linear terms only,
///   a_k = ∇_u ℓ_u − t_l/s_l + t_u/s_u,  b_k = ∇_q ℓ_q − t_l/s_l + t_u/s_u,
/// so the factorisation of the predictor's sweep (L⁻¹ of M_k, K_k) is reused and only the
/// linear recursion of (R3)-(R5) is swept again:
///   m_k = a_k + T p_{k+1},  d_k = −L⁻ᵀ (L⁻¹ m_k),  p_k = b_k + p_{k+1} + K_kᵀ m_k          (R11)
/// (T P_{k+1} d_k = −T P_{k+1} M_k⁻¹ m_k = K_kᵀ m_k, M_k and P_{k+1} being symmetric), then the
/// forward pass. The corrector replaces the predictor when it is a descent direction of φ_μ
/// (∇φ_μᵀΔ < 0 with ∇φ_μ the uncorrected linear terms); fraction to the boundary, line search and
/// dual update then use its Δz. It is formed only when the sweep needed no inertia correction
/// (δ = 0): with δ > 0 the predictor is not a Newton step of the barrier problem, and correcting
/// it too measured one iteration more at N = 5000. Bounded paper problem, cold start, N = 250,
/// 1000, 5000: 17, 21, 27 iterations without it, 14, 18, 24 with it (14, 17, 22 with the
/// ×10 growth of δ above in place of Ipopt's ×100); the last two barrier levels (μ ≈ 2·10⁻⁶,
/// 3·10⁻⁹), 2-4 iterations each before, take 2-3 (N = 1000: 4, 4 → 2, 3; N = 5000: 2, 4 → 2, 2).
///
/// Multipliers and the KKT test. Stationarity in q(k) of L = f + Σ μ(k)ᵀ(q(k+1) − q(k) − T u(k))
/// − z_lᵀ s_l ... (summary.h sign convention) determines the dynamics multipliers by a backward
/// recursion, the co-state recursion (eq. 7) with the bound multipliers added:
///   μ(N−1) = −(∇ℓ_q(N) − z_l^q(N) + z_u^q(N)),  μ(k−1) = μ(k) − (∇ℓ_q(k) − z_l^q(k) + z_u^q(k))
///   (R6)
/// and leaves the control stationarity residual  r(k) = ∇ℓ_u(k) − T μ(k) − z_l^u(k) + z_u^u(k) (R7)
/// (at a stationary point μ(k) = −λ(k+1), (eq. 8) and (eq. 9)). E_μ = max(‖r‖_∞, ‖s ∘ z − μ‖_∞);
/// the solve reports kOptimal only when ‖r‖_∞ ≤ tol and ‖s ∘ z‖_∞ ≤ complementarity_tol with the
/// iterate strictly feasible (bound violation 0, dynamics residual at round-off);
/// Summary::kkt_residual = E_0 = max(‖r‖_∞, ‖s ∘ z‖_∞), unscaled. μ stops at
/// complementarity_tol/10. With no bound enforced, μ = 0 and the method is Newton's method with an
/// inertia correction and a line search on f.
///
/// Unconstrained fast path (Options::unconstrained_first, off by default). When the bounds are
/// not active at the solution sought, the barrier iterations only follow μ down to 0. With the
/// option on, the solve first runs the bound-free Newton method (μ = 0, z = 0) on f from the
/// same start, for at most unconstrained_first_iterations iterations. If it reaches ‖(R7)‖_∞ ≤
/// tol at a point that satisfies every enforced bound strictly (s > 0), that point with z = 0
/// satisfies all KKT conditions of the bounded problem, complementarity s ∘ z = 0 included,
///   ∇_u ℓ_u − T μ = 0 (R7 with z = 0),  s > 0,  z = 0,  s ∘ z = 0,                        (R9)
/// and is returned as kOptimal (iterations counts the Newton iterations). Otherwise (no
/// convergence, or a bound violated or touched) the interior point runs from the original start
/// as without the option, and iterations counts both phases. Both phases converge to a local
/// minimiser of the same nonconvex problem; Ipopt spot checks (verify) watch whether they agree.
/// A warm start with a positive bound multiplier comes from the interior point, i.e. from a
/// neighbouring problem whose bounds were active: the fast path is then skipped.
///
/// Allocation: the workspace (per stage u, q, gradients, Hessian, duals, gains, L⁻¹: about 2 KB) is
/// sized once for N; the iterations allocate nothing (a Solve with a reused Workspace and Summary
/// makes the same number of heap allocations whatever N and the iteration count: those of
/// writing the Summary; tests/solvers/riccati_alloc_test.cc).

#include <memory>
#include <string>
#include <vector>

#include "solvers/summary.h"
#include "solvers/tracking_problem.h"

namespace lyapac::solvers {

/// Riccati interior-point backend (see the file comment). Stateless apart from its options;
/// Solve may run concurrently from several threads, each with its own Workspace.
class RiccatiSolver {
 public:
  struct Options {
    /// Convergence tolerance on the stationarity residual ‖(R7)‖_∞ [cost units per rad/s].
    /// 1e-9 is about 10⁶ ulp of the gradient entries of the paper problems (O(10⁻¹..10¹)): well
    /// above round-off of the N-term co-state sums, and, the solution error being first order
    /// in the residual, tight enough for 1e-6 solution and 1e-8 cost agreement.
    double tol = 1e-9;
    /// Convergence tolerance on the complementarity max s·z [cost units]. Tighter than tol: at
    /// a degenerate bound (touched with multiplier 0, e.g. a position limit reached tangentially)
    /// the distance to the bound is O(√(s·z)), so 1e-12 keeps such errors near 1e-6 rad.
    double complementarity_tol = 1e-12;
    /// Iteration limit (each iteration: one derivative evaluation and one Riccati sweep).
    int max_iterations = 300;
    /// Wall-clock limit [s].
    double max_time_s = 3600.0;
    /// Initial barrier parameter of a cold start [cost units]; Ipopt's default 0.1.
    double mu_init = 0.1;
    /// Initial barrier parameter with a warm start (the start is then near a solution, so it
    /// is small; 1e-6 keeps the push off the bounds meaningful).
    double warm_start_mu_init = 1e-6;
    /// κ_μ and θ_μ of the monotone update μ ← min(κ_μ μ, μ^θ_μ) (Ipopt: 0.2, 1.5).
    double mu_linear_decrease = 0.2;
    double mu_superlinear_power = 1.5;
    /// κ_ε: the barrier problem counts as solved when E_μ ≤ κ_ε μ (Ipopt: 10).
    double barrier_tol_factor = 10.0;
    /// Distance of the start from each bound, as a fraction of the bound interval (speed: 2v,
    /// position: hi − lo), for a cold start and for a warm start. The dual start is μ/s.
    double bound_push = 1e-2;
    double warm_start_bound_push = 1e-6;
    /// Give up when the line search needs a step below this (a numerical failure; the problem
    /// has no infeasibility to restore, so no restoration phase).
    double min_step = 1e-14;
    /// Try the bound-free Newton method first (file comment, (R9)); used by the verify ground
    /// truth, where the speed limits are rarely active at the optimum.
    bool unconstrained_first = false;
    /// Iteration limit of that first phase (Newton converges quadratically near a minimiser:
    /// a phase that needs more is better left to the interior point).
    int unconstrained_first_iterations = 25;
    /// Record one line per iteration in Summary::log (allocates; off for timing).
    bool capture_log = false;

    /// Checks ranges; on failure writes "RiccatiSolver::Options.<field>: expected X, got Y".
    bool IsValid(std::string* why) const;
  };

  /// Per-stage storage (sized for the horizon by Solve, grown when a longer one comes);
  /// reuse one per thread across solves so that the iterations never allocate.
  class Workspace {
   public:
    Workspace();
    ~Workspace();
    Workspace(const Workspace&) = delete;
    Workspace& operator=(const Workspace&) = delete;
    /// The largest horizon N the storage holds without growing.
    int capacity() const;

   private:
    friend class RiccatiSolver;
    struct Impl;
    std::unique_ptr<Impl> impl_;
  };

  /// Throws std::invalid_argument when options are invalid.
  explicit RiccatiSolver(Options options);

  /// Solves from initial_guess (null: u ≡ 0), or from warm_start's solution and bound
  /// multipliers when warm_start is given and has this horizon (then warm_start_mu_init and
  /// warm_start_bound_push apply). The start is moved strictly inside the bounds (controls
  /// clipped, then limited joint by joint so the rollout keeps the push distance from the
  /// position limits). Never throws for solver outcomes: see Summary::status.
  Summary Solve(const TrackingProblem& problem, const Trajectory* initial_guess = nullptr,
                const Summary* warm_start = nullptr) const;

  /// As above into *summary with *workspace (grown when too small for N). Reusing both for one
  /// horizon makes the call's heap allocations independent of N and of the number of
  /// iterations. warm_start may alias summary. workspace and summary must not be null.
  void Solve(const TrackingProblem& problem, const Trajectory* initial_guess,
             const Summary* warm_start, Workspace* workspace, Summary* summary) const;

  const Options& options() const { return options_; }

 private:
  Options options_;
};

}  // namespace lyapac::solvers
