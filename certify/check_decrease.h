#pragma once
/// The re-check's own statement of (P2) and (P3) on an interval of y = ‖Lᵀe‖
/// (certify/certify_check.h), written from the filter's lemma (docs/design.md "The re-check's
/// lemma"), not from the prover's expressions. Not in the paper.
///
/// β(y) = max(√(1 − α) y, y − δ, b_f)(1 − m_rel) − m_abs − m_act, the filter's (m_act its
/// actuator margin; the y − δ term only when its decrease cap δ > 0).
/// (P2), with the leaf's κ: U = (G_max + κ y_hi/√λ_min)/(T s) ≤ qd_min, β > 0, and
///   2 c_f β U² < m(y) (β + (1 − κ) y),   m(y) = β − (1 − κ) y > 0,
/// which is g(u_c) < 0 for the candidate u_c = J⁺(G + κe)/T, since β² − (1 − κ)²y² = m(y)(β +
/// (1 − κ)y). m(y) is evaluated as max((√(1 − α)(1 − m_rel) − 1 + κ) y, b_f (1 − m_rel) − (1 −
/// κ) y) − m_abs − m_act (and, with δ > 0, the argument (m_rel' − 1 + κ) y − δ (1 − m_rel),
/// m_rel' = 1 − m_rel), each argument with one occurrence of y, so its interval is its exact
/// range.
/// (P3): on y ≥ y_ρ, β(y) + m_act + X − y < 0, X = (c_true − c_f)⁺ U_box² (the actuator adds at
/// most m_act to what the filter bounds), evaluated as max((√(1 − α)(1 − m_rel) − 1) y, b_f (1 −
/// m_rel) − y [, −m_rel y − δ (1 − m_rel)]) − m_abs + X (one occurrence of y).
/// An interval that is inconclusive is bisected (at most max_depth levels); a failure at a
/// point is final.

#include <string>

#include "certify/check_mpfi.h"

namespace lyapac::recheck {

/// The numbers of the lemma: data of the certificate, or bounds the re-check verified itself.
struct LemmaNumbers {
  double T = 0.0, s = 0.0, G_max = 0.0;
  double lambda_min_lower = 0.0;  ///< verified lower bound of λ_min(LLᵀ)
  double qd_min = 0.0;            ///< min_j q̇_max,j
  double c_f = 0.0, alpha = 0.0, b_floor = 0.0, margin_rel = 0.0, margin_abs = 0.0;
  double decrease_step = 0.0;  ///< the filter's decrease cap δ (0: none)
  /// What the filter subtracts from β for the actuator (the wire's grid and W); the decrease
  /// gets it back (R12 in docs/design.md): it enters (P2) only.
  double margin_actuator = 0.0;
  double excess_upper = 0.0;  ///< upper bound of (c_true − c_f)⁺ U_box², the re-check's own
  double y_rho = 0.0;         ///< lower bound of √λ_min ρ_b, the re-check's own
};

class LemmaChecker {
 public:
  explicit LemmaChecker(const LemmaNumbers& n);
  /// (P2) on [lo, hi] with κ: "" when proved, else why. *pieces counts the intervals evaluated.
  std::string Feasible(double lo, double hi, double kappa, long long* pieces) const;
  /// (P3) on [lo, hi] ∩ [y_ρ, ∞): "" when proved (or empty), else why.
  std::string Decreases(double lo, double hi) const;

  int max_depth = 16;

 private:
  // "" when (P2) holds on Y; else why, and *final when it fails at a point.
  std::string FeasibleOn(const Mi& Y, double kappa, bool* final) const;
  Mi T_, s_, G_, sqrt_lmin_, qd_min_, c2_, root_, b_, keep_, m_abs_, m_act_, excess_, delta_;
  double y_rho_;
  bool capped_;  // δ > 0
};

}  // namespace lyapac::recheck
