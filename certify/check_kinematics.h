#pragma once
/// The re-check's own kinematics (certify/certify_check.h): the TCP position of a certificate's
/// DH chain, its Jacobian and its second derivatives over a joint box, by forward-mode automatic
/// differentiation in MPFI. Every number carries its value, its six first partial derivatives
/// and (order 2) its 21 second ones, each an interval holding that function's range over the
/// box; products follow Leibniz's rule. The chain is walked from the base to the tool,
/// R ← R Rz(θ) Rx(α), p ← p + R Rz(θ) (a, 0, d) (standard DH), so the derivatives come from
/// differentiating the FK, not from the geometry of the axes (the prover's Jacobian is a
/// backward recursion of cross products, certify/interval_kinematics.h, and its remainder bound
/// a sum of link lengths; neither is used here). Not in the paper.

#include <array>

#include "certify/check_mpfi.h"
#include "ur/model.h"

namespace lyapac::recheck {

inline constexpr int kJoints = 6;
inline constexpr int kPairs = 21;  ///< pairs j ≤ k of joints

/// Index of the pair (j, k) in the 21 second derivatives (symmetric: either order).
int PairIndex(int j, int k);

/// The model's DH chain, tool and base as MPFI numbers (the model's doubles taken as exact).
struct Chain {
  explicit Chain(const ur::UrModel& m);
  std::array<Mi, kJoints> a, d, offset, cos_alpha, sin_alpha, minus_sin_alpha;
  std::array<Mi, 3> tool;  ///< the TCP in the flange frame
  std::array<std::array<Mi, 3>, 3> base_R;
  std::array<Mi, 3> base_p;
};

/// value, ∂/∂q_j and (order 2) ∂²/∂q_j∂q_k of one function over a box.
template <int kOrder>
struct Jet {
  Mi v;
  std::array<Mi, kJoints> g;
  std::array<Mi, kOrder == 2 ? kPairs : 0> h;
};

/// J[r][j] = ∂p_r/∂q_j; H[r][PairIndex(j, k)] = ∂²p_r/∂q_j∂q_k.
using MiJacobian = std::array<std::array<Mi, kJoints>, 3>;
using MiHessian = std::array<std::array<Mi, kPairs>, 3>;

/// Forward-mode AD of the chain, to order 1 or 2; its storage is allocated once.
template <int kOrder>
class ForwardAd {
 public:
  explicit ForwardAd(const Chain& chain) : chain_(chain) {}
  /// Evaluates over the box q (one interval per joint).
  void Run(const std::array<Mi, kJoints>& q);
  /// The TCP's Jacobian and (order 2) second derivatives over the last box.
  void Jacobian(MiJacobian* J) const;
  void Hessian(MiHessian* H) const;  ///< order 2 only (order 1 leaves *H as it is)

 private:
  const Chain& chain_;
  std::array<std::array<Jet<kOrder>, 3>, 3> col_;  // col_[c][r]: column c, row r of R
  std::array<Jet<kOrder>, 3> p_;
  Jet<kOrder> x_, w_, y_, z_;  // scratch
  Mi t_;
};

extern template class ForwardAd<1>;
extern template class ForwardAd<2>;

}  // namespace lyapac::recheck
