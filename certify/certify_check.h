#pragma once
/// The independent re-check of a certificate (`lyapac certify --check FILE`), independent of the
/// prover (certify/certify.h) in its arithmetic, its formulas and its box code. It reads the
/// certificate's data only — model (DH table, tool, frame), filter constants, region, leaf
/// paths, statuses and κ, recorded constants — and shares with the prover nothing but that data
/// and the bisection convention the certificate documents (what a leaf path means). In MPFI
/// (interval arithmetic over MPFR, 128-bit by default, MPFI's own sin and cos):
///  - coverage: its own tree of the paths (prefix-free, every inner node with two children,
///    Kraft sum 1 in exact binary arithmetic) and its own rebuilding of every leaf's box;
///  - (P0): every recorded constant it relies on confirmed as a bound (λ_min, λ_max of LLᵀ by
///    Cholesky, G_max for the ellipse by σ_max of [a_sin, −a_cos]), and the remainder
///    coefficient derived anew: the FK's curvature ‖D²f(q)[v, v]‖/‖v‖² bounded by an interval
///    Hessian of the DH chain, by second-order forward-mode automatic differentiation, over every
///    joint a step q → q + Tu can reach from the region; H_rig, c_rig, c_excess and (when
///    claimed) the filter's c must cover it (certify/check_bounds.h);
///  - (P1): σ_min ≥ s on every proved leaf, by Weyl around J at the leaf's midpoint with J from
///    forward-mode AD (first order, and the mean-value form with the second-order jets), else by
///    an MPFI Cholesky of VᵀJJᵀV − s²I in the midpoint's eigenbasis V, else by h ≥ s² (h =
///    1/tr((JJᵀ)⁻¹) ≤ σ_min²), a leaf split further by the re-check itself where no bound
///    reaches s; with the filter's barrier, h < h_min on every leaf below it (BarrierBounder),
///    h_min > s², and no other leaf status;
///  - (P2), (P3): the lemma's inequalities in its own form (certify/check_decrease.h) on every y
///    leaf, with the leaf's κ and the re-check's own remainder bound.
/// The lemma with each inequality's justification: docs/design.md "The re-check's lemma". Not in
/// the paper.

#include <limits>
#include <string>
#include <vector>

#include "lyapunov/certificate.h"

namespace lyapac::certify {

struct CheckOptions {
  int precision_bits = 128;      ///< MPFR precision of every MPFI number
  int max_failures_listed = 50;  ///< failures kept in the summary (all are counted)
};

/// One failed item of the re-check.
struct CheckFailure {
  std::string obligation;  ///< "P0" … "P3", "coverage", "claim"
  std::string path;        ///< leaf path, or the constant's name
  std::string message;
};

struct CheckSummary {
  bool passed = false;
  long long joint_leaves_checked = 0;  ///< proved and below-barrier (P1) leaves re-evaluated
  long long error_leaves_checked = 0;
  long long joint_boxes_evaluated = 0;   ///< (P1) boxes: the leaves and the re-check's splits
  long long error_pieces_evaluated = 0;  ///< (P2) intervals: the leaves and their splits
  /// The re-check's bound of the FK's curvature over the joints the region's steps reach [m]
  /// (NaN when it could not be confirmed below what the certificate allows), the boxes it
  /// took, and a lower bound of the curvature at one configuration.
  double curvature_bound_m = std::numeric_limits<double>::quiet_NaN();
  long long curvature_boxes = 0;
  double curvature_witness_m = 0.0;
  /// The re-check's bound of ‖J_pos‖_F over the same joints (the actuator margin's J̄; NaN when
  /// not needed or not confirmed) and the boxes it took.
  double jacobian_bound = std::numeric_limits<double>::quiet_NaN();
  long long jacobian_boxes = 0;
  long long failures_total = 0;
  std::vector<CheckFailure> failures;  ///< the first max_failures_listed
  std::vector<std::string> notes;      ///< what was accepted without re-proof, and why
  double wall_time_s = 0.0;
  /// Several lines: verdict, counts, failures, notes.
  std::string FullReport() const;
};

/// Re-checks c. Never throws for an outcome; throws std::invalid_argument on malformed data.
CheckSummary CheckCertificate(const lyapunov::Certificate& c, const CheckOptions& options = {});

}  // namespace lyapac::certify
