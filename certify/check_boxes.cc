#include "certify/check_boxes.h"

#include <algorithm>
#include <cstdint>
#include <utility>

namespace lyapac::recheck {

int CutDimension(const DBox& box, const std::vector<int>& branched) {
  // branched is ascending (the caller checks), so keeping the first of equal widths keeps the
  // lowest index.
  int best = branched.front();
  double best_width = box.hi[best] - box.lo[best];
  for (int d : branched) {
    const double width = box.hi[d] - box.lo[d];
    if (width > best_width) {
      best = d;
      best_width = width;
    }
  }
  return best;
}

double CutPoint(double lo, double hi) { return lo + 0.5 * (hi - lo); }

bool PathTree::Build(const std::vector<std::string>& paths, std::string* why) {
  nodes_.assign(1, Node{});
  for (std::size_t i = 0; i < paths.size(); ++i) {
    int n = 0;
    for (char ch : paths[i]) {
      if (ch != '0' && ch != '1') {
        *why = "path '" + paths[i] + "' has a character other than 0 and 1";
        return false;
      }
      if (nodes_[n].leaf >= 0) {
        *why = "leaf '" + paths[i] + "' lies inside another leaf";
        return false;
      }
      const int side = ch - '0';
      if (nodes_[n].child[side] < 0) {
        nodes_[n].child[side] = static_cast<int>(nodes_.size());
        Node child;
        child.depth = nodes_[n].depth + 1;
        nodes_.push_back(child);
      }
      n = nodes_[n].child[side];
    }
    if (nodes_[n].leaf >= 0 || nodes_[n].child[0] >= 0 || nodes_[n].child[1] >= 0) {
      *why = "leaf '" + paths[i] + "' repeats or contains another leaf";
      return false;
    }
    nodes_[n].leaf = static_cast<long long>(i);
  }
  return true;
}

namespace {

// Adds 2^(−depth) to a fixed-point number with `bits` fraction bits, stored as 32-bit limbs,
// least significant first (limb count covers bits + 1 integer bits).
void AddPowerOfHalf(std::vector<std::uint32_t>* limbs, int bits, int depth) {
  int bit = bits - depth;  // the position of 2^(−depth)
  std::uint64_t carry = std::uint64_t{1} << (bit % 32);
  for (std::size_t k = bit / 32; k < limbs->size() && carry != 0; ++k) {
    const std::uint64_t s = static_cast<std::uint64_t>((*limbs)[k]) + carry;
    (*limbs)[k] = static_cast<std::uint32_t>(s);
    carry = s >> 32;
  }
}

}  // namespace

bool PathTree::Covers(std::string* why) const {
  int max_depth = 0;
  bool any_leaf = false;
  for (const Node& n : nodes_) {
    if (n.leaf >= 0) {
      any_leaf = true;
    } else if (n.child[0] < 0 || n.child[1] < 0) {
      *why = "an inner node at depth " + std::to_string(n.depth) +
             " lacks a child: part of the root is in no leaf";
      return false;
    }
    max_depth = std::max(max_depth, n.depth);
  }
  if (!any_leaf) {
    *why = "no leaf";
    return false;
  }
  // The Kraft sum, exactly: Σ 2^(max_depth − len) must equal 2^max_depth.
  std::vector<std::uint32_t> sum(max_depth / 32 + 2, 0);
  for (const Node& n : nodes_) {
    if (n.leaf >= 0) AddPowerOfHalf(&sum, max_depth, n.depth);
  }
  std::vector<std::uint32_t> one(sum.size(), 0);
  one[max_depth / 32] = std::uint32_t{1} << (max_depth % 32);
  if (sum != one) {
    *why = "the Kraft sum of the leaves is not 1";
    return false;
  }
  return true;
}

bool PathTree::ForEachLeaf(const DBox& root, const std::vector<int>& branched,
                           const std::function<void(std::size_t, const DBox&)>& visit,
                           std::string* why) const {
  std::vector<std::pair<int, DBox>> stack{{0, root}};
  while (!stack.empty()) {
    auto [n, box] = std::move(stack.back());
    stack.pop_back();
    const Node& node = nodes_[n];
    if (node.leaf >= 0) {
      visit(static_cast<std::size_t>(node.leaf), box);
      continue;
    }
    const int d = CutDimension(box, branched);
    const double cut = CutPoint(box.lo[d], box.hi[d]);
    if (!(box.lo[d] <= cut && cut <= box.hi[d])) {
      *why = "a cut falls outside its interval";
      return false;
    }
    DBox upper = box;
    upper.lo[d] = cut;
    box.hi[d] = cut;
    // Lower half first: the leaves are visited in path order.
    if (node.child[1] >= 0) stack.emplace_back(node.child[1], std::move(upper));
    if (node.child[0] >= 0) stack.emplace_back(node.child[0], std::move(box));
  }
  return true;
}

}  // namespace lyapac::recheck
