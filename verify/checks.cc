#include "verify/checks.h"

#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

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

// ---- Stages ----

void RunCertifiedDecreaseStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                               VerifyOutcome* out) {
  // Not applicable to a controller without a Lyapunov filter (the paper's).
  if (!HasLyapunovFilter(cfg.scenario_controller)) return;
  CertifiedDecreaseOptions o;
  o.controller = cfg.scenario_controller;
  o.region = cfg.certificate_region;
  o.samples = cfg.samples;
  o.seed = cfg.seed;
  o.threads = 2;  // results do not depend on it
  out->certified_decrease = RunCertifiedDecrease(sc, o);
}

// A stage's summary as its verify.json block, null when the stage did not run.
template <typename Summary>
nlohmann::json JsonOrNull(const std::optional<Summary>& summary) {
  return summary ? ToJson(*summary) : nlohmann::json();
}

void RunTrajectoryStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                        VerifyOutcome* out) {
  TrajectoryCheckOptions to;
  to.controller = cfg.lyapunov.controller;
  to.duration_s = cfg.trajectory_duration_s;
  to.lyapunov = cfg.lyapunov;
  to.ground_truth_stride = cfg.trajectory_ground_truth_stride;
  out->trajectory = RunTrajectoryCheck(sc, out->constants, to);
}

void RunFalsificationStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                           VerifyOutcome* out) {
  if (out->records.empty()) return;
  const SweepOptions sweep = cfg.MakeSweepOptions(1, 0, 1);
  FalsifyOptions fo = cfg.falsify;
  fo.seed = cfg.seed;
  out->falsification = Falsify(sc, out->constants, sweep, out->records, fo);
  out->counterexample_files.clear();
  out->counterexample_json.clear();
  int n = 0;
  for (const Counterexample& c : out->falsification->best) {
    ++n;
    std::string name =
        "counterexamples/" + std::string(ToString(c.objective)) + "_" + std::to_string(n) + ".json";
    out->counterexample_files.push_back(name);
    out->counterexample_json.push_back(
        CounterexampleJson(c, cfg.scenario_path, cfg.overrides, out->constants, cfg.lyapunov));
  }
}

nlohmann::json FalsificationStageJson(const VerifyOutcome& o) {
  if (!o.falsification) return nlohmann::json();
  nlohmann::json f = nlohmann::json::array();
  for (size_t i = 0; i < o.falsification->best.size(); ++i) {
    const auto& ce = o.falsification->best[i];
    f.push_back({{"objective", std::string(ToString(ce.objective))},
                 {"method", ce.method},
                 {"value", ce.value},
                 {"violates", ce.violates},
                 {"dL", ce.result.dL},
                 {"bound21", ce.result.bound21},
                 {"e_norm_m", ce.result.e_norm},
                 {"evaluations", ce.evaluations},
                 {"file", o.counterexample_files.at(i)}});
  }
  return {{"results", f}, {"evaluations", o.falsification->evaluations}};
}

void RunDiscretizationStage(const controller::RunSpec& sc, const VerifyRunConfig& cfg,
                            VerifyOutcome* out) {
  const SweepOptions sweep = cfg.MakeSweepOptions(1, 0, 1);
  DiscretizationOptions dopt;
  dopt.states = cfg.discretization_states;
  dopt.sampling = sweep.sampling;
  dopt.lyapunov = cfg.lyapunov;
  out->discretization = RunDiscretizationCheck(sc, out->constants, dopt);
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
                " m (true plant); V(k+1) above max((1 − α)V, V_ball) at " +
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

}  // namespace

const std::vector<CheckStage>& CheckStages() {
  static const std::vector<CheckStage> kStages = {
      {"trajectory", "--no-trajectory", "Skip the trajectory check", "run_trajectory",
       &RunTrajectoryStage, [](const VerifyOutcome& o) { return JsonOrNull(o.trajectory); }},
      {"falsification", "--no-falsify", "Skip falsification", "run_falsification",
       &RunFalsificationStage, &FalsificationStageJson},
      {"discretization", "--no-discretization", "Skip the CVODE discretisation check",
       "run_discretization", &RunDiscretizationStage,
       [](const VerifyOutcome& o) { return JsonOrNull(o.discretization); }},
      {"certified_decrease", "--no-certified-decrease",
       "Skip the true-plant Delta V check of ac-certified", "run_certified_decrease",
       &RunCertifiedDecreaseStage,
       [](const VerifyOutcome& o) { return JsonOrNull(o.certified_decrease); }},
  };
  return kStages;
}

const std::vector<ClaimCheck>& ClaimChecks() {
  static const std::vector<ClaimCheck> kClaims = {
      {"assumption_1", "Assumption 1: ‖J(k)‖ ≤ λ_J for all k", &JudgeAssumption1},
      {"gamma_condition",
       "Sec. III: Γ > 2(1 + ‖Q‖² K_J² λ_J²)/‖Q‖ makes the first term of (21) negative",
       &JudgeGammaCondition},
      {"critic_law_acts", "Sec. III: the update (19)-(20) moves the critic (needs G − G_d ≠ 0)",
       &JudgeCriticLawActs},
      {"trace_condition_27", "(27)/(28): the update sets the trace term of (24) to zero",
       &JudgeTraceCondition},
      {"bound_21", "(21): ΔL_c(k) ≤ the bound, under Assumptions 1-2 with the computed constants",
       &JudgeBound21},
      {"uub_decrease_22", "(22): ΔL_c(k) < 0 outside the UUB set {‖e‖ ≤ r_e and ‖u_e‖ ≤ r_ue}",
       &JudgeUubDecrease},
      {"trajectory_dL_negative", "Along the closed-loop run, ΔL_c(k) < 0 outside the UUB set",
       &JudgeTrajectoryDecrease},
      {"trajectory_uub", "(22): the error is UUB: it enters the ball ‖e‖ ≤ r_e and stays",
       &JudgeTrajectoryUub},
      {"tracking_converges",
       "Sec. IV-C: the error converges to zero after a short transient (< 5 s)",
       &JudgeTrackingConverges},
      {"fine_discretization",
       "Appendix: fine discretisation makes the Euler model (1) and the dropped terms negligible",
       &JudgeFineDiscretization},
      {"certified_decrease",
       "lyapac (not in the paper): ac-certified's filter makes ΔV < 0 on the true plant at "
       "every state of its certified region with ‖e‖ ≥ r",
       &JudgeCertifiedDecrease},
  };
  return kClaims;
}

const CheckStage* FindCheckStage(std::string_view name) {
  for (const CheckStage& s : CheckStages()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

std::vector<Verdict> ComputeVerdicts(const VerifyOutcome& o) {
  std::vector<Verdict> out;
  for (const ClaimCheck& check : ClaimChecks()) {
    Verdict v{std::string(check.id), std::string(check.claim), VerdictStatus::kHolds, "", ""};
    if (check.judge(o, &v)) out.push_back(std::move(v));
  }
  return out;
}

}  // namespace lyapac::verify
