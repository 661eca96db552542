#include "verify/claims.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <string>

#include "verify/checks.h"

namespace lyapac::verify {

namespace {

// ---- Evidence text ----

std::string Fmt(const char* f, double a) {
  char b[64];
  std::snprintf(b, sizeof b, f, a);
  return b;
}
std::string Frac(const Fraction& f) {
  char b[160];
  std::snprintf(b, sizeof b, "%lld/%lld (%.6f, 95%% Wilson [%.6f, %.6f])",
                static_cast<long long>(f.count), static_cast<long long>(f.total), f.value, f.lo,
                f.hi);
  return b;
}

// The summary over all samplers, or nullptr (no sweep).
const SweepSummary* AllSamples(const VerifyOutcome& o) {
  return o.summaries.empty() ? nullptr : &o.summaries.front();
}

// The best falsification result for an objective, and its file.
const Counterexample* BestFound(const VerifyOutcome& o, FalsifyObjective obj, std::string* file) {
  if (!o.falsification) return nullptr;
  const Counterexample* best = nullptr;
  for (size_t i = 0; i < o.falsification->best.size(); ++i) {
    const auto& c = o.falsification->best[i];
    if (c.objective != obj) continue;
    if (!best || c.value > best->value) {
      best = &c;
      if (file) *file = i < o.counterexample_files.size() ? o.counterexample_files[i] : "";
    }
  }
  return best;
}

// ---- Claims ----

bool JudgeAssumption1(const VerifyOutcome& o, Verdict* v) {
  const lyapunov::DesignConstants& c = o.constants;
  const TrajectoryCheckSummary* tr = o.trajectory ? &*o.trajectory : nullptr;
  const bool samples_ok = o.max_sample_J_norm <= c.lambda_J * (1.0 + 1e-12);
  const bool traj_ok = !tr || tr->assumption1_holds;
  v->status = samples_ok && traj_ok ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence = "max ‖J‖ over the samples " + Fmt("%.9g", o.max_sample_J_norm) +
                (tr ? ", along the run " + Fmt("%.9g", tr->max_J_norm) : std::string()) +
                ", against λ_J = " + Fmt("%.9g", c.lambda_J) +
                " m/rad; λ_J is the max over the joint box (sampling + NLopt refinement)";
  return true;
}

bool JudgeGammaCondition(const VerifyOutcome& o, Verdict* v) {
  const lyapunov::DesignConstants& c = o.constants;
  v->status = std::isfinite(c.gamma_min) && c.gamma > c.gamma_min ? VerdictStatus::kHolds
                                                                  : VerdictStatus::kFails;
  v->evidence = "Γ used = " + Fmt("%.12g", c.gamma) +
                " against the smallest Γ = " + Fmt("%.12g", c.gamma_min) +
                " (the paper gives no value); K_J = " + Fmt("%.6g", c.K_J);
  return true;
}

bool JudgeCriticLawActs(const VerifyOutcome& o, Verdict* v) {
  const SweepSummary* all = AllSamples(o);
  if (!all) return false;
  v->status = all->law_inactive.count == 0 ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence = "law inactive (‖G − G_d‖ ≤ 10⁻¹² m) in " + Frac(all->law_inactive) + " samples";
  return true;
}

bool JudgeTraceCondition(const VerifyOutcome& o, Verdict* v) {
  const SweepSummary* all = AllSamples(o);
  if (!all) return false;
  if (all->trace_condition.total == 0) {
    v->status = VerdictStatus::kNotApplicable;
    v->evidence =
        "the law never acts (G − G_d = 0 in every sample): the trace term is zero trivially";
  } else {
    v->status = all->trace_condition.count == all->trace_condition.total ? VerdictStatus::kHolds
                                                                         : VerdictStatus::kFails;
    v->evidence = "|residual| ≤ 10⁻⁶ |2(G − G_d)ᵀe(k+1)| in " + Frac(all->trace_condition) +
                  " active samples; max relative residual " +
                  Fmt("%.3g", all->max_trace_rel_residual);
  }
  return true;
}

bool JudgeBound21(const VerifyOutcome& o, Verdict* v) {
  const SweepSummary* all = AllSamples(o);
  if (!all) return false;
  std::string file;
  const Counterexample* ce = BestFound(o, FalsifyObjective::kBoundViolation, &file);
  const bool sample_fail = all->bound_holds.count < all->bound_holds.total;
  const bool search_fail = ce && ce->violates;
  v->status = sample_fail || search_fail ? VerdictStatus::kFails : VerdictStatus::kHolds;
  v->evidence = "holds in " + Frac(all->bound_holds) + " samples; worst sampled margin " +
                Fmt("%.6g", all->worst_margin) + " (sample " +
                std::to_string(all->worst_margin_index) + ")";
  if (ce)
    v->evidence +=
        "; falsification best margin " + Fmt("%.6g", ce->value) + " (" + ce->method + ")";
  if (sample_fail) {
    v->evidence += "; of the " + std::to_string(all->bound_holds.total - all->bound_holds.count) +
                   " sampled violations, " + std::to_string(all->violations_explained_by_factor) +
                   " satisfy (21) re-derived with (25)'s factor 2 corrected (diagnostic)";
  }
  if (v->status == VerdictStatus::kFails) v->counterexample_file = file;
  return true;
}

bool JudgeUubDecrease(const VerifyOutcome& o, Verdict* v) {
  const SweepSummary* all = AllSamples(o);
  if (!all) return false;
  const lyapunov::DesignConstants& c = o.constants;
  std::string file;
  const Counterexample* ce = BestFound(o, FalsifyObjective::kIncreaseOutsideUub, &file);
  if (all->outside_uub == 0) {
    v->status = VerdictStatus::kNotApplicable;
    v->evidence = "no sample outside the UUB set";
    return true;
  }
  const bool fail =
      all->decreasing_outside_uub.count < all->decreasing_outside_uub.total || (ce && ce->violates);
  v->status = fail ? VerdictStatus::kFails : VerdictStatus::kHolds;
  v->evidence = "ΔL_c < 0 in " + Frac(all->decreasing_outside_uub) +
                " samples outside the UUB set (r_e = " + Fmt("%.6g", c.r_e) +
                " m, r_ue = " + Fmt("%.6g", c.r_ue) + " rad/s); worst ΔL_c outside " +
                Fmt("%.6g", all->worst_dL_outside) + " (sample " +
                std::to_string(all->worst_dL_outside_index) + ")";
  if (ce) v->evidence += "; falsification best " + Fmt("%.6g", ce->value) + " (" + ce->method + ")";
  if (fail) v->counterexample_file = file;
  return true;
}

bool JudgeTrajectoryDecrease(const VerifyOutcome& o, Verdict* v) {
  if (!o.trajectory) return false;
  const TrajectoryCheckSummary* tr = &*o.trajectory;
  if (tr->decreasing_outside_uub.total == 0) {
    v->status = VerdictStatus::kNotApplicable;
    v->evidence = "the run never leaves the UUB set";
    return true;
  }
  v->status = tr->decreasing_outside_uub.count == tr->decreasing_outside_uub.total
                  ? VerdictStatus::kHolds
                  : VerdictStatus::kFails;
  v->evidence = "ΔL_c < 0 in " + Frac(tr->decreasing_outside_uub) + " steps outside the UUB set (" +
                tr->cost_to_go + " cost-to-go); bound (21) holds in " + Frac(tr->bound_holds) +
                " steps";
  return true;
}

bool JudgeTrajectoryUub(const VerifyOutcome& o, Verdict* v) {
  if (!o.trajectory) return false;
  const TrajectoryCheckSummary* tr = &*o.trajectory;
  v->status = tr->entered_and_stayed_s ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence =
      (tr->first_entry_s ? "first entry into ‖e‖ ≤ r_e at " + Fmt("%.3f", *tr->first_entry_s) + " s"
                         : std::string("never enters ‖e‖ ≤ r_e")) +
      (tr->entered_and_stayed_s ? ", stays from " + Fmt("%.3f", *tr->entered_and_stayed_s) + " s"
                                : std::string(", does not stay")) +
      " (r_e = " + Fmt("%.6g", tr->r_e) + " m); min ‖e‖ " + Fmt("%.6g", tr->min_e_norm) +
      " m, final " + Fmt("%.6g", tr->final_e_norm) + " m";
  return true;
}

bool JudgeTrackingConverges(const VerifyOutcome& o, Verdict* v) {
  if (!o.trajectory) return false;
  const TrajectoryCheckSummary* tr = &*o.trajectory;
  v->status = tr->rms_e_last20 < 0.01 ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence = "RMS ‖e‖ over the last 20 % of the run " + Fmt("%.6g", tr->rms_e_last20) +
                " m (criterion < 0.01 m)";
  return true;
}

bool JudgeCertifiedDecrease(const VerifyOutcome& o, Verdict* v) {
  if (!o.certified_decrease) return false;
  const CertifiedDecreaseSummary& c = *o.certified_decrease;
  const bool ok = c.evaluated > 0 && c.violations == 0 && c.factor_violations == 0 &&
                  c.falsify_best_ratio < 0.0;
  v->status = ok ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence = c.controller + ": ΔV ≥ 0 at " + std::to_string(c.violations) + " of " +
                std::to_string(c.evaluated) + " states with " + Fmt("%.3g", c.radius_m) +
                " m ≤ ‖e‖ ≤ " + Fmt("%.3g", c.error_max_m) +
                " m (true plant); V(k+1) above the filter's ½ b(y)² at " +
                std::to_string(c.factor_violations) + "; max ΔV/V " + Fmt("%.6g", c.max_ratio) +
                ", falsification best " + Fmt("%.6g", c.falsify_best_ratio) + " in " +
                std::to_string(c.falsify_evaluations) + " evaluations; filter infeasible at " +
                std::to_string(c.infeasible) + ", " + std::to_string(c.outside_region) +
                " drawn states outside the region (σ_min < " + Fmt("%.3g", c.sigma_min_m) + ")";
  return true;
}

bool JudgeFineDiscretization(const VerifyOutcome& o, Verdict* v) {
  if (!o.discretization || o.discretization->rows.empty()) return false;
  const lyapunov::DesignConstants& c = o.constants;
  const DiscretizationRow* row = &o.discretization->rows.front();
  for (const auto& r : o.discretization->rows) {
    if (std::abs(r.T - c.sample_time_s) < std::abs(row->T - c.sample_time_s)) row = &r;
  }
  const bool ok = row->median_euler_dL_share <= 0.01 && row->median_dec_sq_share <= 0.01;
  v->status = ok ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence = "at T = " + Fmt("%.4g", row->T) + " s: median Euler one-step error " +
                Fmt("%.3g", row->median_euler_error_m) + " m, its median share of |ΔL_c| " +
                Fmt("%.3g", row->median_euler_dL_share) + ", dropped (Ξ/2)‖Δe_c‖² share " +
                Fmt("%.3g", row->median_dec_sq_share) +
                " (criterion ≤ 0.01 each); median ‖e_c(k+1) − e_c(k) − Δe_c‖ (state "
                "change ignored by (24)) " +
                Fmt("%.3g", row->median_ec_state_change);
  return true;
}

// ---- The certificate's claims ----

void JudgeCertificate(const lyapunov::Certificate& c, Verdict* v) {
  v->status = c.holds ? VerdictStatus::kHolds : VerdictStatus::kFails;
  char b[320];
  std::snprintf(b, sizeof b,
                "P1 joint boxes: %lld proved, %lld excluded, %lld undecided of %lld explored; "
                "P2/P3 y leaves: %lld proved, %lld undecided, %lld failed; ρ_b = %.6g m, E = "
                "%.6g m, s = %.6g m/rad",
                c.joint_counts.proved, c.joint_counts.excluded, c.joint_counts.undecided,
                c.joint_counts.explored, c.error_counts.proved, c.error_counts.undecided,
                c.error_counts.failed, c.radius_m, c.region.error_max_m, c.region.sigma_min_m);
  v->evidence = b;
  if (c.first_failure.present) {
    v->evidence += "; first failure: " + c.first_failure.obligation + " leaf '" +
                   c.first_failure.path + "': " + c.first_failure.message + " " +
                   c.first_failure.numbers.dump();
  }
}

void JudgeInvariantBall(const lyapunov::Certificate& c, Verdict* v) {
  v->status = c.invariant_ball_proved ? VerdictStatus::kHolds : VerdictStatus::kFails;
  v->evidence = std::string("certificate ") + (c.holds ? "holds" : "does not hold") +
                "; the filter's c " + (c.filter_covers_remainder ? "covers" : "does not cover") +
                " the rigorous remainder bound c_rig (needed for the ball)";
}

void JudgeRunsCovered(const lyapunov::Certificate& c, Verdict* v) {
  if (c.runs.empty()) {
    v->status = VerdictStatus::kNotApplicable;
    v->evidence = "the certificate records no closed-loop run";
    return;
  }
  v->status = c.runs_covered ? VerdictStatus::kHolds : VerdictStatus::kFails;
  for (const lyapunov::RunCoverage& r : c.runs) {
    char b[240];
    std::snprintf(b, sizeof b,
                  "%s%s: %s, enters at t = %.3f s, %lld uncovered steps after (%lld in region, "
                  "%lld in ball, %lld uncovered)",
                  v->evidence.empty() ? "" : "; ", r.controller.c_str(),
                  r.covered ? "covered" : "not covered", r.entry_s, r.uncovered_steps_after,
                  r.steps_in_region, r.steps_in_ball, r.steps_uncovered);
    v->evidence += b;
  }
}

}  // namespace

std::string_view ToString(ClaimSource s) {
  return common::NameOf<ClaimSource>(kClaimSourceNames, s);
}

namespace {

using S = ClaimSource;

// The paper's claims `lyapac verify` judges, in verdict order.
std::vector<ClaimEntry> VerifyClaims() {
  return {
      {"assumption_1", S::kVerify, "Assumption 1: ‖J(k)‖ ≤ λ_J for all k", "Assumption 1",
       "max ‖J‖ over the samples and along the run ≤ λ_J",
       "λ_J: max over the joint box by sampling + NLopt refinement", &JudgeAssumption1},
      {"gamma_condition", S::kVerify,
       "Sec. III: Γ > 2(1 + ‖Q‖² K_J² λ_J²)/‖Q‖ makes the first term of (21) negative",
       "Sec. III, first term of (eq. 21)", "Γ used > Γ_min = 2(1 + ‖Q‖²K_J²λ_J²)/‖Q‖",
       "closed form from the design constants", &JudgeGammaCondition},
      {"critic_law_acts", S::kVerify,
       "Sec. III: the update (19)-(20) moves the critic (needs G − G_d ≠ 0)", "(eq. 19), (eq. 20)",
       "‖G − G_d‖ > 10⁻¹² m at every sample: the Lyapunov law moves the critic", "sampled states",
       &JudgeCriticLawActs},
      {"trace_condition_27", S::kVerify,
       "(27)/(28): the update sets the trace term of (24) to zero", "(eq. 27), (eq. 28)",
       "the realised Δe_c zeroes the trace term of (eq. 24) to 10⁻⁶ relative at every sample "
       "where the law acts; not applicable when it never acts",
       "sampled states", &JudgeTraceCondition},
      {"bound_21", S::kVerify,
       "(21): ΔL_c(k) ≤ the bound, under Assumptions 1-2 with the computed constants", "(eq. 21)",
       "ΔL_c(k) ≤ the bound at every sample, and the falsification search finds no violation",
       "exact ΔL_c (eq. 18) on the true one-step plant, J(k) by `--cost-to-go` (default "
       "`rollout`); uniform + Halton samples, NLopt LN_BOBYQA and GN_CRS2_LM",
       &JudgeBound21},
      {"uub_decrease_22", S::kVerify,
       "(22): ΔL_c(k) < 0 outside the UUB set {‖e‖ ≤ r_e and ‖u_e‖ ≤ r_ue}", "(eq. 22)",
       "ΔL_c(k) < 0 at every sample outside the UUB set, none found by the search; not "
       "applicable without such a sample",
       "as `bound_21`", &JudgeUubDecrease},
      {"trajectory_dL_negative", S::kVerify,
       "Along the closed-loop run, ΔL_c(k) < 0 outside the UUB set", "(eq. 18) along a run",
       "ΔL_c(k) < 0 at every step of the closed-loop run outside the UUB set",
       "the scenario's run (`--no-trajectory` removes it)", &JudgeTrajectoryDecrease},
      {"trajectory_uub", S::kVerify,
       "(22): the error is UUB: it enters the ball ‖e‖ ≤ r_e and stays", "(eq. 22)",
       "the run's error enters ‖e‖ ≤ r_e and stays", "the scenario's run", &JudgeTrajectoryUub},
      {"tracking_converges", S::kVerify,
       "Sec. IV-C: the error converges to zero after a short transient (< 5 s)", "Sec. IV-C",
       "RMS ‖e‖ over the last 20 % of the run < 0.01 m", "the scenario's run",
       &JudgeTrackingConverges},
      {"fine_discretization", S::kVerify,
       "Appendix: fine discretisation makes the Euler model (1) and the dropped terms negligible",
       "Appendix, (eq. 1)",
       "at the scenario's T, the median Euler one-step error's share of ‖ΔL_c‖ and the dropped "
       "(Ξ/2)‖Δe_c‖² share are ≤ 0.01",
       "CVODE integration of the continuous plant (`--no-discretization` removes it)",
       &JudgeFineDiscretization},
      {"certified_decrease", S::kVerify,
       "lyapac (not in the paper): ac-certified's filter makes ΔV < 0 on the true plant at "
       "every state of its certified region with ‖e‖ ≥ r",
       "not in the paper",
       "the scenario's controller has a Lyapunov filter (`ac-certified*`): ΔV < 0 on the true "
       "plant at every sampled state of the certified region with r ≤ ‖e‖ ≤ E, and V(k+1) ≤ "
       "½ b(y)², b = max(√(1 − α) y, y − δ, b_f) (δ the filter's decrease cap, none by default)",
       "sampled states + NLopt LN_BOBYQA", &JudgeCertifiedDecrease},
  };
}

// The certificate's, the gap's and the lyapac::testing checks' claims.
std::vector<ClaimEntry> OtherClaims() {
  return {
      {"certificate", S::kCertify,
       "lyapac (not in the paper): (P0)-(P3) proved: for every q of the certified region, "
       "ρ_b ≤ ‖e‖ ≤ E, ‖G‖ ≤ G_max and any actor output, the filter gives V(e(k+1)) < V(e(k)) "
       "on the true plant",
       "not in the paper",
       "(P0)–(P3) proved: V(e(k+1)) < V(e(k)) on the true plant over the certified region, ρ_b "
       "≤ ‖e‖ ≤ E, any actor output",
       "interval arithmetic with outward rounding, branch and bound", nullptr, &JudgeCertificate},
      {"invariant_ball", S::kCertify,
       "lyapac (not in the paper): for ‖e‖ < ρ_b, V(e(k+1)) ≤ max((1 − α)V(e(k)), ½ b_f²): the "
       "ball is invariant",
       "not in the paper",
       "the certificate holds and the filter covers the rigorous remainder bound, so the ball "
       "‖e‖ < ρ_b is invariant",
       "as `certificate`", nullptr, &JudgeInvariantBall},
      {"runs_covered", S::kCertify,
       "lyapac (not in the paper): the scenario's ac-certified run enters the certified region "
       "and stays, inside the ball or not (reported, not proved)",
       "not in the paper",
       "the scenario's `ac-certified` run enters the certified region and stays (a step inside "
       "the ball counts only with q in the region); not applicable without a run",
       "the recorded run against the proved leaves (reported, not proved)", nullptr,
       &JudgeRunsCovered},
      {"gap_below:<controller>", S::kGap,
       "the controller's cost over the horizon is within the relative gap X of the optimum",
       "(eq. 5) over a horizon",
       "relative gap to the best known optimum below X (`--expect-gap-below X`), ground truth "
       "converged",
       "the best known optimum of `lyapac gap`'s multi-start (Riccati by default, Ipopt "
       "re-solving it), whatever controllers are listed"},
      {kLyapunovDecreaseClaim, S::kTesting, "DecreasesLyapunovOn: the one-step decrease of V",
       "not in the paper",
       "V = ½eᵀQe decreases in one step on the true plant at every drawn state of the region",
       "`bounds::CheckLyapunovDecrease`: drawn states, one controller step each"},
      {kUubBallClaim, S::kTesting, "StaysInsideUubBall: the run enters the ball and stays",
       "(eq. 22)", "‖e‖ ≤ radius from some step to the end of the run",
       "`bounds::CheckUubBall` on a run's steps"},
      {kKktClaim, S::kTesting, "IsKktPoint: the trajectory satisfies the KKT conditions",
       "(eq. 5) over a horizon",
       "primal feasibility, stationarity and complementarity below the tolerance",
       "`bounds::CheckKkt` (solvers/kkt_check.h)"},
      {kOptimalityGapClaim, S::kTesting,
       "HasOptimalityGapBelow: the controller's gap to the optimum is below X",
       "(eq. 5) over a horizon", "relative gap to the Ipopt optimum below X, Ipopt converged",
       "`bounds::CheckOptimalityGap`: Ipopt warm-started from the controller's run"},
  };
}

}  // namespace

const std::vector<ClaimEntry>& Claims() {
  static const std::vector<ClaimEntry> kClaims = [] {
    std::vector<ClaimEntry> all = VerifyClaims();
    for (ClaimEntry& c : OtherClaims()) all.push_back(c);
    return all;
  }();
  return kClaims;
}

const ClaimEntry* FindClaim(std::string_view id) {
  for (const ClaimEntry& c : Claims()) {
    if (c.id == id) return &c;
    if (c.source == ClaimSource::kGap && id.substr(0, kGapBelowPrefix.size()) == kGapBelowPrefix &&
        id.size() > kGapBelowPrefix.size()) {
      return &c;
    }
  }
  return nullptr;
}

std::vector<std::string> ClaimIds(ClaimSource source) {
  std::vector<std::string> ids;
  for (const ClaimEntry& c : Claims()) {
    if (c.source == source) ids.emplace_back(c.id);
  }
  return ids;
}

namespace {

// Levenshtein distance, case-insensitive (the ids are short and lower case: "Bound21" is a
// typo of bound_21 as much as "bound21" is).
std::size_t EditDistance(std::string_view a, std::string_view b) {
  const auto same = [](char x, char y) {
    return std::tolower(static_cast<unsigned char>(x)) ==
           std::tolower(static_cast<unsigned char>(y));
  };
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] =
          std::min({row[j] + 1, row[j - 1] + 1, diagonal + (same(a[i - 1], b[j - 1]) ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

}  // namespace

std::string NearestClaimId(std::string_view id, ClaimSource source) {
  std::string best;
  std::size_t best_distance = id.size() / 3 + 1;
  for (const std::string& candidate : ClaimIds(source)) {
    const std::size_t d = EditDistance(id, candidate);
    if (d < best_distance) {
      best_distance = d;
      best = candidate;
    }
  }
  return best;
}

std::vector<Verdict> ComputeVerdicts(const VerifyOutcome& o) {
  std::vector<Verdict> out;
  for (const ClaimEntry& claim : Claims()) {
    if (claim.source != ClaimSource::kVerify) continue;
    Verdict v{std::string(claim.id), std::string(claim.claim), VerdictStatus::kHolds, "", ""};
    if (claim.judge_verify(o, &v)) out.push_back(std::move(v));
  }
  return out;
}

std::vector<Verdict> CertificateVerdicts(const lyapunov::Certificate& c) {
  std::vector<Verdict> out;
  for (const ClaimEntry& claim : Claims()) {
    if (claim.source != ClaimSource::kCertify) continue;
    Verdict v{std::string(claim.id), std::string(claim.claim), VerdictStatus::kHolds, "", ""};
    claim.judge_certificate(c, &v);
    out.push_back(std::move(v));
  }
  return out;
}

std::vector<Verdict> GapVerdicts(const GapResult& r, double threshold) {
  std::vector<Verdict> out;
  for (const ControllerGap& g : r.controllers) {
    Verdict v;
    v.id = std::string(kGapBelowPrefix) + g.name;
    char claim[160], b[320];
    std::snprintf(claim, sizeof claim,
                  "%s's cost over %.4g s is within a relative gap %.6g of the best known optimum",
                  g.name.c_str(), r.horizon_s, threshold);
    v.claim = claim;
    const bool ok = r.optimum_converged() && g.relative_gap < threshold;
    v.status = ok ? VerdictStatus::kHolds : VerdictStatus::kFails;
    std::snprintf(b, sizeof b,
                  "relative gap %.6g (cost %.10g, optimum %.10g, ground truth %s), threshold %.6g",
                  g.relative_gap, g.cost, r.optimum.cost,
                  std::string(solvers::ToString(r.optimum.status)).c_str(), threshold);
    v.evidence = b;
    out.push_back(std::move(v));
  }
  return out;
}

std::string ClaimTableMarkdown() {
  std::string s =
      "| id | judged by | equation | \"holds\" means | estimator |\n"
      "| --- | --- | --- | --- | --- |\n";
  for (const ClaimEntry& c : Claims()) {
    s += "| `" + std::string(c.id) + "` | " + std::string(ToString(c.source)) + " | " +
         std::string(c.equation) + " | " + std::string(c.holds) + " | " + std::string(c.estimator) +
         " |\n";
  }
  return s;
}

}  // namespace lyapac::verify
