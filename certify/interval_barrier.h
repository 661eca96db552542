#pragma once
/// Interval enclosures of the singularity barrier's measure h = 1/tr((J Jᵀ)⁻¹)
/// (ur/barrier_measure.h, controller/lyapunov_filter.h BarrierOptions), of its gradient and of its
/// Hessian over a joint box, for the certificate (issue 27, item 3; docs/studies/issue-27-barrier
/// §3 "Interval h-jets", step S3). Not in the paper.
///
/// The position Jacobian's derivatives come from the joint axes alone (ur/barrier_measure.h):
///   ∂J_k/∂q_i = z_min(i,k) × J_max(i,k),   ∂²J_c/∂q_a∂q_b = z_a' × (z_b' × J_c')
/// with (a', b', c') the indices (a, b, c) sorted, evaluated on the interval axes and columns of
/// certify/interval_kinematics.h. Each entry of J is an order-2 jet (value, 6 first, 21 second
/// derivatives, every one an interval over the box); the jet arithmetic (+, −, ×, x², 1/x) carries
/// them through det M (M = J Jᵀ) as the sum of the squared 3×3 minors of J and e₂(M) (the sum of
/// M's principal 2×2 minors) as the sum of the squared 2×2 minors of J (Cauchy–Binet both, each
/// term ≥ 0, so no cancellation takes the lower bound of e₂ to 0), and h = det M / e₂(M). Every
/// operation rounds outward (certify/interval.h), so each enclosure holds the exact value of the
/// model's DH chain for every q of the box. No centred form: the enclosures are naive (they
/// widen with the box's width and are tight on point boxes).

#include <array>

#include "certify/interval.h"
#include "certify/interval_kinematics.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::certify {

/// An order-2 jet of a real function of q ∈ R⁶ over a box: enclosures of its value, gradient and
/// Hessian (lower triangle, entry (i, j), j ≤ i, at index i(i+1)/2 + j).
struct IJet {
  Interval v;
  std::array<Interval, kNumJoints> d{};
  std::array<Interval, 21> dd{};
};

IJet operator+(const IJet& a, const IJet& b);
IJet operator-(const IJet& a, const IJet& b);
IJet operator*(const IJet& a, const IJet& b);
/// a² (the value's square by Sqr, ≥ 0).
IJet Sqr(const IJet& a);
/// 1/a; the value's enclosure must not contain 0 (Entire() entries otherwise).
IJet Recip(const IJet& a);

/// h, ∇h and D²h over a box.
struct IntervalBarrier {
  /// False when e₂(M)'s enclosure reaches 0 (rank J < 2 not excluded): nothing is enclosed.
  bool defined = false;
  Interval h;
  std::array<Interval, kNumJoints> grad{};
  std::array<Interval, 21> hess{};  ///< as IJet::dd
  /// The Hessian entry (i, j), either order.
  const Interval& H(int i, int j) const {
    return hess[i >= j ? i * (i + 1) / 2 + j : j * (j + 1) / 2 + i];
  }
};

/// Encloses h, ∇h and D²h for every q of the box. Precondition: model.IsValid().
IntervalBarrier ComputeIntervalBarrier(const ur::UrModel& model, const JointBox& q);

/// h alone over the box of K (order 0: the same formulas in plain interval arithmetic); false
/// when e₂(M)'s enclosure reaches 0.
bool IntervalBarrierValue(const IntervalKinematics& K, Interval* h);
/// h and ∇h over the box of K (order 1); false when e₂(M)'s enclosure reaches 0.
bool IntervalBarrierGradient(const IntervalKinematics& K, Interval* h,
                             std::array<Interval, kNumJoints>* grad);

/// An upper bound of ‖D²h(q)‖₂ over the box: the largest row sum of |D²h| (‖H‖₂ ≤ ‖H‖∞ for a
/// symmetric H), rounded up. +inf when the enclosure is not defined.
double HessianNormBound(const IntervalBarrier& b);

}  // namespace lyapac::certify
