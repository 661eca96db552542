#include "verify/verdicts.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace lyapac::verify {

std::string_view ToString(VerdictStatus s) {
  switch (s) {
    case VerdictStatus::kHolds:
      return "holds";
    case VerdictStatus::kFails:
      return "fails";
    case VerdictStatus::kNotApplicable:
      return "not applicable";
  }
  return "unknown";
}

VerdictStatus VerdictStatusFromString(std::string_view n) {
  if (n == "holds") return VerdictStatus::kHolds;
  if (n == "fails") return VerdictStatus::kFails;
  if (n == "not applicable") return VerdictStatus::kNotApplicable;
  throw std::invalid_argument("verdict: expected 'holds', 'fails' or 'not applicable', got '" +
                              std::string(n) + "'");
}

nlohmann::json ToJson(const Verdict& v) {
  return {{"id", v.id},
          {"claim", v.claim},
          {"status", std::string(ToString(v.status))},
          {"evidence", v.evidence},
          {"counterexample_file", v.counterexample_file}};
}

namespace {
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

// The best falsification result for an objective, and its file.
const Counterexample* BestFound(const VerdictInputs& in, FalsifyObjective obj, std::string* file) {
  if (!in.falsify) return nullptr;
  const Counterexample* best = nullptr;
  for (size_t i = 0; i < in.falsify->best.size(); ++i) {
    const auto& c = in.falsify->best[i];
    if (c.objective != obj) continue;
    if (!best || c.value > best->value) {
      best = &c;
      if (file)
        *file = in.counterexample_files && i < in.counterexample_files->size()
                    ? (*in.counterexample_files)[i]
                    : "";
    }
  }
  return best;
}
}  // namespace

std::vector<Verdict> ComputeVerdicts(const VerdictInputs& in) {
  std::vector<Verdict> out;
  const lyapunov::DesignConstants& c = *in.constants;
  const SweepSummary* all = in.sweep && !in.sweep->empty() ? &in.sweep->front() : nullptr;
  const TrajectoryCheckSummary* tr = in.trajectory;

  {
    Verdict v{"assumption_1", "Assumption 1: ||J(k)|| <= lambda_J for all k",
              VerdictStatus::kNotApplicable, "", ""};
    const bool samples_ok = in.max_sample_J_norm <= c.lambda_J * (1.0 + 1e-12);
    const bool traj_ok = !tr || tr->assumption1_holds;
    v.status = samples_ok && traj_ok ? VerdictStatus::kHolds : VerdictStatus::kFails;
    v.evidence = "lambda_J = " + Fmt("%.9g", c.lambda_J) +
                 " m/rad (max over the joint box, sampled + NLopt); max over samples " +
                 Fmt("%.9g", in.max_sample_J_norm) +
                 (tr ? ", along the run " + Fmt("%.9g", tr->max_J_norm) : std::string());
    out.push_back(v);
  }
  {
    Verdict v{"gamma_condition",
              "Sec. III: Gamma > 2(1 + ||Q||^2 K_J^2 lambda_J^2)/||Q|| makes the first term of "
              "(21) negative",
              VerdictStatus::kHolds, "", ""};
    v.status = std::isfinite(c.gamma_min) && c.gamma > c.gamma_min ? VerdictStatus::kHolds
                                                                   : VerdictStatus::kFails;
    v.evidence = "smallest Gamma = " + Fmt("%.12g", c.gamma_min) +
                 "; Gamma used = " + Fmt("%.12g", c.gamma) +
                 " (the paper gives no value); K_J = " + Fmt("%.6g", c.K_J);
    out.push_back(v);
  }
  if (all) {
    Verdict v{"critic_law_acts",
              "Sec. III: the update (19)-(20) moves the critic (needs G - G_d != 0)",
              VerdictStatus::kHolds, "", ""};
    v.status = all->law_inactive.count == 0 ? VerdictStatus::kHolds : VerdictStatus::kFails;
    v.evidence = "law inactive (||G - G_d|| <= 1e-12 m) in " + Frac(all->law_inactive) + " samples";
    out.push_back(v);
  }
  if (all) {
    Verdict v{"trace_condition_27", "(27)/(28): the update sets the trace term of (24) to zero",
              VerdictStatus::kNotApplicable, "", ""};
    if (all->trace_condition.total == 0) {
      v.evidence =
          "the law never acts (G - G_d = 0 in every sample): the trace term is zero trivially";
    } else {
      v.status = all->trace_condition.count == all->trace_condition.total ? VerdictStatus::kHolds
                                                                          : VerdictStatus::kFails;
      v.evidence = "|residual| <= 1e-6 |2(G-G_d)^T e(k+1)| in " + Frac(all->trace_condition) +
                   " active samples; max relative residual " +
                   Fmt("%.3g", all->max_trace_rel_residual);
    }
    out.push_back(v);
  }
  if (all) {
    Verdict v{"bound_21",
              "(21): Delta L_c(k) <= the bound, under Assumptions 1-2 with the computed constants",
              VerdictStatus::kHolds, "", ""};
    std::string file;
    const Counterexample* ce = BestFound(in, FalsifyObjective::kBoundViolation, &file);
    const bool sample_fail = all->bound_holds.count < all->bound_holds.total;
    const bool search_fail = ce && ce->violates;
    v.status = sample_fail || search_fail ? VerdictStatus::kFails : VerdictStatus::kHolds;
    v.evidence = "holds in " + Frac(all->bound_holds) + " samples; worst sampled margin " +
                 Fmt("%.6g", all->worst_margin) + " (sample " +
                 std::to_string(all->worst_margin_index) + ")";
    if (ce)
      v.evidence +=
          "; falsification best margin " + Fmt("%.6g", ce->value) + " (" + ce->method + ")";
    if (sample_fail) {
      v.evidence += "; of the " + std::to_string(all->bound_holds.total - all->bound_holds.count) +
                    " sampled violations, " + std::to_string(all->violations_explained_by_factor) +
                    " satisfy (21) re-derived with (25)'s factor 2 corrected (diagnostic)";
    }
    if (v.status == VerdictStatus::kFails) v.counterexample_file = file;
    out.push_back(v);
  }
  if (all) {
    Verdict v{"uub_decrease_22",
              "(22): Delta L_c(k) < 0 outside the UUB set {||e|| <= r_e and ||u_e|| <= r_ue}",
              VerdictStatus::kHolds, "", ""};
    std::string file;
    const Counterexample* ce = BestFound(in, FalsifyObjective::kIncreaseOutsideUub, &file);
    if (all->outside_uub == 0) {
      v.status = VerdictStatus::kNotApplicable;
      v.evidence = "no sample outside the UUB set";
    } else {
      const bool fail = all->decreasing_outside_uub.count < all->decreasing_outside_uub.total ||
                        (ce && ce->violates);
      v.status = fail ? VerdictStatus::kFails : VerdictStatus::kHolds;
      v.evidence = "r_e = " + Fmt("%.6g", c.r_e) + " m, r_ue = " + Fmt("%.6g", c.r_ue) +
                   " rad/s; Delta L_c < 0 in " + Frac(all->decreasing_outside_uub) +
                   " samples outside; worst Delta L_c outside " +
                   Fmt("%.6g", all->worst_dL_outside) + " (sample " +
                   std::to_string(all->worst_dL_outside_index) + ")";
      if (ce)
        v.evidence += "; falsification best " + Fmt("%.6g", ce->value) + " (" + ce->method + ")";
      if (fail) v.counterexample_file = file;
    }
    out.push_back(v);
  }
  if (tr) {
    Verdict v{"trajectory_dL_negative",
              "Along the closed-loop run, Delta L_c(k) < 0 outside the UUB set",
              VerdictStatus::kHolds, "", ""};
    if (tr->decreasing_outside_uub.total == 0) {
      v.status = VerdictStatus::kNotApplicable;
      v.evidence = "the run never leaves the UUB set";
    } else {
      v.status = tr->decreasing_outside_uub.count == tr->decreasing_outside_uub.total
                     ? VerdictStatus::kHolds
                     : VerdictStatus::kFails;
      v.evidence = Frac(tr->decreasing_outside_uub) + " steps (" + tr->cost_to_go +
                   " cost-to-go); bound (21) holds in " + Frac(tr->bound_holds) + " steps";
    }
    out.push_back(v);
  }
  if (tr) {
    Verdict v{"trajectory_uub", "(22): the error is UUB: it enters the ball ||e|| <= r_e and stays",
              VerdictStatus::kHolds, "", ""};
    v.status = tr->entered_and_stayed_s ? VerdictStatus::kHolds : VerdictStatus::kFails;
    v.evidence =
        "r_e = " + Fmt("%.6g", tr->r_e) + " m; min ||e|| " + Fmt("%.6g", tr->min_e_norm) +
        " m, final " + Fmt("%.6g", tr->final_e_norm) + " m; " +
        (tr->first_entry_s ? "first entry at " + Fmt("%.3f", *tr->first_entry_s) + " s"
                           : std::string("never enters")) +
        (tr->entered_and_stayed_s ? ", stays from " + Fmt("%.3f", *tr->entered_and_stayed_s) + " s"
                                  : std::string(", does not stay"));
    out.push_back(v);
  }
  if (tr) {
    Verdict v{"tracking_converges",
              "Sec. IV-C: the error converges to zero after a short transient (< 5 s)",
              VerdictStatus::kHolds, "", ""};
    v.status = tr->rms_e_last20 < 0.01 ? VerdictStatus::kHolds : VerdictStatus::kFails;
    v.evidence = "RMS ||e|| over the last 20 % of the run " + Fmt("%.6g", tr->rms_e_last20) +
                 " m (criterion < 0.01 m)";
    out.push_back(v);
  }
  if (in.discretization && !in.discretization->rows.empty()) {
    const DiscretizationRow* row = &in.discretization->rows.front();
    for (const auto& r : in.discretization->rows) {
      if (std::abs(r.T - c.sample_time_s) < std::abs(row->T - c.sample_time_s)) row = &r;
    }
    Verdict v{
        "fine_discretization",
        "Appendix: fine discretisation makes the Euler model (1) and the dropped terms negligible",
        VerdictStatus::kHolds, "", ""};
    const bool ok = row->median_euler_dL_share <= 0.01 && row->median_dec_sq_share <= 0.01;
    v.status = ok ? VerdictStatus::kHolds : VerdictStatus::kFails;
    v.evidence = "at T = " + Fmt("%.4g", row->T) + " s: median Euler one-step error " +
                 Fmt("%.3g", row->median_euler_error_m) + " m, its median share of |Delta L_c| " +
                 Fmt("%.3g", row->median_euler_dL_share) + ", dropped (Xi/2)|Delta e_c|^2 share " +
                 Fmt("%.3g", row->median_dec_sq_share) +
                 " (criterion <= 0.01 each); median ||e_c(k+1) - e_c(k) - Delta e_c|| (state "
                 "change ignored by (24)) " +
                 Fmt("%.3g", row->median_ec_state_change);
    out.push_back(v);
  }
  return out;
}

}  // namespace lyapac::verify
