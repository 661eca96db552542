#pragma once
/// A deterministic branch and bound over boxes of intervals, with leaves recorded as bisection
/// paths, for the certificate (certify/certify.h). Not in the paper.
///
/// A box is bisected at the midpoint of its widest branched dimension (ties: the lowest index),
/// so the box of a leaf is a function of the root and its path ('0' the lower half, '1' the
/// upper half): a checker recomputes it, and the leaves cover the root exactly when their paths
/// are prefix-free with Kraft sum Σ 2^−len = 1 (CheckCoverage). The root is first split
/// split_depth levels into 2^split_depth subtrees; subtree j (its path: j in split_depth bits)
/// belongs to shard j mod M and is searched depth first, on its own, with its own budget, so
/// the leaves are the same whatever the thread count and a merge of the shards equals the
/// unsharded search.
///
/// Seeds (optional): points; each box carries the seeds it contains (a seed descends as
/// lyapunov/bisection.h sends a point). Beyond base_depth an undecided box is bisected only
/// when it holds a seed, and an excluded box holding a seed is bisected too (the seed itself may
/// satisfy the obligation), so the tree follows the seeds instead of refining everywhere.

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "certify/interval.h"
#include "lyapunov/certificate.h"

namespace lyapac::certify {

/// What the evaluator decided about one box.
/// kFailed stops the subtree (a counterexample); kExcluded and kBelowBarrier are final leaves
/// that do not stop it.
enum class BoxDecision { kProved, kFailed, kSplit, kExcluded, kBelowBarrier };

/// The evaluator's answer: a decision and up to four numbers recorded with the leaf.
struct BoxResult {
  BoxDecision decision = BoxDecision::kSplit;
  std::array<double, 4> data{};
};

/// One leaf.
struct BoxLeaf {
  std::string path;
  lyapunov::LeafStatus status = lyapunov::LeafStatus::kUndecided;
  std::array<double, 4> data{};  ///< the evaluator's numbers (NaN: never evaluated)
};

struct BranchAndBoundOptions {
  int max_depth = 40;               ///< deepest path length; a box there that splits is undecided
  long long max_boxes = 1'000'000;  ///< evaluation budget, split evenly over the subtrees
  int split_depth = 6;              ///< levels split before distributing (clamped to max_depth)
  int threads = 1;                  ///< worker threads over subtrees (results do not depend on it)
  int shard_index = 0;              ///< this shard i of M: subtrees j with j mod M = i
  int shard_count = 1;
  /// Refinement rule: a box at depth ≥ base_depth is bisected only when it holds a seed
  /// (−1: no rule, every undecided box is bisected up to max_depth).
  int base_depth = -1;
  std::vector<std::vector<double>> seeds;  ///< points of the root's dimension (see above)
  /// Writes "certify.<field>: expected …, got …" to *why and returns false when invalid.
  bool IsValid(std::string* why) const;
};

struct BranchAndBoundResult {
  std::vector<BoxLeaf> leaves;  ///< in path order (depth first, lower half first)
  lyapunov::SearchCounts counts;
  std::vector<int> subtrees;    ///< the subtrees searched, ascending
  long long seeds_in_root = 0;  ///< seeds inside the root box (branched dimensions)
  int first_failure = -1;       ///< index into leaves, −1 if none failed
};

using Box = std::vector<Interval>;
using BoxEvaluator = std::function<BoxResult(const Box&)>;

/// The dimension split next: the widest of `branched` (ties: lowest index).
int SplitDimension(const Box& box, const std::vector<int>& branched);
/// The two halves of box along SplitDimension.
void SplitBox(const Box& box, const std::vector<int>& branched, Box* lower, Box* upper);
/// The box of a path from the root. Throws std::invalid_argument on a character other than 0/1.
Box BoxOfPath(const Box& root, const std::vector<int>& branched, const std::string& path);

/// Runs the search. The evaluator must be thread-safe when options.threads > 1.
BranchAndBoundResult BranchAndBound(const Box& root, const std::vector<int>& branched,
                                    const BoxEvaluator& evaluate,
                                    const BranchAndBoundOptions& options);

/// True when the paths are prefix-free and Σ 2^−len = 1 (exact integer arithmetic; paths up to
/// 62 characters of '0'/'1'): the leaves' boxes then cover the root. Else writes why.
bool CheckCoverage(const std::vector<std::string>& paths, std::string* why);

}  // namespace lyapac::certify
