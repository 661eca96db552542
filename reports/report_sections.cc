#include "reports/report_sections.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "controller/registry.h"
#include "reports/gap_report.h"
#include "reports/gnuplot.h"
#include "reports/verify_report.h"
#include "reports/verify_run.h"
#include "verify/optimality_gap.h"
#include "verify/run.h"

namespace lyapac::reports {

namespace fs = std::filesystem;

namespace {
std::string Fmt(double v, const char* f = "%.6g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}
// A Markdown table cell: pipes escaped so they do not split the cell.
std::string MdCell(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '|') o += '\\';
    o += c;
  }
  return o;
}
// The caption of a gap-study figure, as the simulation panels are captioned.
std::string GapCaption(const verify::GapResult& r, const std::string& plot) {
  if (plot == "joint_speeds.png") {
    std::string ac;
    for (const auto& g : r.controllers) {
      if (ac.empty() && controller::ControllerLearns(g.name)) ac = g.name;
    }
    if (ac.empty() && !r.controllers.empty()) ac = r.controllers.front().name;
    return "Joint speeds u of the optimum against " + ac + " over the " + Fmt(r.horizon_s, "%g") +
           " s horizon, one panel per joint";
  }
  std::vector<std::vector<double>> series{r.optimum_error_norm};
  std::vector<std::string> names{"optimum"};
  for (const auto& g : r.controllers) {
    series.push_back(g.error_norm);
    names.push_back(g.name);
  }
  const std::string note = CoincidenceNote(names, CoincidentSeries(series));
  return "Tracking error norm ‖e‖ of the best known optimum and of every controller over the " +
         Fmt(r.horizon_s, "%g") +
         " s horizon (log scale). The optimum's error rises near the end of the horizon because "
         "the cost has no terminal term: tracking in the last steps costs ψ but no longer lowers "
         "any later cost, so the optimum stops paying for it. That is the optimum of the stated "
         "problem, not a solver fault." +
         (note.empty() ? "" : " " + note);
}

// The gap study's figures with their captions and SVG links (Markdown and HTML).
void GapFigures(const verify::GapResult& r, const std::vector<std::string>& plots,
                const RunDirectory& dir, std::ostream* md, std::ostream* h) {
  for (const auto& p : plots) {
    const std::string caption = GapCaption(r, p);
    const std::string svg = "gap/" + fs::path(p).replace_extension(".svg").string();
    *md << "![" << caption << "](gap/" << p << ")\n\n*" << caption << "* ([SVG](" << svg
        << "))\n\n";
    const std::string png = ReadFileOrEmpty(dir.StagedPath("gap/" + p));
    if (!png.empty()) {
      *h << "<figure><img alt=\"" << HtmlEscape(caption) << "\" src=\"data:image/png;base64,"
         << Base64(png) << "\"><figcaption>" << HtmlEscape(caption) << " (<a href=\"" << svg
         << "\">SVG</a>)</figcaption></figure>\n";
    }
  }
}

}  // namespace

ReportSection GapSection(const scenarios::Scenario& s, const std::string& /*scenario_path*/,
                         const std::vector<std::string>& /*overrides*/, double horizon_s,
                         RunDirectory* dir, Progress* progress) {
  if (progress) progress->Stage("optimality gap (multi-start ground truth)", 1.0);
  verify::GapOptions o;
  o.horizon_s = horizon_s;
  o.controllers = s.controllers;
  // `lyapac gap`'s defaults: the best known optimum of the multi-start by the Riccati backend
  // (verify/multi_start.h), Ipopt re-solving it from its solution as the check. A multi-start of
  // Ipopt solves would take ~30 times one solve.
  std::string why;
  if (!o.IsValid(&why)) throw std::invalid_argument(why);
  const verify::GapResult r = ComputeScenarioGap(s, o);
  const std::vector<std::string> plots = WriteGapReport(r, s, dir->StagedPath("gap"));
  ReportSection sec;
  sec.title = "Optimality gap (best known optimum, horizon " + Fmt(horizon_s, "%g") + " s)";
  sec.json = GapJson(r);
  std::ostringstream md, h;
  const std::string policy =
      r.multi_start ? "best known optimum of " + std::to_string(r.multi_start->starts.size()) +
                          " starts (" + std::to_string(r.multi_start->optima.size()) +
                          " distinct local optima; best from `" + r.initial_guess +
                          "`; a local optimum, see gap/gap.md)"
                    : "one start (`" + r.initial_guess + "`)";
  md << "Files in `gap/` (gap.json, gap.csv, gap.md). Ground truth: " << policy << ", "
     << r.optimum.BriefReport();
  if (r.ipopt_check) {
    md << "; Ipopt from its solution: " << Fmt(r.ipopt_check->cost) << " ("
       << solvers::ToString(r.ipopt_check->status) << ")";
  }
  md << "\n\n| controller | cost Σψ | absolute gap | relative gap |\n|---|---|---|---|\n";
  md << "| optimum | " << Fmt(r.optimum.cost) << " | 0 | 0 |\n";
  h << "<p>Files in <code>gap/</code>. Ground truth: " << HtmlEscape(policy) << ", <code>"
    << HtmlEscape(r.optimum.BriefReport()) << "</code>"
    << (r.optimum_converged() ? "" : " <span class=\"fails\">NOT CONVERGED: gaps not valid</span>")
    << "</p>\n<table><tr><th>controller</th><th>cost Σψ</th><th>absolute gap</th><th>relative "
       "gap</th></tr>\n"
    << "<tr><td>optimum</td><td>" << Fmt(r.optimum.cost) << "</td><td>0</td><td>0</td></tr>\n";
  for (const auto& g : r.controllers) {
    md << "| " << g.name << " | " << Fmt(g.cost) << " | " << Fmt(g.absolute_gap) << " | "
       << Fmt(100.0 * g.relative_gap, "%.4g %%") << " |\n";
    h << "<tr><td>" << HtmlEscape(g.name) << "</td><td>" << Fmt(g.cost) << "</td><td>"
      << Fmt(g.absolute_gap) << "</td><td>" << Fmt(100.0 * g.relative_gap, "%.4g %%")
      << "</td></tr>\n";
  }
  h << "</table>\n";
  if (r.multi_start) {
    md << "\nThe local optima the multi-start found (the first is the best known optimum):\n\n"
       << LocalOptimaTable(r, /*html=*/false);
    h << "<p>The local optima the multi-start found (the first is the best known optimum):</p>\n"
      << LocalOptimaTable(r, /*html=*/true);
  }
  if (!r.optimum_converged())
    md << "\n**The ground truth did not converge: the gaps are not valid.**\n";
  md << "\nψ uses u_d = " << r.feedforward_rule
     << " along the IK reference joint path for every controller and the optimum (see "
        "gap/gap.md).\n\n";
  GapFigures(r, plots, *dir, &md, &h);
  sec.markdown = md.str();
  sec.html = h.str();
  return sec;
}

namespace {

// The report's verification configuration: defaults, the scenario's seed, samples rounded
// down to a multiple of the samplers' count (at least one each).
verify::VerifyRunConfig ReportVerifyConfig(const scenarios::Scenario& s,
                                           const std::string& scenario_path,
                                           const std::vector<std::string>& overrides,
                                           std::int64_t samples, int discretization_states) {
  verify::VerifyRunConfig cfg;
  cfg.scenario_path = scenario_path;
  cfg.overrides = overrides;
  cfg.seed = s.seed;
  const std::int64_t k = static_cast<std::int64_t>(cfg.samplers.size());
  cfg.samples = std::max<std::int64_t>(k, samples / k * k);
  cfg.sampling.seed = cfg.seed;
  cfg.constants.seed = cfg.seed;
  cfg.falsify.seed = cfg.seed;
  cfg.discretization_states = discretization_states;
  SetScenarioSubject(s, &cfg);
  cfg.Validate();
  return cfg;
}

// Design constants, the sweep, the later stages and verdicts; the run written to `verify/`.
verify::VerifyOutcome RunReportVerification(const scenarios::Scenario& s,
                                            const verify::VerifyRunConfig& cfg, int threads,
                                            RunDirectory* dir, Progress* progress) {
  if (progress) progress->Stage("verify: design constants", 0.2);
  verify::VerifyOutcome o;
  o.constants = verify::ComputeDesignConstants(s, cfg.constants);
  if (progress) progress->Stage("verify: sweep", 1.0);
  verify::SweepOptions so = cfg.MakeSweepOptions(threads, 0, 1);
  so.progress = [&](std::int64_t d, std::int64_t total) {
    if (progress && total > 0)
      progress->Update(static_cast<double>(d) / static_cast<double>(total));
  };
  o.records = verify::RunSweep(s, o.constants, so, &o.sweep_seconds);
  o.complete = true;
  if (progress) progress->Stage("verify: trajectory, falsification, CVODE", 1.0);
  verify::Postprocess(s, cfg, &o);
  {
    RunDirectory vdir(dir->StagedPath("verify"));
    const nlohmann::json timing{
        {"threads", threads}, {"sweep_s", o.sweep_seconds}, {"samples", o.records.size()}};
    WriteVerifyRun(&vdir, s, cfg, o, ShardInfo{0, 1}, timing);
    vdir.Commit();
  }
  return o;
}

// The section's opening: files and design constants, then the verdict table's header.
void VerifySectionHead(const verify::VerifyOutcome& o, std::ostream* md_out, std::ostream* h_out) {
  std::ostream& md = *md_out;
  std::ostream& h = *h_out;
  const auto& c = o.constants;
  md << "Files in `verify/` (verify.json, verify.md, samples.csv, counterexamples/).\n\n"
     << "Design constants: λ_J = " << Fmt(c.lambda_J) << " m/rad, ‖Q‖ = " << Fmt(c.norm_Q)
     << ", ‖R‖ = " << Fmt(c.norm_R) << ", K_J = " << Fmt(c.K_J) << ", σ_M = " << Fmt(c.sigma_M)
     << ", φ_cM = " << Fmt(c.phi_cM) << ", ε_cM = " << Fmt(c.eps_cM) << " ("
     << c.critic_bound_method << "), Γ_min = " << Fmt(c.gamma_min) << ", Γ = " << Fmt(c.gamma)
     << ", UUB radii r_e = " << Fmt(c.r_e) << " m, r_ue = " << Fmt(c.r_ue)
     << " rad/s.\n\n| claim | verdict | evidence |\n|---|---|---|\n";
  h << "<p>Files in <code>verify/</code>. λ<sub>J</sub> = " << Fmt(c.lambda_J)
    << " m/rad, K<sub>J</sub> = " << Fmt(c.K_J) << ", Γ<sub>min</sub> = " << Fmt(c.gamma_min)
    << ", Γ = " << Fmt(c.gamma) << ", φ<sub>cM</sub> = " << Fmt(c.phi_cM)
    << ", ε<sub>cM</sub> = " << Fmt(c.eps_cM) << ", r<sub>e</sub> = " << Fmt(c.r_e)
    << " m, r<sub>ue</sub> = " << Fmt(c.r_ue) << " rad/s.</p>\n"
    << "<table><tr><th>claim</th><th>verdict</th><th>evidence</th></tr>\n";
}

// The headline of an evidence text for report.md's verdict table: its first clause (up to the
// first "; "), cut at a word boundary to at most kMaxChars characters with an ellipsis.
std::string ShortEvidence(const std::string& evidence) {
  constexpr size_t kMaxChars = 140;
  std::string s = evidence.substr(0, evidence.find("; "));
  // Count code points, not bytes: the evidence is UTF-8 (‖e‖, Γ, ΔL_c).
  auto chars = [](const std::string& t) {
    size_t n = 0;
    for (unsigned char c : t) n += (c & 0xC0) != 0x80;
    return n;
  };
  if (chars(s) <= kMaxChars) return s;
  while (chars(s) > kMaxChars - 2) {
    const size_t space = s.rfind(' ');
    if (space != std::string::npos && space > 0) {
      s.erase(space);
    } else {  // one long word: drop its last code point
      size_t end = s.size() - 1;
      while (end > 0 && (static_cast<unsigned char>(s[end]) & 0xC0) == 0x80) --end;
      s.erase(end);
    }
  }
  return s + " …";
}

// One verdict row per claim: report.md gets the headline of the evidence and a link to the full
// text in verify/verify.md; the HTML gets the headline with the full text folded under it.
void VerifySectionRows(const verify::VerifyOutcome& o, std::ostream* md_out, std::ostream* h_out) {
  std::ostream& md = *md_out;
  std::ostream& h = *h_out;
  for (const auto& v : o.verdicts) {
    const std::string st(verify::ToString(v.status));
    std::string ev = v.evidence;
    if (!v.counterexample_file.empty()) ev += "; counterexample: verify/" + v.counterexample_file;
    const std::string brief = ShortEvidence(v.evidence);
    md << "| " << MdCell(v.claim) << " | **" << st << "** | " << MdCell(brief)
       << " ([full evidence](verify/verify.md#verdicts)) |\n";
    h << "<tr><td>" << HtmlEscape(v.claim) << "</td><td class=\""
      << (st == "holds"   ? "holds"
          : st == "fails" ? "fails"
                          : "")
      << "\">" << st << "</td><td>";
    if (brief == ev) {
      h << HtmlEscape(ev);
    } else {
      h << "<details><summary>" << HtmlEscape(brief) << "</summary>" << HtmlEscape(ev)
        << "</details>";
    }
    h << "</td></tr>\n";
  }
}

}  // namespace

ReportSection VerifySection(const scenarios::Scenario& s, const std::string& scenario_path,
                            const std::vector<std::string>& overrides, std::int64_t samples,
                            int discretization_states, int threads, RunDirectory* dir,
                            Progress* progress) {
  const verify::VerifyRunConfig cfg =
      ReportVerifyConfig(s, scenario_path, overrides, samples, discretization_states);
  const verify::VerifyOutcome o = RunReportVerification(s, cfg, threads, dir, progress);
  ReportSection sec;
  sec.title = "Verification (" + std::to_string(cfg.samples) + " sampled states)";
  sec.json = VerifyJson(s, cfg, o, ShardInfo{0, 1});
  std::ostringstream md, h;
  VerifySectionHead(o, &md, &h);
  VerifySectionRows(o, &md, &h);
  h << "</table>\n";
  sec.markdown = md.str();
  sec.html = h.str();
  return sec;
}

}  // namespace lyapac::reports
