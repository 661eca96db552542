#pragma once
/// The re-check's own box code (certify/certify_check.h): the leaves' bisection paths as a
/// binary tree, its coverage of the root, and the leaves' boxes rebuilt from the root and the
/// paths. Written from the certificate's documentation, not from the prover's code: it shares
/// with the prover (certify/branch_and_bound.h) and the run-time lookup (lyapunov/bisection.h)
/// the bisection rule as a convention — the data that says what a path means — and no line of
/// code. The convention: a box is cut in the widest of its branched dimensions (widths
/// hi − lo in double arithmetic; ties: the lowest index), at lo + ½(hi − lo) computed in double
/// round-to-nearest; '0' is the lower half [lo, cut], '1' the upper [cut, hi]. Not in the paper.

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace lyapac::recheck {

/// A box of doubles, one [lo[i], hi[i]] per dimension.
struct DBox {
  std::vector<double> lo, hi;
};

/// The documented convention, written anew: the dimension cut next (the widest branched one,
/// ties the lowest index; branched ascending) and the cut point of [lo, hi].
int CutDimension(const DBox& box, const std::vector<int>& branched);
double CutPoint(double lo, double hi);

/// The leaves' paths as a binary tree (node 0 the root).
class PathTree {
 public:
  /// Builds the tree; false (with *why) when a path has a character other than '0'/'1', repeats,
  /// or is a prefix of another (the leaves would overlap).
  bool Build(const std::vector<std::string>& paths, std::string* why);
  /// True when the leaves tile the root: every inner node has both children (a full binary
  /// tree) and, counted apart in exact binary arithmetic, the Kraft sum Σ 2^−len(path) is 1.
  /// Else false with *why.
  bool Covers(std::string* why) const;
  /// Calls visit(leaf, box) for every leaf (its index in the paths given to Build), the box
  /// descended from root by the convention, depth first. False (with *why) when a cut falls
  /// outside its interval (it cannot in round-to-nearest, and is checked all the same).
  bool ForEachLeaf(const DBox& root, const std::vector<int>& branched,
                   const std::function<void(std::size_t, const DBox&)>& visit,
                   std::string* why) const;

 private:
  struct Node {
    int child[2] = {-1, -1};
    long long leaf = -1;  // index into the paths, −1 for an inner node
    int depth = 0;
  };
  std::vector<Node> nodes_;
};

}  // namespace lyapac::recheck
