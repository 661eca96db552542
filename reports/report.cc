#include "reports/report.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "controller/registry.h"
#include "reports/gnuplot.h"
#include "reports/provenance.h"
#include "reports/simulation_report.h"

namespace lyapac::reports {

namespace fs = std::filesystem;

namespace {

constexpr int kMaxPlotRows = 2500;

std::string Fmt(double v, const char* f = "%.4g") {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string OptSeconds(const std::optional<double>& v) { return v ? Fmt(*v, "%.3f s") : "never"; }

bool IsAc(const std::string& name) { return controller::ControllerLearns(name); }

void AppendWeights(const controller::Network& n, std::vector<double>* out) {
  for (int j = 0; j < n.W_out.cols(); ++j)
    for (int i = 0; i < n.W_out.rows(); ++i) out->push_back(n.W_out(i, j));
}

}  // namespace

std::string Base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(in[i]) << 16) |
                       (static_cast<unsigned char>(in[i + 1]) << 8) |
                       static_cast<unsigned char>(in[i + 2]);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += k[(v >> 6) & 63];
    out += k[v & 63];
  }
  if (i < in.size()) {
    unsigned v = static_cast<unsigned char>(in[i]) << 16;
    if (i + 1 < in.size()) v |= static_cast<unsigned char>(in[i + 1]) << 8;
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < in.size() ? k[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string HtmlEscape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&':
        o += "&amp;";
        break;
      case '<':
        o += "&lt;";
        break;
      case '>':
        o += "&gt;";
        break;
      case '"':
        o += "&quot;";
        break;
      default:
        o += c;
    }
  }
  return o;
}

std::vector<ControllerRun> RunControllers(const scenarios::Scenario& s, Progress* progress) {
  std::vector<ControllerRun> runs;
  const int n = controller::NumSteps(s.duration_s, s.common.sample_time_s);
  const int stride = std::max(1, n / 1000);
  for (const auto& name : s.controllers) {
    if (progress) progress->Stage("simulate " + name, 1.0);
    ControllerRun run;
    run.name = name;
    auto ctl = controller::MakeController(s, name);
    const auto ref = controller::MakeTrajectory(s.reference);
    controller::SimulationOptions opt = s.simulation();
    const controller::KinematicController* ac = ctl->learns() ? ctl.get() : nullptr;
    if (ac) {
      opt.observer = [&](int k, const controller::KinematicController&) {
        if (k % stride != 0 && k != n - 1) return;
        run.trace_t.push_back(k * s.common.sample_time_s);
        run.trace_actor.emplace_back();
        AppendWeights(*ac->actor_network(), &run.trace_actor.back());
        run.trace_critic.emplace_back();
        AppendWeights(*ac->critic_network(), &run.trace_critic.back());
        if (progress && k % (stride * 50) == 0) progress->Update(static_cast<double>(k) / n);
      };
    }
    run.result = controller::Simulate(*ref, ctl.get(), opt);
    runs.push_back(std::move(run));
  }
  return runs;
}

nlohmann::json CheckPaperClaims(const controller::SimulationSummary& s) {
  nlohmann::json c;
  const bool converged = s.time_to_1cm_s && *s.time_to_1cm_s < 5.0;
  c["error_below_1cm_within_5s"] = {
      {"verdict", converged ? "holds" : "fails"},
      {"evidence",
       s.time_to_1cm_s
           ? "‖e‖ stays below 1 cm from t = " + Fmt(*s.time_to_1cm_s, "%.3f") + " s"
           : "‖e‖ never stays below 1 cm (final " + Fmt(s.final_error_m * 1e3, "%.1f") + " mm)"}};
  const bool sent_ok = s.speed_limit_violations == 0;
  const bool raw_ok = s.raw_limit_exceedances == 0;
  c["joint_speeds_within_limits"] = {
      {"verdict", sent_ok && raw_ok ? "holds" : "fails"},
      {"evidence",
       "controller output beyond a limit in " + std::to_string(s.raw_limit_exceedances) +
           " steps; commands sent beyond a limit: " + std::to_string(s.speed_limit_violations) +
           " (limiting changed " + std::to_string(s.clamped_steps) + " steps)"}};
  return c;
}

namespace {

std::string DataFile(const ControllerRun& r) { return "data/" + r.name + ".dat"; }
std::string WeightsFile(const ControllerRun& r) { return "data/" + r.name + "_weights.dat"; }

void WriteData(const ControllerRun& r, RunDirectory* dir) {
  const auto& st = r.result.steps;
  const size_t stride = std::max<size_t>(1, st.size() / kMaxPlotRows);
  std::string out = "# t q1..q6 u1..u6 x y z xd yd zd e_norm rms actor_norm critic_norm psi\n";
  char b[48];
  for (size_t k = 0; k < st.size(); ++k) {
    // Keep every step of the first second (the transient), then decimate.
    if (k % stride != 0 && st[k].t > 1.0 && k + 1 != st.size()) continue;
    const auto& s = st[k];
    auto add = [&](double v) {
      std::snprintf(b, sizeof b, "%.8g ", v);
      out += b;
    };
    add(s.t);
    for (int i = 0; i < 6; ++i) add(s.q[i]);
    for (int i = 0; i < 6; ++i) add(s.u[i]);
    for (int i = 0; i < 3; ++i) add(s.x[i]);
    for (int i = 0; i < 3; ++i) add(s.x_d[i]);
    add(std::max(s.e_norm, 1e-12));
    add(s.running_rms);
    add(s.actor_norm);
    add(s.critic_norm);
    add(s.psi);
    out += '\n';
  }
  dir->Write(DataFile(r), out);
  if (!r.trace_t.empty()) {
    std::string w = "# t actor W_out (column-major) critic W_out (column-major)\n";
    for (size_t k = 0; k < r.trace_t.size(); ++k) {
      std::snprintf(b, sizeof b, "%.6g", r.trace_t[k]);
      w += b;
      for (double v : r.trace_actor[k]) {
        std::snprintf(b, sizeof b, " %.8g", v);
        w += b;
      }
      for (double v : r.trace_critic[k]) {
        std::snprintf(b, sizeof b, " %.8g", v);
        w += b;
      }
      w += '\n';
    }
    dir->Write(WeightsFile(r), w);
  }
}

struct Figure {
  std::string file;  // figures/<name> without extension
  std::string caption;
};

// One gnuplot body rendered twice (PNG and SVG).
std::string Both(const std::string& file, const std::string& body) {
  return PngTerminal() + "set output " + GnuplotQuote(file + ".png") + "\n" + body + "\n" +
         SvgTerminal() + "set output " + GnuplotQuote(file + ".svg") + "\n" + body +
         "\nunset output\n";
}

// Panels (a)-(c) of the paper's figures for the first actor-critic run: joint angles, joint
// speeds with the limits, and the task-space error.
void AddTrackingFigures(const scenarios::Scenario& s, const ControllerRun& ac, std::string* out,
                        std::vector<Figure>* figs_out) {
  std::string& script = *out;
  std::vector<Figure>& figs = *figs_out;
  const std::string d = GnuplotQuote(DataFile(ac));
  const std::string p = "figures/" + ac.name + "_";
  script +=
      Both(p + "a_joint_angles", "set title " + GnuplotText("Joint angles (" + ac.name + ")") +
                                     "\nset ylabel 'q [rad]'\n"
                                     "plot for [i=1:6] " +
                                     d + " u 1:(column(i+1)) w l lw 1.5 title sprintf('q%d',i)");
  figs.push_back({p + "a_joint_angles", "(a) Joint angles"});
  // Base and shoulder share one limit, elbow and wrists the other (ur-interface.md §5.3).
  const std::string lim =
      ", " + Fmt(s.model.qd_max_rad_s[0], "%.6f") + " w l dt 2 lc rgb 'red' title 'limit j1-j2', " +
      Fmt(-s.model.qd_max_rad_s[0], "%.6f") + " w l dt 2 lc rgb 'red' notitle, " +
      Fmt(s.model.qd_max_rad_s[2], "%.6f") + " w l dt 3 lc rgb 'dark-red' title 'limit j3-j6', " +
      Fmt(-s.model.qd_max_rad_s[2], "%.6f") + " w l dt 3 lc rgb 'dark-red' notitle";
  script += Both(p + "b_joint_speeds",
                 "set title " + GnuplotText("Joint speeds sent (" + ac.name + ")") +
                     "\nset ylabel 'u [rad/s]'\n"
                     "plot for [i=1:6] " +
                     d + " u 1:(column(i+7)) w l lw 1.2 title sprintf('u%d',i)" + lim);
  figs.push_back({p + "b_joint_speeds", "(b) Joint speeds with the joint speed limits"});
  script +=
      Both(p + "c_error",
           "set title " + GnuplotText("Task-space error (" + ac.name + ")") +
               "\nset ylabel '[m]'\n"
               "plot " +
               d + " u 1:20 w l lw 1.5 title '|e|', '' u 1:21 w l lw 1.5 title 'running RMS'");
  figs.push_back({p + "c_error", "(c) Task-space error norm and running RMS error"});
}

// Panels (d)-(f): the output-layer weights of actor and critic, and the end-effector path.
void AddWeightAndPathFigures(const scenarios::Scenario& s, const ControllerRun& ac,
                             std::string* out, std::vector<Figure>* figs_out) {
  std::string& script = *out;
  std::vector<Figure>& figs = *figs_out;
  const std::string d = GnuplotQuote(DataFile(ac));
  const std::string p = "figures/" + ac.name + "_";
  if (!ac.trace_t.empty()) {
    const int cols = static_cast<int>(ac.trace_actor.front().size());
    const std::string w = GnuplotQuote(WeightsFile(ac));
    script += Both(p + "d_actor_weights",
                   "set title " + GnuplotText("Actor output-layer weights (" + ac.name + ")") +
                       "\nset ylabel 'W_{ao}'\n"
                       "plot for [i=2:" +
                       std::to_string(cols + 1) + "] " + w + " u 1:i w l notitle");
    figs.push_back({p + "d_actor_weights", "(d) Actor output-layer weights"});
    script += Both(p + "e_critic_weights",
                   "set title " + GnuplotText("Critic output-layer weights (" + ac.name + ")") +
                       "\nset ylabel 'W_{co}'\n"
                       "plot for [i=" +
                       std::to_string(cols + 2) + ":" + std::to_string(2 * cols + 1) + "] " + w +
                       " u 1:i w l notitle");
    figs.push_back({p + "e_critic_weights", "(e) Critic output-layer weights"});
  }
  script +=
      Both(p + "f_path",
           "set title " +
               GnuplotText("End-effector path vs reference (" + ac.name + ", frame " +
                           std::string(ur::ToString(s.model.frame)) + ")") +
               "\n"
               "set xlabel 'x [m]'\nset ylabel 'y [m]'\nset zlabel 'z [m]'\nset view 60,30\n"
               "splot " +
               d +
               " u 14:15:16 w l lw 1.5 title 'end effector', '' u 17:18:19 w l lw 1.5 dt 2 title "
               "'reference'\n"
               "set xlabel 't [s]'\nunset zlabel");
  figs.push_back({p + "f_path", "(f) End-effector path against the reference"});
}

// The task-space error of every controller on one log axis; curves that coincide to plotting
// precision (ac-gradient and ac-combined when G − G_d = 0) are named in the legend and caption.
void AddErrorAllFigure(const std::vector<ControllerRun>& runs, std::string* script,
                       std::vector<Figure>* figs) {
  std::vector<std::string> names;
  std::vector<std::vector<double>> series;
  for (const auto& r : runs) {
    names.push_back(r.name);
    series.emplace_back();
    for (const auto& st : r.result.steps) series.back().push_back(std::max(st.e_norm, 1e-12));
  }
  const std::vector<int> with = CoincidentSeries(series);
  const std::vector<std::string> legend = CoincidenceLegend(names, with);
  std::string plot = "set title 'Task-space error, every controller'\nset ylabel '‖e‖ [m]'\n" +
                     LogAxisY() + "plot ";
  for (size_t i = 0; i < runs.size(); ++i) {
    plot += (i ? ", " : "") + GnuplotQuote(DataFile(runs[i])) + " u 1:20 w l lw 1.5" +
            (with[i] >= 0 ? " dt 2" : "") + " title " + GnuplotText(legend[i]);
  }
  *script += Both("figures/error_all_controllers", plot + "\n" + LinearAxisY());
  std::string caption = "Task-space error ‖e‖ of every controller (log scale)";
  const std::string note = CoincidenceNote(names, with);
  if (!note.empty()) caption += ". " + note;
  figs->push_back({"figures/error_all_controllers", caption});
}

std::vector<Figure> MakeFigures(const scenarios::Scenario& s,
                                const std::vector<ControllerRun>& runs, RunDirectory* dir) {
  std::vector<Figure> figs;
  std::string script = "set grid\nset key outside right\nset xlabel 't [s]'\n";
  const ControllerRun* ac = nullptr;
  for (const auto& r : runs)
    if (IsAc(r.name) && !ac) ac = &r;
  if (ac) {
    AddTrackingFigures(s, *ac, &script, &figs);
    AddWeightAndPathFigures(s, *ac, &script, &figs);
  }
  AddErrorAllFigure(runs, &script, &figs);
  std::error_code ec;
  fs::create_directories(dir->StagedPath("figures"), ec);
  RunGnuplot(dir->StagedPath(""), "figures/plots", script);
  return figs;
}

// data/, sim/<controller>/, the figures and report.json; returns the figures.
std::vector<Figure> WriteDataAndJson(const scenarios::Scenario& s,
                                     const std::vector<ControllerRun>& runs,
                                     const std::vector<ReportSection>& extra, RunDirectory* dir) {
  dir->Write("scenario.yaml", scenarios::ToYaml(s));
  nlohmann::json rj;
  rj["scenario"] = s.name;
  rj["seed"] = s.seed;
  rj["provenance"] = Provenance();
  for (const auto& r : runs) {
    WriteData(r, dir);
    dir->Write("sim/" + r.name + "/steps.csv", StepsCsv(r.result.steps));
    nlohmann::json sj = SummaryJson(s, r.name, r.result.summary);
    dir->Write("sim/" + r.name + "/summary.json", sj.dump(2) + "\n");
    sj.erase("provenance");
    sj["paper_claims"] = CheckPaperClaims(r.result.summary);
    rj["controllers"][r.name] = sj;
  }
  const std::vector<Figure> figs = MakeFigures(s, runs, dir);
  for (const auto& sec : extra) rj["sections"][sec.title] = sec.json;
  dir->Write("report.json", rj.dump(2) + "\n");
  return figs;
}

// report.md: the run, the closed-loop table.
void MarkdownRuns(const scenarios::Scenario& s, const std::vector<ControllerRun>& runs,
                  std::ostream* out) {
  std::ostream& md = *out;
  md << "# lyapac report: " << s.name << "\n\n" << s.description << "\n\n";
  md << "Seed " << s.seed << ", T = " << s.common.sample_time_s * 1e3 << " ms, " << s.duration_s
     << " s, feed-forward `" << controller::ToString(s.feedforward) << "`, frame `"
     << ur::ToString(s.model.frame) << "`, git `" << GitRevision() << "`.\n\n";
  md << "## Closed-loop runs\n\n";
  md << "| controller | RMS error (last 20 %) [mm] | final error [mm] | time to 1 cm | peak |u| "
        "per joint [rad/s] | raw beyond limit [steps] | clamped steps | Σψ | max ‖G−G_d‖ [m] |\n";
  md << "|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& r : runs) {
    const auto& m = r.result.summary;
    std::string peaks;
    for (int i = 0; i < 6; ++i)
      peaks += (i ? " " : "") + Fmt(m.max_abs_joint_speed_rad_s[i], "%.3f");
    md << "| " << r.name << " | " << Fmt(m.rms_error_m * 1e3) << " | " << Fmt(m.final_error_m * 1e3)
       << " | " << OptSeconds(m.time_to_1cm_s) << " | " << peaks << " | " << m.raw_limit_exceedances
       << " | " << m.clamped_steps << " | " << Fmt(m.accumulated_cost, "%.6g") << " | "
       << Fmt(m.max_G_minus_Gd_norm, "%.3g") << " |\n";
  }
}

// report.md: the paper's claims per controller.
void MarkdownClaims(const std::vector<ControllerRun>& runs, std::ostream* out) {
  std::ostream& md = *out;
  md << "\n## The paper's claims (Sec. IV-C), per controller\n\n| controller | error < 1 cm in < 5 "
        "s | joint speeds within limits |\n|---|---|---|\n";
  for (const auto& r : runs) {
    const auto c = CheckPaperClaims(r.result.summary);
    md << "| " << r.name << " | **" << c["error_below_1cm_within_5s"]["verdict"].get<std::string>()
       << "**: " << c["error_below_1cm_within_5s"]["evidence"].get<std::string>() << " | **"
       << c["joint_speeds_within_limits"]["verdict"].get<std::string>()
       << "**: " << c["joint_speeds_within_limits"]["evidence"].get<std::string>() << " |\n";
  }
  md << "\nA zero max ‖G−G_d‖ means the Lyapunov critic law (eq. 28) cannot move the critic "
        "(docs/design.md, \"Caveat: with u_d = J⁺G/T the law does not act\").\n\n## Figures\n\n";
}

// report.md.
std::string ReportMarkdown(const scenarios::Scenario& s, const std::vector<ControllerRun>& runs,
                           const std::vector<ReportSection>& extra,
                           const std::vector<Figure>& figs) {
  std::ostringstream md;
  MarkdownRuns(s, runs, &md);
  MarkdownClaims(runs, &md);
  for (const auto& f : figs)
    md << "![" << f.caption << "](" << f.file << ".png)\n\n*" << f.caption << "* ([SVG](" << f.file
       << ".svg))\n\n";
  for (const auto& sec : extra) md << "## " << sec.title << "\n\n" << sec.markdown << "\n\n";
  md << "## Provenance\n\n```json\n"
     << Provenance().dump(2) << "\n```\n\n### Resolved scenario\n\n```yaml\n"
     << scenarios::ToYaml(s) << "```\n";
  return md.str();
}

// index.html: head, style, title and the closed-loop table's header.
void HtmlHead(const scenarios::Scenario& s, std::ostream* out) {
  std::ostream& h = *out;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>lyapac report: "
    << HtmlEscape(s.name)
    << "</title>\n<style>body{font-family:sans-serif;max-width:1100px;margin:2em auto;"
       "padding:0 1em;color:#222}*{box-sizing:border-box}"
       // Nothing may be wider than the window (checked at 800 px and 1280 px by the report
       // test): long evidence, ids and file names break anywhere rather than widen a table.
       "table{border-collapse:collapse;font-size:.9em;max-width:100%}td,th{border:1px solid "
       "#bbb;padding:3px 6px;overflow-wrap:anywhere}figure{margin:1em 0}"
       "p,li,figcaption,summary{overflow-wrap:anywhere}"
       "th{background:#eee}img{max-width:100%;border:1px solid "
       "#ddd}.fails{color:#b00;font-weight:bold}"
       ".holds{color:#070;font-weight:bold}pre{background:#f6f6f6;padding:1em;overflow:auto;font-"
       "size:.8em}"
       "</style></head><body>\n";
  h << "<h1>lyapac report: " << HtmlEscape(s.name) << "</h1>\n<p>" << HtmlEscape(s.description)
    << "</p>\n";
  h << "<p>Seed " << s.seed << ", T = " << s.common.sample_time_s * 1e3 << " ms, " << s.duration_s
    << " s, feed-forward <code>" << controller::ToString(s.feedforward) << "</code>, git <code>"
    << HtmlEscape(GitRevision())
    << "</code>.</p>\n<h2>Closed-loop runs</h2>\n<table><tr><th>controller</th>"
       "<th>RMS error (last 20 %) [mm]</th><th>final error [mm]</th><th>time to 1 cm</th><th>peak "
       "|u| [rad/s]</th>"
       "<th>raw beyond limit [steps]</th><th>clamped</th><th>Σψ</th><th>max ‖G−G<sub>d</sub>‖ "
       "[m]</th>"
       "<th>error &lt; 1 cm in &lt; 5 s</th><th>speeds within limits</th></tr>\n";
}

// index.html: one closed-loop table row per controller.
void HtmlRuns(const std::vector<ControllerRun>& runs, std::ostream* out) {
  std::ostream& h = *out;
  for (const auto& r : runs) {
    const auto& m = r.result.summary;
    const auto c = CheckPaperClaims(m);
    std::string peaks;
    for (int i = 0; i < 6; ++i)
      peaks += (i ? " " : "") + Fmt(m.max_abs_joint_speed_rad_s[i], "%.3f");
    const std::string v1 = c["error_below_1cm_within_5s"]["verdict"],
                      v2 = c["joint_speeds_within_limits"]["verdict"];
    h << "<tr><td>" << r.name << "</td><td>" << Fmt(m.rms_error_m * 1e3) << "</td><td>"
      << Fmt(m.final_error_m * 1e3) << "</td><td>" << OptSeconds(m.time_to_1cm_s) << "</td><td>"
      << peaks << "</td><td>" << m.raw_limit_exceedances << "</td><td>" << m.clamped_steps
      << "</td><td>" << Fmt(m.accumulated_cost, "%.6g") << "</td><td>"
      << Fmt(m.max_G_minus_Gd_norm, "%.3g") << "</td><td class=\"" << v1 << "\">" << v1
      << "</td><td class=\"" << v2 << "\">" << v2 << "</td></tr>\n";
  }
}

// index.html (self-contained: images embedded).
std::string ReportHtml(const scenarios::Scenario& s, const std::vector<ControllerRun>& runs,
                       const std::vector<ReportSection>& extra, const std::vector<Figure>& figs,
                       const RunDirectory& dir) {
  std::ostringstream h;
  HtmlHead(s, &h);
  HtmlRuns(runs, &h);
  h << "</table>\n<h2>Figures</h2>\n";
  for (const auto& f : figs) {
    const std::string png = ReadFileOrEmpty(dir.StagedPath(f.file + ".png"));
    h << "<figure><img alt=\"" << HtmlEscape(f.caption) << "\" src=\"data:image/png;base64,"
      << Base64(png) << "\"><figcaption>" << HtmlEscape(f.caption) << " (<a href=\"" << f.file
      << ".svg\">SVG</a>)</figcaption></figure>\n";
  }
  for (const auto& sec : extra)
    h << "<h2>" << HtmlEscape(sec.title) << "</h2>\n" << sec.html << "\n";
  h << "<h2>Provenance</h2>\n<pre>" << HtmlEscape(Provenance().dump(2))
    << "</pre>\n<h3>Resolved scenario</h3>\n<pre>" << HtmlEscape(scenarios::ToYaml(s))
    << "</pre>\n";
  // Marks the page once every image has decoded, and records the page's width against the
  // window's, for the headless-browser test.
  h << "<script>window.addEventListener('load',function(){var im=document.images,ok=0;"
       "for(var i=0;i<im.length;i++){if(im[i].complete&&im[i].naturalWidth>0)ok++;}"
       "document.body.setAttribute('data-images',ok+'/'+im.length);"
       "document.body.setAttribute('data-scroll-width',document.documentElement.scrollWidth);"
       "document.body.setAttribute('data-inner-width',window.innerWidth);});</script>\n"
       "</body></html>\n";
  return h.str();
}

}  // namespace

void WriteReport(const scenarios::Scenario& s, const std::vector<ControllerRun>& runs,
                 const std::vector<ReportSection>& extra, RunDirectory* dir, Progress* progress) {
  if (progress) progress->Stage("write data and figures", 1.0);
  const std::vector<Figure> figs = WriteDataAndJson(s, runs, extra, dir);
  dir->Write("report.md", ReportMarkdown(s, runs, extra, figs));
  dir->Write("index.html", ReportHtml(s, runs, extra, figs, *dir));
}

}  // namespace lyapac::reports
