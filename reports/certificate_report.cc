#include "reports/certificate_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "lyapunov/bisection.h"
#include "reports/run_directory.h"
#include "ur/calibration.h"

namespace lyapac::reports {

namespace {

std::string G(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

std::string Vec(const Vector6d& v) {
  std::string s = "[";
  for (int i = 0; i < 6; ++i) s += (i ? ", " : "") + G(v[i]);
  return s + "]";
}

std::string Counts(const char* what, const lyapunov::SearchCounts& n) {
  return std::string("| ") + what + " | " + std::to_string(n.explored) + " | " +
         std::to_string(n.proved) + " | " + std::to_string(n.excluded) + " | " +
         std::to_string(n.below_barrier) + " | " + std::to_string(n.undecided) + " | " +
         std::to_string(n.failed) + " | " + std::to_string(n.max_depth_reached) + " |\n";
}

std::string Rad(double x) {
  char b[48];
  std::snprintf(b, sizeof b, "%.4g rad", x);
  return b;
}

std::string JointName(int j) {
  return "q" + std::to_string(j + 1) + " (" + std::string(ur::CalibrationJointNames()[j]) + ")";
}

// The (P1) leaf q descends to (lyapunov/bisection.h, as InCertifiedRegion): its index in
// c.joint_leaves and path; −1 when no leaf covers it.
int LeafOf(const lyapunov::Certificate& c, const Vector6d& q, std::string* path) {
  std::unordered_map<std::string, int> leaf;
  for (std::size_t i = 0; i < c.joint_leaves.path.size(); ++i) {
    leaf.emplace(c.joint_leaves.path[i], static_cast<int>(i));
  }
  if (c.branched_joints.empty()) return -1;
  Vector6d lo = c.region.q_min_rad, hi = c.region.q_max_rad;
  path->clear();
  for (int depth = 0; depth <= 64; ++depth) {
    if (const auto it = leaf.find(*path); it != leaf.end()) return it->second;
    const int d =
        lyapunov::WidestBranchedDimension(c.branched_joints, [&](int j) { return hi[j] - lo[j]; });
    const double mid = lyapunov::BisectionPoint(lo[d], hi[d]);
    if (lyapunov::GoesToLowerHalf(q[d], mid)) {
      hi[d] = mid;
      *path += '0';
    } else {
      lo[d] = mid;
      *path += '1';
    }
  }
  return -1;
}

const char* LeafStatusName(char code) {
  switch (code) {
    case 'x':
      return "excluded: σ_min < s at its midpoint";
    case 'u':
      return "undecided: σ_min ≥ s neither proved nor refuted within the budget";
    case 'b':
      return "below the barrier: h < h_min proved on its box";
    case 'f':
      return "failed";
    default:
      return "not proved";
  }
}

// What fails at an uncovered step: the joints outside the box, else ‖e‖ > E, else the leaf.
std::string WhyStepUncovered(const lyapunov::Certificate& c, const lyapunov::RunCoverage& r,
                             const std::vector<certify::RunState>& states, std::size_t k) {
  const certify::RunState& x = states[k];
  const Vector6d& lo = c.region.q_min_rad;
  const Vector6d& hi = c.region.q_max_rad;
  std::string why;
  for (int j = 0; j < kNumJoints; ++j) {
    if (x.q[j] >= lo[j] && x.q[j] <= hi[j]) continue;
    const bool below = x.q[j] < lo[j];
    // The furthest this joint goes until the run is covered again.
    std::size_t far_k = k;
    for (std::size_t i = k; i < states.size() && r.step_status[i] == '-'; ++i) {
      if (below ? states[i].q[j] < states[far_k].q[j] : states[i].q[j] > states[far_k].q[j]) {
        far_k = i;
      }
    }
    why += std::string(why.empty() ? "" : "; ") + JointName(j) + " = " + Rad(x.q[j]) +
           " leaves the joint box [" + Rad(lo[j]) + ", " + Rad(hi[j]) + "] " +
           (below ? "below its lower" : "above its upper") + " bound " + Rad(below ? lo[j] : hi[j]);
    if (far_k != k) {
      why += ", and reaches " + Rad(states[far_k].q[j]) + " at step " + std::to_string(far_k);
    }
  }
  if (!why.empty()) return why;
  if (!(x.e_norm <= c.region.error_max_m)) {
    return "‖e‖ = " + G(x.e_norm) + " m > E = " + G(c.region.error_max_m) + " m";
  }
  std::string path;
  const int leaf = LeafOf(c, x.q, &path);
  if (leaf < 0) return "q is in the joint box but in no recorded (P1) leaf";
  return "q is in the joint box but in the (P1) leaf `" + path + "`, which is not proved (" +
         LeafStatusName(c.joint_leaves.status[static_cast<std::size_t>(leaf)]) + ")";
}

std::string RunsSection(const lyapunov::Certificate& c, const std::vector<std::string>& reasons) {
  std::string s = "## Runs against the region (reported, not proved)\n\n";
  if (c.runs.empty()) return s + "No run was recorded.\n\n";
  s += "A step is covered when q is in the certified region and ‖e‖ ≤ E (inside the ball ‖e‖ < ρ_b "
       "too: the ball's invariance needs the filter's feasibility, proved on the region). All runs "
       "covered: " +
       std::string(c.runs_covered ? "**yes**" : "**no**") + ".\n\n";
  s += "| controller | steps | in region | in ball | uncovered | enters at | uncovered after "
       "entry | covered |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  for (const auto& r : c.runs) {
    s +=
        "| " + r.controller + " | " + std::to_string(r.step_status.size()) + " | " +
        std::to_string(r.steps_in_region) + " | " + std::to_string(r.steps_in_ball) + " | " +
        std::to_string(r.steps_uncovered) + " | " +
        (r.entry_step >= 0 ? "step " + std::to_string(r.entry_step) + ", t = " + G(r.entry_s) + " s"
                           : std::string("never")) +
        " | " + std::to_string(r.uncovered_steps_after) + " | " + (r.covered ? "yes" : "no") +
        " |\n";
  }
  for (const std::string& why : reasons) {
    if (!why.empty()) s += "\n" + why + "\n";
  }
  if (c.volume.samples > 0) {
    const lyapunov::RegionVolume& v = c.volume;
    char line[512];
    std::snprintf(line, sizeof line,
                  "\nRegion volume (sampled, not proved): of %lld joint vectors drawn uniformly "
                  "from the joint box (seed %llu), %lld have σ_min(J_pos) ≥ s; **%.2f %%** of "
                  "those lie in the certified region (95 %% interval %.2f–%.2f %%), %.2f %% of "
                  "all.\n",
                  v.samples, static_cast<unsigned long long>(v.seed), v.regular, 100.0 * v.fraction,
                  100.0 * v.fraction_lo, 100.0 * v.fraction_hi,
                  100.0 * static_cast<double>(v.proved) / static_cast<double>(v.samples));
    s += line;
  }
  if (c.rate.computed && !c.rate.holds) {
    s += "\nCertified rate: none (" + c.rate.why_not + ").\n";
  } else if (c.rate.computed) {
    const lyapunov::CertifiedRate& t = c.rate;
    s += "\nCertified rate: from the scenario's start (‖e‖ = " + G(t.from_error_m) +
         " m), y(k+1) ≤ " +
         (c.filter.decrease_step > 0.0
              ? "max(√(1 − α) y(k), y(k) − δ), δ = " + G(c.filter.decrease_step) + ","
              : std::string("√(1 − α) y(k)")) +
         " on every step in the region above the ball gives ‖e‖ ≤ " + G(t.target_m) +
         " m after at most " + std::to_string(t.steps) + " steps: **t_cert = " + G(t.t_cert_s) +
         " s**, for a run that stays in the region with the actuator inside W. The offline run "
         "itself: " +
         (std::isnan(t.measured_s) ? std::string("never") : G(t.measured_s) + " s") +
         (std::isnan(t.measured_s) || !(t.measured_s > 0.0)
              ? std::string()
              : " (t_cert / measured = " + G(t.t_cert_s / t.measured_s) + ")") +
         ".\n";
  }
  return s + "\n";
}

std::string RegionSection(const lyapunov::Certificate& c) {
  const auto& r = c.region;
  std::string s = "## Region\n\n";
  s += "- joint box: q_min = " + Vec(r.q_min_rad) + " rad, q_max = " + Vec(r.q_max_rad) +
       " rad (joints held fixed, σ_min(J_pos) does not depend on them:";
  for (int j : c.fixed_joints) s += " " + std::to_string(j + 1);
  s += ")\n";
  s += "- the certified region is, by definition, the union of the " +
       std::to_string(c.joint_counts.proved) +
       " proved (P1) leaves, on each of which σ_min(J_pos) ≥ s = " + G(r.sigma_min_m) +
       " m/rad is proved: a sound inner approximation of {q in the box : σ_min(J_pos(q)) ≥ s}. " +
       std::to_string(c.joint_counts.excluded) + " excluded leaves (midpoint σ_min < s) and " +
       std::to_string(c.joint_counts.undecided) +
       " undecided leaves are not part of it (membership: lyapunov::InCertifiedRegion)\n";
  if (c.filter.barrier) {
    s += "- the filter's singularity barrier h = 1/tr((J_pos J_posᵀ)⁻¹) ≥ h_min = " +
         G(c.filter.barrier_h_min) + " (γ = " + G(c.filter.barrier_gamma) +
         ", K = " + G(c.filter.barrier_hessian_bound) + "): the whole box is resolved, " +
         std::to_string(c.joint_counts.below_barrier) +
         " leaves have h < h_min proved; every leaf proved or below the barrier, so every q "
         "of the box with h(q) ≥ h_min is in the region: " +
         (c.barrier_region_complete ? "yes" : "no") + "\n";
  }
  s += "- error: ρ_b = " + G(c.radius_m) + " m ≤ ‖e‖ ≤ E = " + G(r.error_max_m) + " m\n";
  s += "- reference (" + r.reference_type + "): ‖G(k)‖ ≤ " + G(r.G_max_m) + " m (" + r.G_max_how +
       "), ‖ẋ_d‖ ≤ " + G(r.reference_speed_bound_m_s) + " m/s, ‖ẍ_d‖ ≤ " +
       G(r.reference_accel_bound_m_s2) + " m/s²\n";
  s += "- filter: T = " + G(c.filter.sample_time_s) + " s, α = " + G(c.filter.alpha) +
       ", c_f = " + G(c.filter.c) + ", H_f = " + G(c.filter.H_m) +
       " m, b_f = " + G(c.filter.b_floor) + ", margins " + G(c.filter.margin_rel) + " (rel), " +
       G(c.filter.margin_abs) + " (abs); model " + std::string(ur::ToString(c.model.type)) +
       ", frame " + std::string(ur::ToString(c.model.frame)) + "\n\n";
  return s;
}

std::string FailureSection(const lyapunov::CertificateFailure& f) {
  if (!f.present) return "";
  std::string s = "## First failure\n\n- obligation: " + f.obligation + "\n- leaf: `" +
                  (f.path.empty() ? "-" : f.path) + "`\n- " + f.message + "\n";
  if (!f.box_lo.empty()) {
    s += "- box:";
    for (std::size_t i = 0; i < f.box_lo.size(); ++i) {
      s += " [" + G(f.box_lo[i]) + ", " + G(f.box_hi[i]) + "]";
    }
    s += "\n";
  }
  s += "- numbers: `" + f.numbers.dump() + "`\n\n";
  return s;
}

}  // namespace

std::string UncoveredRunReason(const lyapunov::Certificate& c, const lyapunov::RunCoverage& r,
                               const std::vector<certify::RunState>& states) {
  if (r.covered) return "";
  const std::string& st = r.step_status;
  // The first uncovered step after the entry; the first step when the run never enters.
  std::size_t k = 0;
  if (r.entry_step >= 0) {
    k = static_cast<std::size_t>(r.entry_step);
    while (k < st.size() && st[k] != '-') ++k;
  }
  std::string s = "Run " + r.controller + " is not covered: ";
  if (k >= st.size()) {
    s += "it has no step";
  } else {
    s += (r.entry_step >= 0 ? "its first uncovered step after the entry is step "
                            : "it never enters the region; at its first step, step ") +
         std::to_string(k) + " (t = " + G(r.t0_s + static_cast<double>(k) * r.sample_time_s) +
         " s)";
    if (states.size() == st.size()) {
      s += ", " + WhyStepUncovered(c, r, states, k);
    } else {
      s += " (the run's states are not in the certificate: `lyapac certify` on the scenario names "
           "the joint)";
    }
  }
  return s + ". " + std::to_string(r.steps_uncovered) + " of " + std::to_string(st.size()) +
         " steps are uncovered. The run is reported, not proved: the certificate's verdict does "
         "not depend on it; `--expect runs_covered=holds` makes the exit status fail on it.";
}

std::string CertificateMarkdown(const lyapunov::Certificate& c,
                                const std::vector<std::string>& run_reasons) {
  std::string s = "# Certificate of the verified controller `ac-certified`\n\n";
  s += std::string("**") + (c.holds ? "HOLDS" : "DOES NOT HOLD") + "**: " + c.statement + "\n\n";
  s += "The filter's guarantee holds for any actor output: nothing below depends on the network "
       "weights. Interval arithmetic with outward rounding; re-check with `lyapac certify --check "
       "certificate.json` (MPFI).\n\n";
  s += RegionSection(c);
  s += "## Constants (P0)\n\n| constant | value | bound | how |\n| --- | --- | --- | --- |\n";
  for (const auto& k : c.constants) {
    s += "| " + k.name + " | " + G(k.value) + " | " + k.bound + " | " + k.how + " |\n";
  }
  s += std::string("\nc_f ≥ c_rig: ") + (c.filter_covers_remainder ? "yes" : "no") +
       (c.filter_covers_remainder ? " — (P3) reduces to β < b ≤ y" : "") +
       "; invariant ball proved: " + (c.invariant_ball_proved ? "yes" : "no") + "\n\n";
  s += "## Searches\n\n| search | explored | proved | excluded | below barrier | undecided | "
       "failed | max depth |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
  s += Counts("P1: σ_min over the joint box", c.joint_counts);
  s += Counts("P2, P3: y = ‖Lᵀe‖ ∈ [0, y_max]", c.error_counts);
  s += "\nBudgets: max depth " + std::to_string(c.max_depth) + ", max boxes " +
       std::to_string(c.max_boxes) + ", split depth " + std::to_string(c.split_depth) +
       ", base depth " + std::to_string(c.base_depth) +
       " (beyond it only boxes holding one of the " + std::to_string(c.seeds) +
       " run states are bisected); shard " + std::to_string(c.shard_index) + "/" +
       std::to_string(c.shard_count) + ".\n\n";
  s += RunsSection(c, run_reasons);
  s += FailureSection(c.first_failure);
  if (!c.assumptions.plant.empty()) {
    s += "## Assumptions\n\n- plant: " + c.assumptions.plant +
         "\n- actuator: " + c.assumptions.actuator + "\n\nProved:\n\n";
    for (const auto& x : c.assumptions.proved) s += "- " + x + "\n";
    s += "\nNot proved:\n\n";
    for (const auto& x : c.assumptions.not_proved) s += "- " + x + "\n";
    s += "\n";
  }
  for (const auto& n : c.notes) s += "- note: " + n + "\n";
  s += "\nWall time " + G(c.wall_time_s) + " s; lyapac " + c.git_revision + ".\n";
  return s;
}

void WriteCertificateDirectory(const std::filesystem::path& dir, const lyapunov::Certificate& c,
                               const std::vector<std::string>& run_reasons) {
  RunDirectory run(dir);
  run.Write("certificate.json", lyapunov::ToJson(c).dump(1) + "\n");
  run.Write("certificate.md", CertificateMarkdown(c, run_reasons));
  run.Commit();
}

lyapunov::Certificate ReadCertificate(const std::filesystem::path& path) {
  const std::filesystem::path file =
      std::filesystem::is_directory(path) ? path / "certificate.json" : path;
  const std::string text = ReadInputFile(file);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("'" + file.string() + "': not JSON (" + e.what() + ")");
  }
  return lyapunov::CertificateFromJson(j);
}

std::vector<std::string> UncoveredRunReasons(
    const lyapunov::Certificate& c, const std::vector<certify::RunState>& first_run_states) {
  std::vector<std::string> reasons;
  for (std::size_t i = 0; i < c.runs.size(); ++i) {
    reasons.push_back(UncoveredRunReason(
        c, c.runs[i], i == 0 ? first_run_states : std::vector<certify::RunState>{}));
  }
  return reasons;
}

}  // namespace lyapac::reports
