// ConcludeCertificate and MergeCertificates: what a certificate's leaves and constants prove.
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "certify/certify.h"

namespace lyapac::certify {

using lyapunov::Certificate;
using lyapunov::CertificateFailure;
using nlohmann::json;

namespace {

json Num(double x) {
  if (std::isnan(x)) return nullptr;
  return x;
}

// (P1) fails only on a leaf status other than proved, excluded or undecided (those two are not
// part of the region and not failures: the region is the union of the proved leaves). With the
// filter's barrier every leaf must be proved or below the barrier: an undecided one leaves part of
// {h ≥ h_min} outside the region.
CertificateFailure JointFailure(const Certificate& c) {
  CertificateFailure f;
  const bool barrier = c.filter.barrier;
  const std::size_t i = c.joint_leaves.status.find_first_not_of(barrier ? "pb" : "pxu");
  if (i == std::string::npos) return f;
  f.present = true;
  f.obligation = "P1";
  f.path = c.joint_leaves.path[i];
  const char st = c.joint_leaves.status[i];
  if (!barrier || (st != 'u' && st != 'x')) {
    f.message = std::string("joint leaf status '") + st + "' is none of " +
                (barrier ? "proved, below the barrier" : "proved, excluded, undecided");
    return f;
  }
  const Box box = BoxOfPath(JointRootBox(c.region.q_min_rad, c.region.q_max_rad, c.fixed_joints),
                            c.branched_joints, f.path);
  for (const Interval& x : box) {
    f.box_lo.push_back(x.lo);
    f.box_hi.push_back(x.hi);
  }
  f.message =
      "with the barrier, a leaf where neither σ_min ≥ s nor h < h_min is proved (the box budget "
      "or the depth ran out): {h ≥ h_min} is not proved inside the region; raise --max-boxes or "
      "--max-depth, or widen the gap h_min − s²";
  f.numbers = {{"sigma_lower_m", Num(c.joint_leaves.sigma_lower_m[i])},
               {"depth", static_cast<double>(f.path.size())},
               {"undecided_leaves", static_cast<double>(c.joint_counts.undecided)},
               {"max_boxes", static_cast<double>(c.max_boxes)}};
  return f;
}

CertificateFailure ErrorFailure(const Certificate& c) {
  CertificateFailure f;
  const lyapunov::ErrorLeaves& e = c.error_leaves;
  std::size_t i = e.status.find('f');
  if (i == std::string::npos) i = e.status.find('u');
  if (i == std::string::npos) return f;
  f.present = true;
  const Interval y = BoxOfPath({Interval(0.0, c.y_max)}, {0}, e.path[i])[0];
  const bool p2_ok = e.feasibility_upper[i] < 0.0;
  f.obligation = p2_ok ? "P3" : "P2";
  f.path = e.path[i];
  f.box_lo = {y.lo};
  f.box_hi = {y.hi};
  if (e.status[i] == 'u') {
    f.message = "undecided: the y leaf budget or depth ran out";
  } else if (p2_ok) {
    f.message = "D(y) = β + (c_rig − c_f)⁺ U_box² is not below y: the true V may not decrease";
  } else {
    f.message = "no κ makes the candidate J⁺(G + κe)/T meet the limits and g < 0 at the midpoint";
  }
  f.numbers = {{"y_lo", y.lo},
               {"y_hi", y.hi},
               {"kappa", Num(e.kappa[i])},
               {"U_upper_rad_s", Num(e.U_upper[i])},
               {"qd_min_rad_s", c.constant("qd_min_rad_s")},
               {"feasibility_upper", Num(e.feasibility_upper[i])},
               {"decrease_upper", Num(e.decrease_upper[i])},
               {"c_filter", c.filter.c},
               {"c_rig", c.constant("c_rig")},
               {"G_max_m", c.region.G_max_m},
               {"s", c.region.sigma_min_m}};
  return f;
}

CertificateFailure CoverageFailure(const Certificate& c) {
  CertificateFailure f;
  std::string why;
  if (c.shard_count == 1 && !CheckCoverage(c.joint_leaves.path, &why)) {
    f.present = true;
    f.obligation = "coverage";
    f.message = "joint leaves: " + why;
  } else if (!CheckCoverage(c.error_leaves.path, &why)) {
    f.present = true;
    f.obligation = "coverage";
    f.message = "y leaves: " + why;
  }
  return f;
}

std::string Statement(const Certificate& c) {
  if (!c.holds) {
    return "NOT PROVED: " + c.first_failure.obligation + " — " + c.first_failure.message + ".";
  }
  std::string s =
      "For every q in the certified region — by definition the union of the " +
      std::to_string(c.joint_counts.proved) +
      " proved (P1) leaves (boxes of joints 2-5, and 6 when the tool is off its axis, with the "
      "other joints in the joint box), on which σ_min(J_pos) ≥ s is proved: a sound inner "
      "approximation of {q in the joint box : σ_min(J_pos(q)) ≥ s}; the " +
      std::to_string(c.joint_counts.excluded) + " excluded (midpoint σ_min < s) and " +
      std::to_string(c.joint_counts.undecided) +
      " undecided leaves are not part of it — every reference step ‖G(k)‖ ≤ G_max, every "
      "error ρ_b ≤ ‖e‖ ≤ E and ANY actor output û (the filter's guarantee does not depend on the "
      "network weights), the filter's command u gives V(e(k+1)) < V(e(k)) for the true plant "
      "(FK at q + T u), V = ½‖Lᵀe‖².";
  if (c.barrier_region_complete) {
    s += " With the filter's singularity barrier: every (P1) leaf is proved or has h = "
         "1/tr((J_pos J_posᵀ)⁻¹) < h_min proved (" +
         std::to_string(c.joint_counts.below_barrier) +
         " leaves), so every q of the joint box with h(q) ≥ h_min lies in the region (that h "
         "stays ≥ h_min from step to step is the filter's barrier, not proved here).";
  }
  if (c.invariant_ball_proved) {
    s += " For ‖e‖ < ρ_b, V(e(k+1)) ≤ max((1 − α) V(e(k)), ½ b_f²): the ball is invariant.";
  }
  if (c.shard_count > 1) {
    s += " (This shard covers only its subtrees: merge with certify-merge.)";
  }
  return s;
}

}  // namespace

void ConcludeCertificate(Certificate* c) {
  CertificateFailure f;
  if (c->first_failure.present && c->first_failure.obligation == "P0") f = c->first_failure;
  if (!f.present) f = JointFailure(*c);
  if (!f.present) f = ErrorFailure(*c);
  if (!f.present) f = CoverageFailure(*c);
  c->first_failure = f;
  c->holds = !f.present;
  c->barrier_region_complete =
      c->filter.barrier && c->joint_leaves.status.find_first_not_of("pb") == std::string::npos;
  c->invariant_ball_proved = c->holds && c->filter_covers_remainder;
  c->statement = Statement(*c);
  c->volume = SampleRegionVolume(*c, c->volume.samples, c->volume.seed);
  c->runs_covered = !c->runs.empty();
  for (lyapunov::RunCoverage& r : c->runs) {
    lyapunov::SummarizeRunCoverage(&r);
    c->runs_covered = c->runs_covered && r.covered;
  }
  // The certified rate from the start: the lemma needs the proof and the start in the region.
  lyapunov::CertifiedRate& t = c->rate;
  t.holds = false;
  t.why_not.clear();
  if (!t.computed) return;
  if (!c->holds) {
    t.why_not = "the certificate does not hold";
  } else if (c->runs.empty() || c->runs.front().step_status.empty() ||
             c->runs.front().step_status.front() == '-') {
    t.why_not = "the scenario's start is outside the certified region";
  } else {
    t.holds = true;
  }
}

namespace {

// Fields every shard must share, as JSON (compared exactly).
json SharedPart(const Certificate& c) {
  json j = lyapunov::ToJson(c);
  json s = {{"model", j["model"]},         {"filter", j["filter"]},         {"region", j["region"]},
            {"constants", j["constants"]}, {"error", j["search"]["error"]}, {"notes", j["notes"]},
            {"count", c.shard_count}};
  json q = j["search"]["joints"];
  q.erase("counts");
  q.erase("leaves");
  s["joints"] = q;
  return s;
}

// A step is in the region when it is in a proved leaf of any shard.
void MergeRuns(const std::vector<const Certificate*>& shards, Certificate* m) {
  for (std::size_t r = 0; r < m->runs.size(); ++r) {
    std::string& status = m->runs[r].step_status;
    for (const Certificate* s : shards) {
      if (s->runs.size() != m->runs.size() || s->runs[r].step_status.size() != status.size()) {
        throw std::invalid_argument("certify-merge: the shards' runs differ");
      }
      for (std::size_t k = 0; k < status.size(); ++k) {
        if (s->runs[r].step_status[k] == 'r') status[k] = 'r';
      }
    }
  }
}

}  // namespace

Certificate MergeCertificates(const std::vector<Certificate>& shards) {
  if (shards.empty()) throw std::invalid_argument("certify-merge: expected at least one shard");
  std::vector<const Certificate*> by_index(shards.size(), nullptr);
  const json shared = SharedPart(shards[0]);
  for (const Certificate& s : shards) {
    if (s.shard_count != static_cast<int>(shards.size()) || s.shard_index < 0 ||
        s.shard_index >= s.shard_count || by_index[s.shard_index] != nullptr) {
      throw std::invalid_argument(
          "certify-merge: expected shards 0 … " + std::to_string(shards.size() - 1) + " of " +
          std::to_string(shards.size()) + " once each, got shard " + std::to_string(s.shard_index) +
          "/" + std::to_string(s.shard_count));
    }
    const json mine = SharedPart(s);
    for (const auto& [key, value] : shared.items()) {
      if (mine[key] != value) {
        throw std::invalid_argument("certify-merge: shard " + std::to_string(s.shard_index) +
                                    " differs in '" + key + "'");
      }
    }
    by_index[s.shard_index] = &s;
  }
  Certificate m = *by_index[0];
  struct Leaf {
    std::string path;
    char status;
    double sigma;
  };
  std::vector<Leaf> leaves;
  m.joint_counts = {};
  m.subtrees.clear();
  m.wall_time_s = 0.0;
  for (const Certificate* s : by_index) {
    for (std::size_t i = 0; i < s->joint_leaves.path.size(); ++i) {
      leaves.push_back(
          {s->joint_leaves.path[i], s->joint_leaves.status[i], s->joint_leaves.sigma_lower_m[i]});
    }
    m.joint_counts.explored += s->joint_counts.explored;
    m.joint_counts.proved += s->joint_counts.proved;
    m.joint_counts.failed += s->joint_counts.failed;
    m.joint_counts.undecided += s->joint_counts.undecided;
    m.joint_counts.excluded += s->joint_counts.excluded;
    m.joint_counts.below_barrier += s->joint_counts.below_barrier;
    m.joint_counts.max_depth_reached =
        std::max(m.joint_counts.max_depth_reached, s->joint_counts.max_depth_reached);
    m.subtrees.insert(m.subtrees.end(), s->subtrees.begin(), s->subtrees.end());
    m.wall_time_s += s->wall_time_s;
  }
  std::sort(leaves.begin(), leaves.end(),
            [](const Leaf& a, const Leaf& b) { return a.path < b.path; });
  std::sort(m.subtrees.begin(), m.subtrees.end());
  m.joint_leaves = {};
  for (const Leaf& l : leaves) {
    m.joint_leaves.path.push_back(l.path);
    m.joint_leaves.status.push_back(l.status);
    m.joint_leaves.sigma_lower_m.push_back(l.sigma);
  }
  m.shard_index = 0;
  m.shard_count = 1;
  MergeRuns(by_index, &m);
  lyapunov::BuildRegionIndex(&m);
  if (m.first_failure.present && m.first_failure.obligation != "P0") m.first_failure = {};
  ConcludeCertificate(&m);
  return m;
}

}  // namespace lyapac::certify
