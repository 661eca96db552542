#pragma once
/// The one-step Lyapunov filter of the verified controller `ac-certified` (docs/design.md "The
/// verified controller"). Not in the paper: the paper takes its guarantee from the critic law,
/// lyapac's verification shows that it does not, and this filter supplies it instead.
///
/// V(e) = ½ eᵀQe, Q = L Lᵀ (Cholesky), y = ‖Lᵀe‖ = √(2V). The linear model of (eq. 3) predicts
/// ê(k+1) = e + G − T J u; the true plant gives e(k+1) = ê(k+1) − ρ with the FK remainder
/// ρ = f(q + Tu) − f(q) − T J u, ‖ρ‖ ≤ ½ T² H ‖u‖² (Taylor with integral remainder; H bounds the
/// FK second derivative over all q, ur::FkSecondDerivativeBound). With
///   c = ½ T² H √λ_max(Q),  b = max(√(1 − α) y, y − δ, b_f),  β = b (1 − margin_rel) − margin_abs,
///   A = Lᵀ T J (3×6),  d = Lᵀ (e + G),
/// the filter solves
///   u = argmin ½ (u − û)ᵀ R (u − û)   s.t.  |u_j| ≤ q̇_max,j,
///       g(u) = ‖A u − d‖² + 2 c β ‖u‖² − β² ≤ 0.
/// Lemma: g(u) ≤ 0 implies ‖A u − d‖ + c‖u‖² ≤ β (with s = ‖Au − d‖ ≤ β,
/// c‖u‖² ≤ (β² − s²)/(2β) = (β − s)(β + s)/(2β) ≤ β − s). Hence for the true plant
/// ‖Lᵀ e(k+1)‖ ≤ ‖Au − d‖ + √λ_max ‖ρ‖ ≤ β ≤ b, i.e. V(e(k+1)) ≤ max((1 − α) V(e(k)), ½ b_f²):
/// outside the ball {V ≤ ½ b_f²} V decreases by the factor (1 − α), and the ball is invariant.
/// With a decrease cap δ > 0 (LyapunovFilterOptions::decrease_cap_m_s) the term y − δ joins
/// the max: at large y, where y − δ > √(1 − α) y, a step brings y down by δ instead of the
/// factor (the speed limits bound what one step can do), so a large α can be certified near
/// the ball and the time to 1 cm is linear far from it (lyapunov::CertifiedSteps).
/// b_f = √λ_min(Q) ρ_b (1 − 10⁻⁶), so ‖e‖ ≥ ρ_b implies V > ½ b_f² and the decrease is strict.
/// The quadratic form g (instead of the norm-plus-square constraint of docs/design.md) makes the
/// problem one convex quadratic constraint plus a box, solved exactly below.
/// The margins cover the floating-point evaluation of A, d and g (the errors of FK, J and the
/// 3×6 products are below 10⁻¹⁴ in these units; margin_abs = 10⁻¹³, margin_rel = 10⁻⁹).
///
/// The actuator (assume-guarantee): on an arm the joints move by T u + w, w the residual of what
/// the command path does (speedj's ramp, latency, tracking, noise, jitter), assumed |w_j| ≤ w̄
/// (LyapunovFilterConstants::residual_bound_rad, from the actuator model and the command's rate
/// limit; the robot loop's monitor checks it at every step); and the command is sent on a grid of
/// q (URScript's 6 decimals). β is reduced by the actuator margin m_w + m_q, and the filter's
/// output is rounded to the grid: the rounded command u_s has ‖Au_s − d‖ + c‖u_s‖² ≤ β + m_q
/// (‖u_s − u‖ ≤ δ = √6 q, ‖A‖ ≤ T√λ_max J̄, ‖u‖ ≤ U), and the true plant with w gives
/// ‖Lᵀe(k+1)‖ ≤ ‖Au_s − d‖ + c‖u_s‖² + m_w ≤ β + m_q + m_w = b(1 − margin_rel) − margin_abs ≤ b:
/// the decrease holds for the command as sent and for every w in W. The exact actuator has
/// m_w = m_q = 0 and sends the command as computed.
/// Behind speedj's ramp (an actuator with a > 0 and a rate limit a_c > 0: RampAware) the ramp
/// is part of the plant, not of W: speedj ramps all joints together from u(k−1) to u at a, so
/// the joints average v = u − (u − u(k−1)) τ/(2T), τ = ‖u − u(k−1)‖∞/a (ur::AverageSpeedOfRamp).
/// The filter solves the problem above for v, in the rate box u(k−1) ± ρ (ρ = a_c T ≤ aT/2) and
/// the limits less s_m, sends the command whose ramp averages v (ur::CommandForAverageSpeed,
/// then the grid), and evaluates g at the average of what it sends (LyapunovFilterResult::u_plant,
/// δ = 2√6 q in m_q: a rounding by q moves the average by ≤ 2q). The plant of the proof is then
/// q(k+1) = q(k) + T v + w, and W keeps only latency, tracking, noise and jitter; the monitor
/// differences the measured step against T u_plant. (Not in the paper: a robustness layer.)
/// Behind a latency of d periods (the command written at k acts in period k + d) the filter is
/// called on the predicted state: q̂ = q(k) + T Σ u_plant of the d commands in flight, ê =
/// x_d(k+d) − f(q̂), Ĝ = x_d(k+d+1) − x_d(k+d), J(q̂); the joints reach q̂ + w₁ (‖w₁‖ ≤ √6 d w̄),
/// then move by T u + w₂. With both residuals in m_w and m_p for y(k+d) ≥ ŷ − √λ_max J̄‖w₁‖ in
/// the margin, g ≤ 0 at (q̂, ê, Ĝ) gives V(e(k+d+1)) ≤ max((1 − α) V(e(k+d)), ½ b_f²) on the
/// measured errors. The certified region must hold the predicted state; the monitor checks it.
///
/// Solution (exact, allocation-free): (1) û itself when it is inside the box and g(û) ≤ 0;
/// (2) else the box projection u₀ = argmin_box ½(u − û)ᵀR(u − û) when g(u₀) ≤ 0; (3) else the
/// phase-I point u_∞ = argmin_box g(u): g(u_∞) > 0 means no command meets the constraint
/// (flag kFilterInfeasible) and u_∞ is sent, the best decrease of the bound the limits allow;
/// (4) else the constraint is active: u(μ) = argmin_box ½(u − û)ᵀR(u − û) + ½μ(g(u) + β²) is
/// a box QP for each μ ≥ 0, φ(μ) = g(u(μ)) is non-increasing, and a safeguarded root search on
/// μ ends at a bracket [μ_lo, μ_hi] with φ(μ_hi) ≤ 0 < φ(μ_lo) and relative width 10⁻¹³: the
/// filter returns u(μ_hi), feasible by construction. Every box QP is solved exactly by a primal
/// active-set method on fixed-size (6×6) storage.

#include <cstdint>
#include <string>

#include "ur/actuator.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::controller {

/// The singularity barrier (issue 27, item 3; docs/studies/issue-27-barrier §2). Not in the paper.
/// With h = 1/tr((J Jᵀ)⁻¹) (ur/barrier_measure.h, h ≤ σ_min² ≤ 3h) at the state q̂ the filter acts
/// on, the filter also requires of the plant speed v
///   b(v) = T ∇h(q̂)ᵀv − ½ K T² ‖v‖² − r ≥ 0,
///   r = −γ (h(q̂) − h_min) + ‖∇h‖₁ w̄ + K (√6 T U w̄ + 3 w̄²) + m_q^h + m_h,
/// which, when K ≥ ‖D²h‖₂ on the step's segment (Taylor with the step Δ = T v_s + w, |w_j| ≤ w̄,
/// ‖v_s‖ ≤ U = ‖q̇_max‖), gives h(q̂′) ≥ (1 − γ) h(q̂) + γ h_min: h stays ≥ h_min once it is, and
/// the state in {σ_min ≥ √h_min}. m_q^h = T‖∇h‖₁δ + K T² (√6 U δ + 3δ²) covers the rounding of the
/// command to the grid (δ as in m_q); m_h covers the floating-point h and ∇h (claimed, not
/// proved, like margin_abs/margin_rel). The command as sent is checked against b without m_q^h.
/// That K bounds D²h over the region is for the certificate to prove (not yet: S5 of the study);
/// the filter takes it as given.
struct BarrierOptions {
  bool enabled = false;
  double h_min = 0.0;          ///< [m²/rad²] > 0: the threshold (s′² keeps σ_min ≥ s′)
  double gamma = 0.2;          ///< γ ∈ (0, 1]: how fast h may approach h_min
  double hessian_bound = 0.0;  ///< K > 0 [m²/rad⁴]: the bound on ‖D²h‖₂ the barrier assumes
  double margin_abs = 1e-13;  ///< m_h = margin_abs + margin_rel · h
  double margin_rel = 1e-9;
  bool IsValid(std::string* why) const;
};

/// The barrier's input at the state the filter acts on (the predicted one behind a latency):
/// h(q̂) and ∇h(q̂), from ur::BarrierMeasure.
struct BarrierState {
  double h = 0.0;
  Vector6d grad = Vector6d::Zero();
};

/// Filter parameters. Defaults: the scenario files' values.
struct LyapunovFilterOptions {
  double alpha = 1e-4;  ///< required decrease V(k+1) ≤ (1 − α) V(k), 0 < α < 1
  /// v_cap [m/s]: the required decrease per step is capped at δ = T √λ_min(Q) v_cap in y,
  /// b = max(√(1 − α) y, y − δ, b_f): where the speed limits cannot give the factor, at large
  /// errors, a step must still bring y down by δ (for Q = qI: ‖e‖ by T v_cap). 0: no cap.
  double decrease_cap_m_s = 0.0;
  double ball_radius_m = 5e-5;  ///< ρ_b: the invariant ball {V ≤ ½ b_f²} ⊂ {‖e‖ < ρ_b}
  /// H [1/m·m = m]: bound on ‖D²f(q)[v, v]‖ / ‖v‖² over all q; ≤ 0 means "from the model"
  /// (ur::FkSecondDerivativeBound).
  double remainder_bound_m = 0.0;
  /// false: the FK remainder is left out of the constraint (c = 0). A deliberately broken
  /// filter for the certificate's tests; never the default.
  bool include_remainder = true;
  double margin_rel = 1e-9;   ///< relative margin on b (floating-point evaluation)
  double margin_abs = 1e-13;  ///< absolute margin on b [√(Q)·m]
  /// The actuator the command goes through (the run's plant.actuator, ur/actuator.h): its
  /// quantum and the residual bound w̄ it implies enter the actuator margin (below). Default
  /// exact: no margin, the filter of the paper's plant.
  ur::ActuatorModel actuator;
  /// a_c [rad/s²]: how fast the controller's command changes at most (the actor's rate limit,
  /// ac_certified.command_accel_rad_s2); 0: not limited. The residual of a ramping, lagging or
  /// late actuator is bounded through it (a command that changes faster leaves W, and the
  /// monitor trips).
  double command_accel_rad_s2 = 0.0;
  /// The singularity barrier (off by default: the filter is then the one without it, bit for bit).
  BarrierOptions barrier;
  bool IsValid(std::string* why) const;
};

/// The constants a filter works with, as a certificate needs them (all in SI units).
struct LyapunovFilterConstants {
  double sample_time_s = 0.0;
  Matrix3d Q = Matrix3d::Identity();
  Matrix3d L = Matrix3d::Identity();  ///< Q = L Lᵀ
  double lambda_min_Q = 1.0;          ///< computed eigenvalue × (1 − 10⁻¹²)
  double lambda_max_Q = 1.0;          ///< computed eigenvalue × (1 + 10⁻¹²)
  double H_m = 0.0;                   ///< remainder bound H used
  double c = 0.0;                     ///< ½ T² H √λ_max (0 when the remainder is left out)
  double alpha = 0.0;
  /// δ = T √λ_min v_cap [√Q·m]: b = max(√(1 − α) y, y − δ, b_f); 0: no cap, b = max(√(1 − α)
  /// y, b_f).
  double decrease_step = 0.0;
  double ball_radius_m = 0.0;
  double b_floor = 0.0;  ///< b_f = √λ_min ρ_b (1 − 10⁻⁶)
  double margin_rel = 0.0;
  double margin_abs = 0.0;
  Vector6d qd_max_rad_s = Vector6d::Zero();
  // The actuator (assume-guarantee): the plant is q(k+1) = q(k) + T u + w with |w_j| ≤ w̄ for
  // the command u as sent, on the grid of the quantum.
  std::string actuator = "exact";   ///< the actuator model's name
  double quantum_rad_s = 0.0;       ///< q: the command grid (the filter rounds its output to it)
  double residual_bound_rad = 0.0;  ///< w̄: the per-joint residual bound assumed (monitor-checked)
  double jacobian_bound = 0.0;  ///< J̄ ≥ ‖J_pos(q)‖₂ for all q (ur::PositionJacobianBound)
  /// d: the actuator's latency in periods. The filter acts on the state predicted d periods
  /// ahead with the commands in flight (StepOutput::q_pred), and w̄ is the residual against the
  /// command acting in a period, so latency itself is not in W.
  int latency_periods = 0;
  /// m_w + m_q + m_p: what W, the rounding to the grid and the prediction can add to
  /// ‖Lᵀe(k+d+1)‖, subtracted from β:
  /// m_w = √λ_max (J̄ w + H T U w + ½ H w²), w = √6 (d + 1) w̄, U = ‖q̇_max‖ (the prediction's
  /// error w₁, ‖w₁‖ ≤ √6 d w̄, and the period's own residual, both in the step's Taylor bound);
  /// m_q = √λ_max T J̄ δ + c (2 U δ + δ²), δ = √6 q (√6 · 2q behind the ramp: rounding the
  /// command by q moves the ramp's average by at most 2q per joint);
  /// m_p = √λ_max J̄ √6 d w̄: the measured y(k+d) is at least ŷ − m_p, so a decrease asked of
  /// the predicted ŷ with m_p to spare holds for the measured one.
  double margin_actuator = 0.0;
  /// Behind speedj's ramp (the actuator's a > 0 and a rate limit a_c > 0): the filter chooses
  /// the average joint speed v over the period within the rate box v_prev... u(k−1) ± ρ, ρ =
  /// a_c T ≤ aT/2, and the speed box shrunk by s_m = ρ f(ρ) (ur::RampSpeedMargin), and sends the
  /// command whose ramp averages v (ur::CommandForAverageSpeed, then the grid): the ramp is
  /// part of the plant model, not of W. 0 when not ramp-aware.
  double ramp_accel_rad_s2 = 0.0;   ///< a
  double rate_step_rad_s = 0.0;     ///< ρ = a_c T
  double speed_margin_rad_s = 0.0;  ///< s_m
  /// The singularity barrier (BarrierOptions) the filter imposes: a barrier certificate is made
  /// for these values, and (P1) then proves {h ≥ h_min} ∩ box inside its region. Off: zeros.
  bool barrier = false;
  double barrier_h_min = 0.0;
  double barrier_gamma = 0.0;
  double barrier_hessian_bound = 0.0;  ///< K
  double barrier_margin_abs = 0.0;
  double barrier_margin_rel = 0.0;
  /// T > 0, 0 < α < 1 and ρ_b > 0 (the rules of LyapunovFilterOptions::IsValid), c ≥ 0, and
  /// β > 0 at the ball's floor, b_f (1 − margin_rel) − margin_abs > 0 (the filter's lemma is
  /// void otherwise); the first invalid field named in *why. The filter's constructor checks its
  /// own; certify checks a problem's (constants that come as data).
  bool IsValid(std::string* why) const;
};

/// The filter's required bound on y(k+1) = ‖Lᵀe(k+1)‖ at y = ‖Lᵀe(k)‖: b(y) = max(√(1 − α) y,
/// y − δ, b_f), the y − δ term only when δ > 0 (not in the paper: its decrease is ΔL < 0).
double RequiredBound(const LyapunovFilterConstants& k, double y);

/// w̄: the per-joint bound of the residual w = q(k+1) − q(k) − T u(k) under the actuator m at
/// period T when the command as sent changes by at most a_c T + q per period (the filter's rate
/// box plus the grid; a_c = 0: anything within
/// the limits): speedj's ramp (change²/(2a)), latency (d · change · T), tracking (τ · change),
/// noise, jitter (j T q̇_max). Speed scaling is not in it: the monitor refuses a robot that
/// scales speeds. Zero for the exact actuator.
double ResidualBound(const ur::ActuatorModel& m, double sample_time_s, double command_accel_rad_s2,
                     const Vector6d& qd_max_rad_s);

/// What one filter call did.
enum FilterFlag : std::uint32_t {
  kFilterActive = 1u << 0,      ///< the command differs from the actor's û
  kFilterBoxActive = 1u << 1,   ///< a speed limit binds
  kFilterConstraint = 1u << 2,  ///< the decrease constraint binds (μ > 0)
  kFilterInfeasible = 1u << 3,  ///< no command within the limits meets the constraint
  kFilterInBall = 1u << 4,      ///< b = b_f (inside the invariant ball's level)
  /// The barrier binds: the command is the one nearest û (in R) that meets g ≤ 0 and b ≥ 0.
  kFilterBarrierActive = 1u << 5,
  /// No command meets both g ≤ 0 and b ≥ 0: the barrier wins (its maximiser over the box is
  /// sent, with kFilterInfeasible when it misses g): leaving the region voids every later step's
  /// proof, one unclaimed decrease does not.
  kFilterBarrierConflict = 1u << 6,
  /// No command within the box meets b ≥ 0: its maximiser is sent (h may fall below h_min).
  kFilterBarrierInfeasible = 1u << 7,
};

struct LyapunovFilterResult {
  Vector6d u = Vector6d::Zero();  ///< the command (always within the limits)
  /// The average joint speed over the period the command gives: u, or behind speedj's ramp
  /// (RampAware, with the last command) the ramp's average from it. g is evaluated on it.
  Vector6d u_plant = Vector6d::Zero();
  std::uint32_t flags = 0;
  /// g at the command as sent (on the grid), with β + m_q: ≤ 0 unless kFilterInfeasible.
  double g = 0.0;
  double beta = 0.0;  ///< β
  double y = 0.0;     ///< ‖Lᵀ e‖
  double mu = 0.0;  ///< multiplier of ½ g (R(u − û) + ½ μ ∇g + ν = 0); ∞ when infeasible
  int qp_solves = 0;  ///< box QPs solved
  /// The barrier b at the command as sent, without m_q^h (≥ 0 unless kFilterBarrierInfeasible);
  /// 0 when the barrier is off or not given a state.
  double barrier = 0.0;
  double lambda = 0.0;  ///< the barrier's multiplier (0: it does not bind)
};

class LyapunovFilter {
 public:
  /// Throws std::invalid_argument naming the field on invalid options, T ≤ 0, Q or R not SPD,
  /// or non-positive speed limits.
  LyapunovFilter(const ur::UrModel& model, double sample_time_s, const Matrix3d& Q,
                 const Matrix6d& R, const LyapunovFilterOptions& options);

  /// Filters the actor's command û at error e, reference step G and position Jacobian J.
  /// Never allocates. Inputs must be finite (the controller checks).
  /// With u_prev (the last command sent) and a rate limit a_c > 0, the box is the speed limits
  /// intersected with u_prev ± a_c T: the sent command changes by at most a_c T + q, what the
  /// residual bound W assumes. The certificate proves a feasible command within the limits, not
  /// within this box: a cycle where none in it meets g ≤ 0 is flagged kFilterInfeasible and the
  /// robot loop's monitor hands over (robot/monitor.h trip `actuator`).
  /// With the barrier enabled and `barrier` given (h and ∇h at the same state), the command
  /// also meets b ≥ 0 (BarrierOptions); where the command without it already does, it is that
  /// command bit for bit.
  void Filter(const Vector6d& u_hat, const Vector3d& e, const Vector3d& G, const Matrix36d& J,
              LyapunovFilterResult* out, const Vector6d* u_prev = nullptr,
              const BarrierState* barrier = nullptr) const;

  /// b(v) without m_q^h at `state` (the check the command as sent passes); 0 with the barrier
  /// off. Allocation-free.
  double BarrierConstraint(const Vector6d& v, const BarrierState& state) const;

  /// g(u) for the state (e, G, J): what the filter bounds. Allocation-free.
  double Constraint(const Vector6d& u, const Vector3d& e, const Vector3d& G, const Matrix36d& J,
                    double* beta = nullptr) const;

  const LyapunovFilterConstants& constants() const { return k_; }
  /// Whether speedj's ramp is part of the filter's plant model (constants().ramp_accel_rad_s2).
  bool RampAware() const { return k_.ramp_accel_rad_s2 > 0.0; }
  const LyapunovFilterOptions& options() const { return options_; }

 private:
  // The filter on exact commands (stages (1)–(4) above) with the objective ½(u − û)ᵀR(u − û).
  void Solve(const Matrix6d& R, const Vector6d& u_hat, const Vector3d& e, const Vector3d& G,
             const Matrix36d& J, const Vector6d* u_prev, LyapunovFilterResult* out) const;
  // The box the command (behind the ramp: its average) lies in: the speed limits, less s_m
  // behind the ramp, within the rate box around u_prev.
  void CommandBox(const Vector6d* u_prev, Vector6d* lo, Vector6d* hi) const;
  // Solve's exact solution out->u (the plant speed) to the command as sent: the ramp's inverse,
  // the grid, and g at what it gives.
  void Send(const Vector3d& e, const Vector3d& G, const Matrix36d& J, const Vector6d* u_prev,
            LyapunovFilterResult* out) const;
  // The barrier's maximiser over the box v_b sent, with `flag` (and kFilterInfeasible when it
  // misses g): the barrier out of reach or in conflict with the decrease.
  void SendBarrierMaximiser(const Vector6d& v_b, std::uint32_t flag, const Vector3d& e,
                            const Vector3d& G, const Matrix36d& J, const Vector6d* u_prev,
                            LyapunovFilterResult* out) const;
  // The barrier binds at the command without it: stages B1–B3 (lyapunov_filter.cc).
  void SolveWithBarrier(const Vector6d& u_hat, const Vector3d& e, const Vector3d& G,
                        const Matrix36d& J, const Vector6d* u_prev, const BarrierState& state,
                        LyapunovFilterResult* out) const;
  // g of a command on the grid, with β + m_q.
  double SentConstraint(const Vector6d& u, const Vector3d& e, const Vector3d& G,
                        const Matrix36d& J) const;

  LyapunovFilterOptions options_;
  LyapunovFilterConstants k_;
  Matrix6d R_;
};

}  // namespace lyapac::controller
