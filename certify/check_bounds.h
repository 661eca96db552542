#pragma once
/// The re-check's bounds on the kinematics (certify/certify_check.h), from its own automatic
/// differentiation (certify/check_kinematics.h): σ_min of the position Jacobian over a box, for
/// (P1), and the curvature ‖D²f(q)[v, v]‖/‖v‖² of the FK, for the remainder of (P3), both in
/// MPFI. The inequalities are written out in docs/design.md ("The re-check's lemma"). Not in the
/// paper.

#include <array>
#include <vector>

#include "certify/check_boxes.h"
#include "certify/check_kinematics.h"

namespace lyapac::recheck {

/// True when every symmetric matrix in M (n × n; the upper triangle is read) is positive
/// definite: the MPFI Cholesky factorisation has positive pivots for all of them.
bool CholeskyPositive(const std::vector<std::vector<Mi>>& M);

/// An upper bound of σ_max(R)/σ_min(R) for the base rotation R of the chain (1 for an exact
/// rotation; the model's doubles make it 1 + O(10⁻¹⁶)), confirmed by MPFI Cholesky of RᵀR − (1 −
/// ε)I and (1 + ε)I − RᵀR; false when no ε ≤ 10⁻⁶ works.
bool BaseRotationRatio(const Chain& chain, double* ratio_upper);

/// What SigmaBounder found on one box.
struct SigmaBound {
  double lower = 0.0;         ///< rigorous lower bound of σ_min(J(q)) over the box (0: none)
  double at_mid = 0.0;        ///< float σ_min of J at the box's midpoint (not rigorous)
  bool second_order = false;  ///< the mean-value form was needed
};

/// σ_min(J(q)) over a joint box (one interval per joint, a point for a joint held fixed):
/// σ_min(J(q)) ≥ σ_min(J(q_m)) − ‖J(q) − J(q_m)‖_F (Weyl), q_m the box's midpoint, σ_min(J(q_m))
/// ≥ t confirmed by MPFI Cholesky of J(q_m)J(q_m)ᵀ − t²I over the enclosure of J(q_m), and
/// J(q) − J(q_m) enclosed entrywise by the first-order jets over the box minus J(q_m) and, when
/// that does not reach s, also by the mean-value form Σ_k ∂_k J(box)(q_k − q_m,k) from the
/// second-order jets (the smaller magnitude of the two, both valid).
class SigmaBounder {
 public:
  explicit SigmaBounder(const Chain& chain) : point_(chain), first_(chain), second_(chain) {}
  /// The bound; stops early when the first-order form reaches s, or when σ_min at the midpoint
  /// is already below s (no lower bound can reach s then; lower = 0).
  SigmaBound Bound(const DBox& box, double s);
  /// True when σ_min(J(q)) ≥ s is proved over the box by an MPFI Cholesky of VᵀM(q)V − s²(1 +
  /// δ)I (M = JJᵀ, V the float eigenvectors of M at the midpoint, σ_max(V)² ≤ 1 + δ confirmed;
  /// λ_min(M) ≥ λ_min(VᵀMV)/σ_max(V)²), J entrywise the narrower of its first-order jets over the
  /// box and the mean-value form J(q_m) + Σ_k ∂_k J(box)(q_k − q_m,k).
  bool Preconditioned(const DBox& box, double s);

 private:
  ForwardAd<1> point_, first_;
  ForwardAd<2> second_;
};

/// What BarrierBounder found on one box.
struct BarrierBoundResult {
  double upper = 0.0;   ///< rigorous upper bound of h(q) over the box (+inf: none)
  double at_mid = 0.0;  ///< float h at the box's midpoint (not rigorous)
  bool second_order = false;
};

/// h(q) = 1/tr((J Jᵀ)⁻¹) (J the position Jacobian) over a joint box, from above, by the Loewner
/// order rather than by the prover's jets: h is increasing in M = J Jᵀ (M ⪯ N ⇒ N⁻¹ ⪯ M⁻¹ ⇒
/// tr N⁻¹ ≤ tr M⁻¹), and M(q) ⪯ N = M(q_m) + εI with ε ≥ ‖M(q) − M(q_m)‖₂, since
/// M(q) − M(q_m) = ΔJ J(q)ᵀ + J(q_m) ΔJᵀ gives ε = ‖ΔJ‖_F (‖J(q)‖_F + ‖J(q_m)‖_F), ΔJ = J(q) −
/// J(q_m) enclosed entrywise as in SigmaBounder (first-order jets, then the mean-value form).
/// So h(q) ≤ det N / e₂(N), with det N by cofactors and e₂(N) = ½((tr N)² − tr(N²)) over the
/// thin MPFI enclosure of N.
class BarrierBounder {
 public:
  explicit BarrierBounder(const Chain& chain) : point_(chain), first_(chain), second_(chain) {}
  /// The bound; the mean-value form only when the first-order one is not below h_min.
  BarrierBoundResult Bound(const DBox& box, double h_min);
  /// A rigorous lower bound of h over the box (0 when none), by the preconditioned mean-value
  /// form: h(M) ≥ h(VᵀMV)/σ_max(V)². Since h ≤ σ_min(J)², √ of it bounds σ_min from below.
  double Lower(const DBox& box);

 private:
  // The preconditioned mean-value form over the box (Mf, Jm: M and J at its midpoint; second_
  // already run over the box when second_done): the upper bound returned, the lower one in
  // *lower; +inf and 0 when it cannot be formed.
  double MeanValue(const DBox& box, const Matrix3d& Mf, const MiJacobian& Jm, bool second_done,
                   double* lower);

  ForwardAd<1> point_, first_;
  ForwardAd<2> second_;
};

/// An upper bound of sup_v ‖Σ_jk H_jk v_j v_k‖/‖v‖² for every H in the enclosure: λ_max(M),
/// M_jk = max ‖H_jk‖ (Cauchy–Schwarz, then the Rayleigh quotient of |v|), λ_max confirmed by MPFI
/// Cholesky of tI − M (the Frobenius norm of M if that fails).
double CurvatureUpper(const MiHessian& H);
/// A lower bound of max_v ‖Σ_jk H_jk v_j v_k‖/‖v‖² for every H in the enclosure (of a point
/// q), over v ∈ {e_j, e_j ± e_k}; *v_out the best v.
double CurvatureLower(const MiHessian& H, std::array<double, kJoints>* v_out);

/// The curvature of the FK over a domain of joint boxes, by the second-order jets over boxes.
struct CurvatureSearch {
  bool complete = false;  ///< every part of the domain bounded: `upper` is valid over it
  double upper = 0.0;     ///< max over the boxes of CurvatureUpper (times the base ratio)
  bool exceeded = false;  ///< some box's bound stayed above the target
  double witness = 0.0;   ///< a lower bound of the curvature at witness_q (rigorous)
  std::array<double, kJoints> witness_q{}, witness_v{};
  long long boxes = 0;
};

/// Bounds sup ‖D²f(q)[v, v]‖/‖v‖² over the domain (a box; its point joints stay points),
/// bisecting a box whose bound exceeds target (its widest dimension at the midpoint) down to
/// max_depth or until max_boxes are evaluated; the bounds are multiplied by ratio (the base
/// rotation's, BaseRotationRatio). The witness is taken at the domain's midpoint and at the
/// midpoint of the first box left above target; when it exceeds target·ratio the search stops
/// (complete = false): no bound can reach the target then.
CurvatureSearch BoundCurvature(const Chain& chain, const DBox& domain, double target, double ratio,
                               int max_depth, long long max_boxes);

/// The Frobenius norm of the position Jacobian over a domain of joint boxes, by the first-order
/// jets over boxes: each box's bound is √(Σ_rj mag(J_rj)²) times ratio (the base rotation's:
/// ‖J‖ at any q_1 is within it of ‖J‖ at the domain's q_1), and ‖J‖₂ ≤ ‖J‖_F. A box whose bound
/// exceeds target is bisected at the midpoint of its widest joint, down to max_depth or until
/// max_boxes are evaluated.
struct JacobianSearch {
  bool complete = false;  ///< every box at or below target: `upper` is a bound over the domain
  double upper = 0.0;     ///< max over the evaluated boxes' bounds
  long long boxes = 0;
  DBox worst;  ///< the first box left above target (complete = false)
};
JacobianSearch BoundJacobian(const Chain& chain, const DBox& domain, double target, double ratio,
                             int max_depth, long long max_boxes);

}  // namespace lyapac::recheck
