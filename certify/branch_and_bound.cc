#include "certify/branch_and_bound.h"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <thread>
#include <utility>

#include "lyapunov/bisection.h"

namespace lyapac::certify {

using lyapunov::LeafStatus;

bool BranchAndBoundOptions::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (max_depth < 0 || max_depth > 62) {
    return fail("certify.max_depth: expected 0 … 62, got " + std::to_string(max_depth));
  }
  if (max_boxes < 1)
    return fail("certify.max_boxes: expected ≥ 1, got " + std::to_string(max_boxes));
  if (split_depth < 0 || split_depth > 16) {
    return fail("certify.split_depth: expected 0 … 16, got " + std::to_string(split_depth));
  }
  if (base_depth < -1 || base_depth > 62) {
    return fail("certify.base_depth: expected -1 … 62, got " + std::to_string(base_depth));
  }
  if (threads < 1) return fail("certify.threads: expected ≥ 1, got " + std::to_string(threads));
  if (shard_count < 1 || shard_index < 0 || shard_index >= shard_count) {
    return fail("certify.shard: expected 0 ≤ i < M, got " + std::to_string(shard_index) + "/" +
                std::to_string(shard_count));
  }
  return true;
}

int SplitDimension(const Box& box, const std::vector<int>& branched) {
  return lyapunov::WidestBranchedDimension(branched,
                                           [&box](int d) { return box[d].hi - box[d].lo; });
}

void SplitBox(const Box& box, const std::vector<int>& branched, Box* lower, Box* upper) {
  const int d = SplitDimension(box, branched);
  const double mid = lyapunov::BisectionPoint(box[d].lo, box[d].hi);
  *lower = box;
  *upper = box;
  (*lower)[d].hi = mid;
  (*upper)[d].lo = mid;
}

Box BoxOfPath(const Box& root, const std::vector<int>& branched, const std::string& path) {
  Box box = root, lo, hi;
  for (char c : path) {
    if (c != '0' && c != '1') {
      throw std::invalid_argument("leaf path: expected '0' or '1', got '" + std::string(1, c) +
                                  "'");
    }
    SplitBox(box, branched, &lo, &hi);
    box = c == '0' ? std::move(lo) : std::move(hi);
  }
  return box;
}

namespace {

struct Pending {
  Box box;
  std::string path;
  std::vector<int> seeds;  ///< indices of the seeds in the box
};

using Seeds = std::vector<std::vector<double>>;

// Splits p into its halves, the seeds sent as lyapunov/bisection.h sends a point.
void SplitPending(const Pending& p, const std::vector<int>& branched, const Seeds& seeds,
                  Pending* lo, Pending* hi) {
  lo->path = p.path + '0';
  hi->path = p.path + '1';
  SplitBox(p.box, branched, &lo->box, &hi->box);
  const int d = SplitDimension(p.box, branched);
  const double mid = lyapunov::BisectionPoint(p.box[d].lo, p.box[d].hi);
  for (int i : p.seeds) {
    (lyapunov::GoesToLowerHalf(seeds[i][d], mid) ? lo : hi)->seeds.push_back(i);
  }
}

// Whether the search bisects a box it evaluated (see branch_and_bound.h).
bool Bisects(const Pending& p, BoxDecision decision, int max_depth, int base_depth) {
  const int depth = static_cast<int>(p.path.size());
  if (depth >= max_depth) return false;
  const bool seeded = !p.seeds.empty();
  if (decision == BoxDecision::kSplit) return base_depth < 0 || depth < base_depth || seeded;
  return decision == BoxDecision::kExcluded && base_depth >= 0 && seeded;
}

BoxLeaf Unevaluated(std::string path) {
  BoxLeaf l;
  l.path = std::move(path);
  l.data.fill(std::numeric_limits<double>::quiet_NaN());
  return l;
}

struct SubtreeResult {
  std::vector<BoxLeaf> leaves;
  lyapunov::SearchCounts counts;
};

// Depth-first search of one subtree; stops at its first failure or when the budget runs out,
// recording the boxes still pending as undecided leaves (so the leaves always cover it).
SubtreeResult SearchSubtree(Pending start, const std::vector<int>& branched, const Seeds& seeds,
                            const BoxEvaluator& evaluate, const BranchAndBoundOptions& o,
                            long long budget) {
  SubtreeResult r;
  std::vector<Pending> stack{std::move(start)};
  bool stop = false;
  while (!stack.empty()) {
    Pending p = std::move(stack.back());
    stack.pop_back();
    const int depth = static_cast<int>(p.path.size());
    if (stop || r.counts.explored >= budget) {
      r.leaves.push_back(Unevaluated(std::move(p.path)));
      ++r.counts.undecided;
      continue;
    }
    const BoxResult e = evaluate(p.box);
    ++r.counts.explored;
    r.counts.max_depth_reached = std::max(r.counts.max_depth_reached, depth);
    if (Bisects(p, e.decision, o.max_depth, o.base_depth)) {
      Pending lo, hi;
      SplitPending(p, branched, seeds, &lo, &hi);
      stack.push_back(std::move(hi));
      stack.push_back(std::move(lo));
      continue;
    }
    BoxLeaf leaf{std::move(p.path), LeafStatus::kUndecided, e.data};
    if (e.decision == BoxDecision::kProved) {
      leaf.status = LeafStatus::kProved;
      ++r.counts.proved;
    } else if (e.decision == BoxDecision::kExcluded) {
      leaf.status = LeafStatus::kExcluded;
      ++r.counts.excluded;
    } else if (e.decision == BoxDecision::kBelowBarrier) {
      leaf.status = LeafStatus::kBelowBarrier;
      ++r.counts.below_barrier;
    } else if (e.decision == BoxDecision::kFailed) {
      leaf.status = LeafStatus::kFailed;
      ++r.counts.failed;
      stop = true;
    } else {
      ++r.counts.undecided;
    }
    r.leaves.push_back(std::move(leaf));
  }
  return r;
}

// The box and path of subtree j: split_depth levels, the bits of j from the most significant.
Pending SubtreeRoot(const Box& root, const std::vector<int>& branched, int split_depth, int j) {
  Pending p{root, "", {}};
  for (int level = split_depth - 1; level >= 0; --level) p.path += ((j >> level) & 1) ? '1' : '0';
  p.box = BoxOfPath(root, branched, p.path);
  return p;
}

// The seeds inside the root (branched dimensions), bucketed by the subtree they descend to.
std::vector<std::vector<int>> SeedsBySubtree(const Box& root, const std::vector<int>& branched,
                                             const Seeds& seeds, int split_depth) {
  std::vector<std::vector<int>> by(std::size_t{1} << split_depth);
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    if (seeds[i].size() != root.size()) {
      throw std::invalid_argument("certify.seeds: expected points of dimension " +
                                  std::to_string(root.size()));
    }
    bool inside = true;
    for (int d : branched)
      inside = inside && seeds[i][d] >= root[d].lo && seeds[i][d] <= root[d].hi;
    if (!inside) continue;
    Box box = root, lo, hi;
    int j = 0;
    for (int level = 0; level < split_depth; ++level) {
      const int d = SplitDimension(box, branched);
      const bool lower =
          lyapunov::GoesToLowerHalf(seeds[i][d], lyapunov::BisectionPoint(box[d].lo, box[d].hi));
      SplitBox(box, branched, &lo, &hi);
      box = lower ? lo : hi;
      j = 2 * j + (lower ? 0 : 1);
    }
    by[j].push_back(static_cast<int>(i));
  }
  return by;
}

}  // namespace

BranchAndBoundResult BranchAndBound(const Box& root, const std::vector<int>& branched,
                                    const BoxEvaluator& evaluate,
                                    const BranchAndBoundOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const int k0 = std::min(options.split_depth, options.max_depth);
  const int n_sub = 1 << k0;
  const long long budget = std::max<long long>(1, options.max_boxes / n_sub);
  BranchAndBoundResult out;
  for (int j = options.shard_index; j < n_sub; j += options.shard_count) out.subtrees.push_back(j);
  std::vector<std::vector<int>> seeds = SeedsBySubtree(root, branched, options.seeds, k0);
  for (const auto& s : seeds) out.seeds_in_root += static_cast<long long>(s.size());
  std::vector<SubtreeResult> parts(out.subtrees.size());
  std::atomic<std::size_t> next{0};
  auto worker = [&] {
    for (std::size_t i = next++; i < parts.size(); i = next++) {
      Pending start = SubtreeRoot(root, branched, k0, out.subtrees[i]);
      start.seeds = std::move(seeds[out.subtrees[i]]);
      parts[i] =
          SearchSubtree(std::move(start), branched, options.seeds, evaluate, options, budget);
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < options.threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  for (SubtreeResult& p : parts) {
    out.counts.explored += p.counts.explored;
    out.counts.proved += p.counts.proved;
    out.counts.failed += p.counts.failed;
    out.counts.undecided += p.counts.undecided;
    out.counts.excluded += p.counts.excluded;
    out.counts.below_barrier += p.counts.below_barrier;
    out.counts.max_depth_reached =
        std::max(out.counts.max_depth_reached, p.counts.max_depth_reached);
    for (BoxLeaf& l : p.leaves) {
      if (out.first_failure < 0 && l.status == LeafStatus::kFailed) {
        out.first_failure = static_cast<int>(out.leaves.size());
      }
      out.leaves.push_back(std::move(l));
    }
  }
  return out;
}

bool CheckCoverage(const std::vector<std::string>& paths, std::string* why) {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  std::vector<std::string> sorted = paths;
  std::sort(sorted.begin(), sorted.end());
  std::uint64_t sum = 0;  // Σ 2^(62 − len): equals 2^62 exactly when Σ 2^−len = 1
  const std::uint64_t full = std::uint64_t{1} << 62;
  for (std::size_t i = 0; i < sorted.size(); ++i) {
    const std::string& p = sorted[i];
    if (p.size() > 62 || p.find_first_not_of("01") != std::string::npos) {
      return fail("coverage: leaf path '" + p + "' is not a 0/1 string of at most 62 characters");
    }
    if (i + 1 < sorted.size() && sorted[i + 1].compare(0, p.size(), p) == 0) {
      return fail("coverage: leaf '" + p + "' is a prefix of leaf '" + sorted[i + 1] + "'");
    }
    const std::uint64_t w = std::uint64_t{1} << (62 - p.size());
    if (sum > full - w) return fail("coverage: the leaves overlap (Kraft sum > 1)");
    sum += w;
  }
  if (sum != full) {
    return fail("coverage: the leaves do not cover the region (Kraft sum < 1: a leaf is missing)");
  }
  return true;
}

}  // namespace lyapac::certify
