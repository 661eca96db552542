#pragma once
/// The bisection rule of the certificate's (P1) branch and bound (certify/branch_and_bound.h),
/// shared with the membership lookup lyapunov::InCertifiedRegion so that both descend the same
/// tree: a box is bisected at lo + ½(hi − lo) of its widest branched dimension (ties: the lowest
/// index); a point x goes to the lower half when x < mid, else to the upper half (both halves are
/// closed, so a point on the cut lies in both and either choice is sound). Plain doubles, no
/// interval arithmetic. Not in the paper.

#include <vector>

namespace lyapac::lyapunov {

/// The widest of the branched dimensions, ties the lowest index (the first listed); width(d)
/// returns hi − lo of dimension d. branched must not be empty.
template <typename Width>
int WidestBranchedDimension(const std::vector<int>& branched, const Width& width) {
  int best = branched.empty() ? 0 : branched[0];
  double widest = -1.0;
  for (int d : branched) {
    const double w = width(d);
    if (w > widest) {
      widest = w;
      best = d;
    }
  }
  return best;
}

/// The cut of [lo, hi].
inline double BisectionPoint(double lo, double hi) { return lo + 0.5 * (hi - lo); }

/// True when x is sent to the lower half [lo, mid] (x < mid), false for the upper [mid, hi].
inline bool GoesToLowerHalf(double x, double mid) { return x < mid; }

}  // namespace lyapac::lyapunov
