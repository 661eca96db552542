// The certified region of a certificate: the (P1) leaf index, the membership lookup and the
// run coverage summary (lyapunov/certificate.h).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "lyapunov/bisection.h"
#include "lyapunov/certificate.h"

namespace lyapac::lyapunov {

void BuildRegionIndex(Certificate* c) {
  RegionIndex& x = c->region_index;
  x.child.assign(1, {-1, -1});
  x.status.assign(1, '\0');
  const JointLeaves& L = c->joint_leaves;
  for (std::size_t i = 0; i < L.path.size(); ++i) {
    int n = 0;
    for (char ch : L.path[i]) {
      if ((ch != '0' && ch != '1') || x.status[n] != '\0') {  // bad path, or below a leaf
        x = {};
        return;
      }
      const int b = ch == '1' ? 1 : 0;
      if (x.child[n][b] < 0) {
        x.child[n][b] = static_cast<int>(x.child.size());
        x.child.push_back({-1, -1});
        x.status.push_back('\0');
      }
      n = x.child[n][b];
    }
    if (x.status[n] != '\0' || x.child[n][0] >= 0 || x.child[n][1] >= 0) {  // a duplicate/prefix
      x = {};
      return;
    }
    x.status[n] = i < L.status.size() ? L.status[i] : '?';
  }
}

namespace {

// The current box of the descent (fixed joints are points; they are never split).
struct DescentBox {
  double lo[kNumJoints], hi[kNumJoints];
  DescentBox(const Certificate& c) {  // NOLINT: implicit for brevity below
    for (int i = 0; i < kNumJoints; ++i) {
      lo[i] = c.region.q_min_rad[i];
      hi[i] = c.region.q_max_rad[i];
    }
    for (int i : c.fixed_joints) lo[i] = hi[i] = 0.0;
  }
  // Bisects toward q; returns 0 for the lower half, 1 for the upper.
  int Step(const std::vector<int>& branched, const Vector6d& q) {
    const int d = WidestBranchedDimension(branched, [this](int k) { return hi[k] - lo[k]; });
    const double mid = BisectionPoint(lo[d], hi[d]);
    if (GoesToLowerHalf(q[d], mid)) {
      hi[d] = mid;
      return 0;
    }
    lo[d] = mid;
    return 1;
  }
};

bool IndexUsable(const Certificate& c) {
  const RegionIndex& x = c.region_index;
  return !x.child.empty() && x.child.size() == x.status.size() &&
         (x.child.size() > 1 || c.joint_leaves.path.size() == 1);
}

}  // namespace

bool InCertifiedRegion(const Certificate& c, const Vector6d& q) {
  for (int i = 0; i < kNumJoints; ++i) {
    if (!(q[i] >= c.region.q_min_rad[i] && q[i] <= c.region.q_max_rad[i])) return false;
  }
  if (c.branched_joints.empty()) return false;
  if (IndexUsable(c)) {
    const RegionIndex& x = c.region_index;
    DescentBox box(c);
    int n = 0;
    while (x.status[n] == '\0') {
      n = x.child[n][box.Step(c.branched_joints, q)];
      if (n < 0) return false;  // a shard: this part of the tree is not in it
    }
    return x.status[n] == ToChar(LeafStatus::kProved);
  }
  // No index: the leaf whose path is q's descent (at most one, the paths being prefix-free).
  const JointLeaves& L = c.joint_leaves;
  for (std::size_t i = 0; i < L.path.size(); ++i) {
    DescentBox box(c);
    bool on_path = true;
    for (char ch : L.path[i]) {
      if (box.Step(c.branched_joints, q) != (ch == '1' ? 1 : 0)) {
        on_path = false;
        break;
      }
    }
    if (on_path) return L.status[i] == ToChar(LeafStatus::kProved);
  }
  return false;
}

long long CertifiedSteps(const controller::LyapunovFilterConstants& filter, double e0_m,
                         double target_m) {
  if (!(target_m > filter.ball_radius_m) || !(e0_m >= 0.0) || !(filter.alpha > 0.0) ||
      !(filter.alpha < 1.0) || !(filter.decrease_step >= 0.0)) {
    throw std::invalid_argument(
        "CertifiedSteps: expected target > rho_b, e0 >= 0, 0 < alpha < 1, decrease_step >= 0");
  }
  const long long d = filter.latency_periods;
  const double ratio = std::sqrt(filter.lambda_max_Q / filter.lambda_min_Q) * e0_m / target_m;
  if (!(ratio > 1.0)) return d;
  if (!(filter.decrease_step > 0.0)) {
    const double n = 2.0 * std::log(ratio) / -std::log1p(-filter.alpha);
    return static_cast<long long>(std::ceil(n)) + 1 + d;
  }
  // The cap (certificate.h): in units of y_t = √λ_min target, y0/y_t = ratio, δ/y_t = s.
  const double s = filter.decrease_step / (std::sqrt(filter.lambda_min_Q) * target_m);
  const double one_minus_r =
      filter.alpha / (1.0 + std::sqrt(1.0 - filter.alpha));  // no cancellation
  const double y_star = (s / one_minus_r) * (1.0 + 1e-12);   // Ŷ ≥ y* (relative), rounding
  const double n1 = ratio > y_star ? std::ceil((ratio - y_star) / s * (1.0 + 1e-12)) : 0.0;
  const double from = std::min(ratio, y_star);
  const double n2 = from > 1.0 ? std::ceil(std::log(from) / -std::log1p(-s / y_star)) : 0.0;
  return static_cast<long long>(n1 + n2) + 1 + d;
}

void SummarizeRunCoverage(RunCoverage* r) {
  const std::string& s = r->step_status;
  const long long n = static_cast<long long>(s.size());
  r->steps_in_region = r->steps_in_ball = r->steps_uncovered = 0;
  long long last_uncovered = -1, first_covered = -1;
  for (long long k = 0; k < n; ++k) {
    if (s[k] == 'r') ++r->steps_in_region;
    if (s[k] == 'b') ++r->steps_in_ball;
    if (s[k] != 'r' && s[k] != 'b') {
      ++r->steps_uncovered;
      last_uncovered = k;
    } else if (first_covered < 0) {
      first_covered = k;
    }
  }
  r->uncovered_steps_after = 0;
  for (long long k = first_covered < 0 ? n : first_covered; k < n; ++k) {
    if (s[k] != 'r' && s[k] != 'b') ++r->uncovered_steps_after;
  }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r->entry_step = first_covered;
  r->entry_s = first_covered >= 0 ? r->t0_s + first_covered * r->sample_time_s : nan;
  r->covered = first_covered >= 0 && r->uncovered_steps_after == 0;
  r->covered_from_step = last_uncovered + 1 < n ? last_uncovered + 1 : -1;
  r->covered_from_s =
      r->covered_from_step >= 0 ? r->t0_s + r->covered_from_step * r->sample_time_s : nan;
}

}  // namespace lyapac::lyapunov
