#include "reports/certified_section.h"

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

#include "controller/registry.h"
#include "controller/simulation.h"
#include "controller/trajectory.h"
#include "reports/gap_report.h"
#include "verify/train.h"

namespace lyapac::reports {

namespace {

std::string Fmt(double v, const char* f = "%.4g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

struct AblationRow {
  std::string name;                      ///< the controller
  std::string label;                     ///< how the table names it ("ac-certified (trained)")
  double psi_all = 0.0, psi_late = 0.0;  ///< Σψ over the run and over [30 s, 60 s]
  controller::SimulationSummary summary;
  std::optional<double> gap;  ///< relative gap over the report's gap horizon
};

constexpr double kLateFrom = 30.0;

AblationRow RunAblation(const controller::RunSpec& s, const std::string& name,
                        const std::string& label, double duration) {
  auto ctl = controller::MakeController(s, name);
  const auto ref = controller::MakeTrajectory(s.reference);
  controller::SimulationOptions o = s.simulation();
  o.duration_s = duration;
  const auto r = controller::Simulate(*ref, ctl.get(), o);
  AblationRow row;
  row.name = name;
  row.label = label;
  row.summary = r.summary;
  for (const auto& st : r.steps) {
    row.psi_all += st.psi;
    if (st.t >= kLateFrom) row.psi_late += st.psi;
  }
  return row;
}

nlohmann::json ReadCertificate(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::invalid_argument("--certificate: cannot read '" + path + "'");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument("--certificate: '" + path + "' is not JSON: " + e.what());
  }
}

// A value of the certificate as text ("–" when absent).
std::string Field(const nlohmann::json& j, const nlohmann::json::json_pointer& p) {
  if (!j.contains(p)) return "–";
  const auto& v = j.at(p);
  if (v.is_number_float()) return Fmt(v.get<double>(), "%.6g");
  return v.is_string() ? v.get<std::string>() : v.dump();
}

// "[lo, hi]" of joint j of a JSON box, or "–".
std::string JointRange(const nlohmann::json& region, int j) {
  if (!region.contains("q_min_rad") || !region.contains("q_max_rad")) return "–";
  return "[" + Fmt(region["q_min_rad"][j].get<double>(), "%.4g") + ", " +
         Fmt(region["q_max_rad"][j].get<double>(), "%.4g") + "]";
}

void CertificateText(const std::string& path, const nlohmann::json& c, std::ostream* md,
                     nlohmann::json* out) {
  using P = nlohmann::json::json_pointer;
  *md << "\n**Certificate** (from `" << path << "`, made by `lyapac certify`, re-checkable with "
      << "`lyapac certify --check`): holds **" << Field(c, P("/holds"))
      << "**, radius r = " << Field(c, P("/radius_m")) << " m, α = " << Field(c, P("/filter/alpha"))
      << ". It bounds the true plant's ΔV for any actor output (the filter's guarantee does not "
         "depend on the network weights).\n\n| item | value |\n|---|---|\n";
  const nlohmann::json region = c.value("region", nlohmann::json::object());
  std::string box;
  for (int j = 1; j <= 4; ++j)
    box += "q" + std::to_string(j + 1) + " ∈ " + JointRange(region, j) + " ";
  *md << "| joint box (rad; the proof does not depend on q1, q6) | " << box << "|\n";
  *md << "| σ_min(J_pos) ≥ s on the region, s [m/rad] | " << Field(c, P("/region/sigma_min_m"))
      << " |\n| error shell r ≤ ‖e‖ ≤ E, E [m] | " << Field(c, P("/region/error_max_m"))
      << " |\n| reference step bound G_max [m] | " << Field(c, P("/region/G_max_m"))
      << " |\n| (P1) leaves proved / excluded / undecided (the region: the proved ones) | "
      << Field(c, P("/certified_region/proved_leaves")) << " / "
      << Field(c, P("/certified_region/excluded_leaves")) << " / "
      << Field(c, P("/certified_region/undecided_leaves")) << " |\n";
  *md << "| error-shell leaves explored / proved / failed | "
      << Field(c, P("/search/error/counts/explored")) << " / "
      << Field(c, P("/search/error/counts/proved")) << " / "
      << Field(c, P("/search/error/counts/failed")) << " |\n";
  for (const auto& run : c.value("runs", nlohmann::json::array())) {
    *md << "| run " << run.value("controller", std::string("?")) << " | covered "
        << (run.value("covered", false) ? "**yes**" : "**no**")
        << " from t = " << Field(run, P("/covered_from_s"))
        << " s; steps in region / in ball / uncovered: " << Field(run, P("/steps_in_region"))
        << " / " << Field(run, P("/steps_in_ball")) << " / " << Field(run, P("/steps_uncovered"))
        << " |\n";
  }
  *md << "| wall time [s] | " << Field(c, P("/wall_time_s")) << " |\n| lyapac revision | "
      << Field(c, P("/git_revision")) << " |\n";
  if (c.contains("first_failure") && !c["first_failure"].is_null()) {
    std::string v = c["first_failure"].dump();
    if (v.size() > 300) v = v.substr(0, 300) + " …";
    for (auto& ch : v) {
      if (ch == '|') ch = '/';
    }
    *md << "| first failing leaf | `" << v << "` |\n";
  }
  (*out)["certificate_path"] = path;
  (*out)["certificate_holds"] = c.value("holds", false);
  (*out)["certificate_radius_m"] = c.contains("radius_m") ? c["radius_m"] : nlohmann::json();
}

// The Markdown subset this section writes (paragraphs, pipe tables, **bold**, `code`) as HTML.
std::string Inline(const std::string& text) {
  std::string t = HtmlEscape(text), o;
  bool bold = false, code = false;
  for (size_t i = 0; i < t.size(); ++i) {
    if (t.compare(i, 2, "**") == 0) {
      o += bold ? "</b>" : "<b>";
      bold = !bold;
      ++i;
    } else if (t[i] == '`') {
      o += code ? "</code>" : "<code>";
      code = !code;
    } else {
      o += t[i];
    }
  }
  return o;
}

std::string MarkdownToHtml(const std::string& md) {
  std::istringstream in(md);
  std::string line, html, para;
  bool table = false, header = false;
  auto flush = [&] {
    if (!para.empty()) html += "<p>" + Inline(para) + "</p>\n";
    para.clear();
  };
  while (std::getline(in, line)) {
    if (!line.empty() && line[0] == '|') {
      flush();
      if (line.find("|---") == 0) continue;
      if (!table) html += "<table>\n", table = true, header = true;
      html += "<tr>";
      std::istringstream cells(line.substr(1));
      std::string cell;
      while (std::getline(cells, cell, '|')) {
        html += std::string(header ? "<th>" : "<td>") + Inline(cell) + (header ? "</th>" : "</td>");
      }
      html += "</tr>\n";
      header = false;
      continue;
    }
    if (table) html += "</table>\n", table = false;
    if (line.empty()) {
      flush();
    } else {
      para += (para.empty() ? "" : " ") + line;
    }
  }
  if (table) html += "</table>\n";
  flush();
  return html;
}

}  // namespace

namespace {

// The rows: ac-certified as the scenario configures it (trained when it loads weights), the same
// without weights when it does, then every other registered controller with a Lyapunov filter
// (ac-certified-filter, ac-certified-prior), in registry order.
std::vector<AblationRow> AblationRows(const scenarios::Scenario& s, double duration) {
  const bool trained = verify::HasTrainedWeights(s);
  std::vector<AblationRow> rows;
  for (const controller::ControllerEntry& e : controller::Controllers()) {
    if (!e.filtered) continue;
    const bool learner = e.name == "ac-certified";
    rows.push_back(
        RunAblation(s, e.name, learner && trained ? e.name + " (trained)" : e.name, duration));
    if (learner && trained) {
      rows.push_back(
          RunAblation(verify::WithoutTrainedWeights(s), e.name, e.name + " (untrained)", duration));
    }
  }
  return rows;
}

// Each row's relative gap over horizon_s against the best-known optimum (one multi-start with
// the weights, one without when there are weights: the optimum is the same, its starts never
// use weights). *optimum: the optimum's cost.
void AddGaps(const scenarios::Scenario& s, double horizon_s, std::vector<AblationRow>* rows,
             double* optimum) {
  auto gaps = [&](const controller::RunSpec& run, std::vector<std::string> names) {
    verify::GapOptions o;
    o.horizon_s = horizon_s;
    o.controllers = std::move(names);
    o.cross_check_ipopt = false;
    scenarios::Scenario sc = s;
    static_cast<controller::RunSpec&>(sc) = run;
    return ComputeScenarioGap(sc, o);
  };
  std::vector<std::string> names;
  for (const AblationRow& r : *rows) {
    if (r.label.find("(untrained)") == std::string::npos) names.push_back(r.name);
  }
  const verify::GapResult g = gaps(s, names);
  *optimum = g.optimum.cost;
  for (size_t i = 0; i < names.size(); ++i) {
    for (AblationRow& r : *rows) {
      if (r.name == names[i] && r.label.find("(untrained)") == std::string::npos &&
          g.optimum_converged()) {
        r.gap = g.controllers[i].relative_gap;
      }
    }
  }
  if (!verify::HasTrainedWeights(s)) return;
  const verify::GapResult u = gaps(verify::WithoutTrainedWeights(s), {"ac-certified"});
  if (u.optimum.cost != g.optimum.cost) {
    throw std::runtime_error("report: the ground truth differs with and without weights");
  }
  for (AblationRow& r : *rows) {
    if (r.label.find("(untrained)") != std::string::npos && u.optimum_converged()) {
      r.gap = u.controllers[0].relative_gap;
    }
  }
}

const AblationRow& RowNamed(const std::vector<AblationRow>& rows, const std::string& name) {
  for (const AblationRow& r : rows) {
    if (r.name == name) return r;
  }
  throw std::logic_error("certified section: no row " + name);
}

void AblationTable(const std::vector<AblationRow>& rows, double gap_horizon_s, std::ostream* md,
                   nlohmann::json* j) {
  *md << "| controller | gap at H = " << Fmt(gap_horizon_s, "%g")
      << " s | Σψ whole run | Σψ [30 s, end] | time to 1 cm | final ‖e‖ [mm] | raw limit "
         "exceedances | filter changed û | constraint bound | infeasible |\n"
         "|---|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : rows) {
    const auto& m = r.summary;
    *md << "| " << r.label << " | " << (r.gap ? Fmt(100.0 * *r.gap, "%.2f %%") : "–") << " | "
        << Fmt(r.psi_all, "%.6g") << " | " << Fmt(r.psi_late, "%.6g") << " | "
        << (m.time_to_1cm_s ? Fmt(*m.time_to_1cm_s, "%.3f s") : "never") << " | "
        << Fmt(m.final_error_m * 1e3) << " | " << m.raw_limit_exceedances << " | "
        << m.filter_active_steps << " | " << m.filter_constraint_steps << " | "
        << m.filter_infeasible_steps << " |\n";
    j->push_back(
        {{"controller", r.label},
         {"relative_gap", r.gap ? nlohmann::json(*r.gap) : nlohmann::json()},
         {"sum_psi", r.psi_all},
         {"sum_psi_after_30s", r.psi_late},
         {"time_to_1cm_s", m.time_to_1cm_s ? nlohmann::json(*m.time_to_1cm_s) : nlohmann::json()},
         {"final_error_m", m.final_error_m},
         {"raw_limit_exceedances", m.raw_limit_exceedances},
         {"filter_active_steps", m.filter_active_steps},
         {"filter_constraint_steps", m.filter_constraint_steps},
         {"filter_infeasible_steps", m.filter_infeasible_steps}});
  }
}

}  // namespace

ReportSection CertifiedSection(const scenarios::Scenario& s, const std::string& certificate_path,
                               double gap_horizon_s, Progress* progress) {
  if (progress) progress->Stage("verified controller (ac-certified) ablation", 0.5);
  const double duration = std::max(60.0, s.duration_s);
  std::vector<AblationRow> rows = AblationRows(s, duration);
  double optimum = 0.0;
  if (gap_horizon_s > 0.0) AddGaps(s, gap_horizon_s, &rows, &optimum);
  const bool trained = verify::HasTrainedWeights(s);
  ReportSection sec;
  sec.title = "Verified controller (ac-certified): does learning help?";
  std::ostringstream md;
  md << "`ac-certified` is lyapac's controller, not the paper's: the actor-critic's command "
        "passes a one-step Lyapunov filter that makes V(e) = ½eᵀQe decrease on the true plant "
        "(README, \"The verified controller\"). Its ablations: `ac-certified-filter` (the filter "
        "alone on u_d, nothing learns) and `ac-certified-prior` (the filter on u_d + J⁺Ke, no "
        "networks). "
     << (trained ? "With weights (`" + s.options.Get<controller::CertifiedOptions>().weights +
                       "`, `lyapac train`): the trained correction toward the ground truth's "
                       "optimum, and the same controller without them. "
                 : std::string("No trained weights were given (`lyapac train`, `--weights`). "))
     << "Runs of " << Fmt(duration, "%g") << " s; Σψ (eq. 5) over the whole run and over [30 s, "
     << Fmt(duration, "%g") << " s], after the transient; the gap against the best-known optimum"
     << (gap_horizon_s > 0.0 ? " " + Fmt(optimum, "%.6f") : std::string(" (not computed)"))
     << ".\n\n";
  nlohmann::json j = nlohmann::json::array();
  AblationTable(rows, gap_horizon_s, &md, &j);
  const AblationRow& learner = rows[0];
  const AblationRow& filter = RowNamed(rows, "ac-certified-filter");
  const AblationRow& prior = RowNamed(rows, "ac-certified-prior");
  const bool beats_filter = learner.psi_late < filter.psi_late;
  const bool beats_prior = learner.psi_late < prior.psi_late;
  const bool gap_beats_prior = learner.gap && prior.gap && *learner.gap < *prior.gap;
  md << "\nAfter the transient, " << learner.label << " "
     << (beats_filter ? "**beats**" : "**does not beat**") << " the filter alone ("
     << Fmt(learner.psi_late, "%.6g") << " vs " << Fmt(filter.psi_late, "%.6g") << ") and "
     << (beats_prior ? "**beats**" : "**does not beat**") << " the prior alone ("
     << Fmt(learner.psi_late, "%.6g") << " vs " << Fmt(prior.psi_late, "%.6g") << ")";
  if (learner.gap && prior.gap) {
    md << "; on the gap it " << (gap_beats_prior ? "**beats**" : "**does not beat**")
       << " the prior (" << Fmt(100.0 * *learner.gap, "%.2f %%") << " vs "
       << Fmt(100.0 * *prior.gap, "%.2f %%") << ")";
  }
  md << ".\n";
  sec.json = {{"ablation", j},
              {"duration_s", duration},
              {"trained", trained},
              {"gap_horizon_s", gap_horizon_s},
              {"learning_beats_filter_only", beats_filter},
              {"learning_beats_prior_only", beats_prior},
              {"learning_gap_beats_prior", gap_beats_prior}};
  if (certificate_path.empty()) {
    md << "\nNo certificate was given to this report (`lyapac report --certificate FILE`); "
          "`lyapac certify SCENARIO --out DIR` proves one.\n";
    sec.json["certificate_path"] = nullptr;
  } else {
    CertificateText(certificate_path, ReadCertificate(certificate_path), &md, &sec.json);
  }
  sec.markdown = md.str();
  sec.html = MarkdownToHtml(sec.markdown);
  return sec;
}

}  // namespace lyapac::reports
