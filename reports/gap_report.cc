#include "reports/gap_report.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <utility>

#include "controller/registry.h"
#include "reports/gnuplot.h"
#include "reports/provenance.h"
#include "reports/report.h"
#include "reports/run_directory.h"

namespace lyapac::reports {

namespace {

constexpr const char* kFeedForwardNote =
    "u_d is one fixed sequence: the scenario's feed-forward rule evaluated along the IK "
    "reference joint path (the joint path that puts the tool on x_d(k), from q(0)); the optimum "
    "and every controller are scored with this same psi. A controller's own accumulated cost "
    "(psi with the u_d it computed along its own states) is reported beside it as own_cost.";

std::string Fmt(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), fmt, v);
  return buf;
}

size_t AcIndex(const verify::GapResult& r) {
  for (size_t i = 0; i < r.controllers.size(); ++i) {
    if (controller::ControllerLearns(r.controllers[i].name)) return i;
  }
  return 0;
}

nlohmann::json SolverJson(const solvers::Summary& s, const std::string& initial_guess) {
  return {{"backend", std::string(solvers::ToString(s.backend))},
          {"status", std::string(solvers::ToString(s.status))},
          {"converged", s.converged()},
          {"message", s.message},
          {"iterations", s.iterations},
          {"solve_time_s", s.solve_time_s},
          {"constraint_violation", s.constraint_violation},
          {"kkt_residual", s.kkt_residual},
          {"reduced_gradient",
           std::isnan(s.reduced_gradient) ? nlohmann::json() : nlohmann::json(s.reduced_gradient)},
          {"initial_guess", initial_guess}};
}

// The names of the error series of gap.csv (optimum first) and, for each, the earlier series
// it coincides with to plotting precision (-1: none).
std::vector<int> CoincidentErrorSeries(const verify::GapResult& r,
                                       std::vector<std::string>* names) {
  std::vector<std::vector<double>> series{r.optimum_error_norm};
  names->assign(1, "optimum");
  for (const auto& g : r.controllers) {
    series.push_back(g.error_norm);
    names->push_back(g.name);
  }
  return CoincidentSeries(series);
}

// The error-norm figure body: optimum and every controller on a log axis with powers-of-ten
// ticks; names from the data are not read as enhanced text.
std::string ErrorPlotBody(const verify::GapResult& r) {
  std::ostringstream g;
  std::vector<std::string> names;
  const std::vector<int> with = CoincidentErrorSeries(r, &names);
  const std::vector<std::string> legend = CoincidenceLegend(names, with);
  g << "set title "
    << GnuplotText("Tracking error norm, " + r.scenario_name + ", horizon " +
                   Fmt("%g", r.horizon_s) +
                   " s (optimum: " + std::string(solvers::ToString(r.optimum.status)) + ")")
    << "\n";
  g << "set xlabel 't [s]'\nset ylabel '‖e‖ [m]'\n" << LogAxisY();
  g << "plot 'gap.csv' using 2:3 with lines lw 3 lc rgb 'black' title 'optimum'";
  // Distinct colours and dash patterns: controllers whose curves coincide (e.g. ac-gradient
  // and ac-combined when G − G_d = 0) stay distinguishable, and the legend names them.
  static const char* kColors[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728",
                                  "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  for (size_t i = 0; i < r.controllers.size(); ++i) {
    g << ", '' using 2:" << 4 + i << " with lines lw 2 dt " << 1 + (i % 5) << " lc rgb '"
      << kColors[i % 8] << "' title " << GnuplotText(legend[i + 1]);
  }
  g << "\n" << LinearAxisY() << "unset title\n";
  return g.str();
}

// The joint-speed figure body: six panels, the optimum against the first learning controller.
std::string JointSpeedsPlotBody(const verify::GapResult& r) {
  std::ostringstream g;
  const size_t nc = r.controllers.size();
  const std::string ac = nc ? r.controllers[AcIndex(r)].name : "";
  g << "set multiplot layout 2,3 title " << GnuplotText("Joint speeds: optimum vs " + ac) << "\n";
  g << "unset key\nset xtics autofreq\n";
  for (int j = 0; j < 6; ++j) {
    g << "set title 'joint " << j + 1 << "'\nset xlabel 't [s]'\nset ylabel 'u [rad/s]'\n";
    if (j == 0) g << "set key inside top right font ',9' box opaque\n";
    g << "plot 'joint_speeds.csv' using 2:" << 3 + j
      << " with lines lw 2 lc rgb 'black' title 'optimum'";
    if (nc)
      g << ", '' using 2:" << 9 + j << " with lines lw 1 lc rgb 'red' title " << GnuplotText(ac);
    g << "\n";
    if (j == 0) g << "unset key\n";
  }
  g << "unset multiplot\n";
  return g.str();
}

// gnuplot script for both plots, PNG and SVG, run in the staging directory.
std::string PlotScript(const verify::GapResult& r) {
  std::ostringstream g;
  g << "set datafile separator ','\nset key outside right\nset grid\n";
  const std::string err = ErrorPlotBody(r);
  g << PngTerminal(1100, 600) << "set output 'error_norm.png'\n" << err;
  g << SvgTerminal(1100, 600) << "set output 'error_norm.svg'\n" << err << "unset output\n";
  const std::string speeds = JointSpeedsPlotBody(r);
  g << PngTerminal(1200, 800) << "set output 'joint_speeds.png'\n" << speeds;
  g << SvgTerminal(1200, 800) << "set output 'joint_speeds.svg'\n" << speeds << "unset output\n";
  return g.str();
}

constexpr const char* kBestKnownNote =
    "best known optimum: the lowest cost among the converged solves from the fixed start set "
    "(zero, the IK reference path, every registered controller's run, seeded smooth "
    "perturbations, horizon continuation; verify/multi_start.h). The problem is not convex (a "
    "6-DoF arm on a 3-D task has a 3-D null space and up to eight IK branches): this is a local "
    "optimum, the lowest lyapac found, not a proof of a global one. A gap against it is a lower "
    "bound of the gap against the global optimum.";

// Where the Ipopt and NLopt checks start: the single start's guess, or the best known
// optimum's solution.
std::string CheckStart(const verify::GapResult& r) {
  return r.multi_start ? "the best known optimum's solution (from " + r.initial_guess + ")"
                       : r.initial_guess;
}

// The multi-start block of gap.json.
nlohmann::json MultiStartJson(const verify::GapResult& r) {
  const verify::MultiStartResult& m = *r.multi_start;
  nlohmann::json optima = nlohmann::json::array();
  for (const verify::LocalOptimum& o : m.optima) {
    optima.push_back({{"cost", o.cost},
                      {"count", o.count},
                      {"first_start", o.first_start},
                      {"final_error_m", o.final_error_m},
                      {"q_final_rad", std::vector<double>(o.q_final.data(), o.q_final.data() + 6)},
                      {"branch", o.branch}});
  }
  nlohmann::json starts = nlohmann::json::array();
  for (const verify::StartOutcome& o : m.starts) {
    nlohmann::json j = {{"name", o.name},
                        {"status", std::string(solvers::ToString(o.status))},
                        {"converged", o.converged},
                        {"iterations", o.iterations},
                        {"solve_time_s", o.solve_time_s}};
    j["cost"] = std::isfinite(o.cost) ? nlohmann::json(o.cost) : nlohmann::json();
    j["start_cost"] = std::isfinite(o.start_cost) ? nlohmann::json(o.start_cost) : nlohmann::json();
    j["local_optimum"] = o.optimum >= 0 ? nlohmann::json(o.optimum) : nlohmann::json();
    if (!o.failure.empty()) j["failure"] = o.failure;
    starts.push_back(std::move(j));
  }
  return {{"policy", "multi-start"},
          {"best_known_optimum", r.optimum.cost},
          {"meaning", kBestKnownNote},
          {"seed", m.options.seed},
          {"perturbed_starts", m.options.perturbed_starts},
          {"perturbation_fraction", m.options.perturbation_fraction},
          {"continuation", m.options.continuation},
          {"cluster_cost_rel_tol", m.options.cluster_cost_rel_tol},
          {"cluster_q_tol_rad", m.options.cluster_q_tol_rad},
          {"starts", m.starts.size()},
          {"converged", m.converged},
          {"distinct_local_optima", m.optima.size()},
          {"best_start", m.best >= 0 ? m.starts[m.best].name : ""},
          {"threads", m.threads},
          {"local_optima", optima},
          {"start_outcomes", starts}};
}

}  // namespace

nlohmann::json GapJson(const verify::GapResult& r) {
  nlohmann::json j;
  j["scenario"] = r.scenario_name;
  j["horizon_s"] = r.horizon_s;
  j["horizon_steps"] = r.horizon_steps;
  j["sample_time_s"] = r.sample_time_s;
  j["optimal_cost"] = r.optimum.cost;
  j["optimal"] = r.optimum_converged();
  j["status"] = std::string(solvers::ToString(r.optimum.status));
  j["solver"] = SolverJson(r.optimum, r.initial_guess);
  if (r.multi_start) {
    j["ground_truth"] = MultiStartJson(r);
  } else {
    j["ground_truth"] = {
        {"policy", r.policy},
        {"meaning", "one start (" + r.initial_guess +
                        "): a local optimum from that start only; the default multi-start "
                        "gives the best known optimum"}};
  }
  if (r.ipopt_check) {
    // The same problem by Ipopt, beside the backend that gave the optimum: from the same guess
    // (one start) or from the best known optimum's solution (multi-start).
    const solvers::Summary& c = *r.ipopt_check;
    j["ipopt_check"] = SolverJson(c, CheckStart(r));
    j["ipopt_check"]["cost"] = c.cost;
    j["ipopt_check"]["relative_difference"] = (r.optimum.cost - c.cost) / c.cost;
    double du = 0.0;
    if (c.solution.horizon() == r.optimum.solution.horizon()) {
      for (int k = 0; k < c.solution.horizon(); ++k) {
        du = std::max(du, (c.solution.u[k] - r.optimum.solution.u[k]).cwiseAbs().maxCoeff());
      }
    }
    j["ipopt_check"]["max_control_difference_rad_s"] = du;
    j["ipopt_check"]["speedup"] = c.solve_time_s / r.optimum.solve_time_s;
  }
  if (r.cross_check) {
    j["cross_check"] = SolverJson(*r.cross_check, CheckStart(r));
    j["cross_check"]["cost"] = r.cross_check->cost;
    j["cross_check"]["applicable"] = r.cross_check_applicable;
    j["cross_check"]["relative_difference"] =
        (r.cross_check->cost - r.optimum.cost) / r.optimum.cost;
    j["cross_check"]["note"] =
        "NLopt L-BFGS, speed limits as bounds, position limits dropped, from " + CheckStart(r);
  }
  j["feedforward"] = {{"rule", r.feedforward_rule},
                      {"evaluated_along", "ik_reference_joint_path"},
                      {"note", kFeedForwardNote}};
  j["bounds"] = {{"speed_limits", r.speed_limits}, {"position_limits", r.position_limits}};
  // The error deadline the ground truth held (null: none): ‖e(k)‖ <= radius for k >= step.
  j["deadline"] = r.deadline_s ? nlohmann::json{{"time_s", *r.deadline_s},
                                                {"step", r.deadline_step},
                                                {"radius_m", r.deadline_radius_m}}
                               : nlohmann::json();
  j["cost"] =
      "sum_{k=0}^{N-1} psi(k), psi = 1/2 (e'Qe + u_e'Ru_e), u_e = u_d - u; no terminal term";
  nlohmann::json c = nlohmann::json::object();
  for (const verify::ControllerGap& g : r.controllers) {
    c[g.name] = {{"cost", g.cost},
                 {"absolute_gap", g.absolute_gap},
                 {"relative_gap", g.relative_gap},
                 {"gap_valid", r.optimum_converged()},
                 {"own_cost", g.own_cost},
                 {"bound_violation", g.bound_violation},
                 {"rms_error_m", g.simulation.rms_error_m},
                 {"final_error_m", g.simulation.final_error_m},
                 {"clamped_steps", g.simulation.clamped_steps},
                 {"below_best_known", g.below_best_known}};
  }
  j["controllers"] = c;
  j["provenance"] = Provenance();
  return j;
}

std::string GapCsv(const verify::GapResult& r) {
  std::ostringstream o;
  o.precision(12);
  o << "k,t_s,optimum_e_norm_m";
  for (const auto& g : r.controllers) o << "," << g.name << "_e_norm_m";
  o << "\n";
  for (int k = 0; k <= r.horizon_steps; ++k) {
    o << k << "," << k * r.sample_time_s << ","
      << (k < static_cast<int>(r.optimum_error_norm.size()) ? r.optimum_error_norm[k] : NAN);
    for (const auto& g : r.controllers) o << "," << g.error_norm[k];
    o << "\n";
  }
  return o.str();
}

std::string JointSpeedsCsv(const verify::GapResult& r) {
  std::ostringstream o;
  o.precision(12);
  const bool has_ac = !r.controllers.empty();
  const std::string ac = has_ac ? r.controllers[AcIndex(r)].name : "";
  o << "k,t_s";
  for (int j = 1; j <= 6; ++j) o << ",optimum_u" << j;
  for (int j = 1; j <= 6 && has_ac; ++j) o << "," << ac << "_u" << j;
  o << "\n";
  const auto& opt = r.optimum.solution.u;
  for (int k = 0; k < r.horizon_steps; ++k) {
    o << k << "," << k * r.sample_time_s;
    for (int j = 0; j < 6; ++j) o << "," << (k < static_cast<int>(opt.size()) ? opt[k][j] : NAN);
    if (has_ac) {
      const auto& u = r.controllers[AcIndex(r)].trajectory.u[k];
      for (int j = 0; j < 6; ++j) o << "," << u[j];
    }
    o << "\n";
  }
  return o.str();
}

std::string LocalOptimaTable(const verify::GapResult& r, bool html) {
  if (!r.multi_start) return "";
  std::ostringstream m;
  const verify::MultiStartResult& ms = *r.multi_start;
  const char* head[] = {"local optimum", "cost",       "starts that reached it",
                        "first start",   "‖e(N)‖ [m]", "branch of q(N)"};
  if (html) {
    m << "<table><tr>";
    for (const char* c : head) m << "<th>" << c << "</th>";
    m << "</tr>\n";
  } else {
    m << "|";
    for (const char* c : head) m << " " << c << " |";
    m << "\n|---|---|---|---|---|---|\n";
  }
  for (size_t i = 0; i < ms.optima.size(); ++i) {
    const verify::LocalOptimum& o = ms.optima[i];
    const std::vector<std::string> cells = {
        std::to_string(i), Fmt("%.10g", o.cost),         std::to_string(o.count),
        o.first_start,     Fmt("%.3e", o.final_error_m), o.branch.empty() ? "-" : o.branch};
    if (html) {
      m << "<tr>";
      for (const std::string& c : cells) m << "<td>" << HtmlEscape(c) << "</td>";
      m << "</tr>\n";
    } else {
      m << "|";
      for (size_t c = 0; c < cells.size(); ++c) {
        m << " " << (c == 3 ? "`" + cells[c] + "`" : cells[c]) << " |";
      }
      m << "\n";
    }
  }
  if (html) m << "</table>\n";
  return m.str();
}

// gap.md's paragraph on what the optimum is: the multi-start's best known optimum, its local
// optima and the starts that did not converge, or the single start.
std::string GroundTruthMarkdown(const verify::GapResult& r) {
  std::ostringstream m;
  const solvers::Summary& s = r.optimum;
  if (r.multi_start) {
    const verify::MultiStartResult& ms = *r.multi_start;
    m << "Best known optimum: **" << Fmt("%.10g", s.cost) << "** (multi-start: " << ms.starts.size()
      << " starts, " << ms.converged << " converged, " << ms.optima.size()
      << " distinct local optima; seed " << ms.options.seed << ").\n\n"
      << kBestKnownNote << "\n\n";
    m << LocalOptimaTable(r, /*html=*/false);
    int failed = 0;
    for (const verify::StartOutcome& o : ms.starts) failed += o.converged ? 0 : 1;
    m << "\n" << failed << " start(s) did not converge";
    for (const verify::StartOutcome& o : ms.starts) {
      if (!o.converged) {
        m << "; `" << o.name << "`: " << (o.failure.empty() ? "not converged" : o.failure);
      }
    }
    m << ". Every start's outcome is in gap.json (`ground_truth.start_outcomes`).\n\n";
  } else {
    m << "Optimal cost (one start, `" << r.policy << "`: a local optimum from that start only): **"
      << Fmt("%.10g", s.cost) << "**\n\n";
  }
  return m.str();
}

std::string GapMarkdown(const verify::GapResult& r) {
  std::ostringstream m;
  const solvers::Summary& s = r.optimum;
  m << "# Optimality gap: " << r.scenario_name << ", horizon " << r.horizon_s
    << " s (N = " << r.horizon_steps << ", T = " << r.sample_time_s << " s)\n\n";
  if (!r.optimum_converged()) {
    m << "> **WARNING: the ground-truth solve did NOT converge (status `"
      << solvers::ToString(s.status) << "`, " << s.message
      << "). The costs below are compared with the best point the solver found, which is not "
         "an optimum: the gaps are NOT valid.**\n\n";
  }
  m << "Ground truth: " << solvers::ToString(s.backend) << ", status `"
    << solvers::ToString(s.status) << "` (" << s.message << "), " << s.iterations << " iterations, "
    << Fmt("%.2f", s.solve_time_s) << " s, constraint violation "
    << Fmt("%.2e", s.constraint_violation) << ", KKT residual " << Fmt("%.2e", s.kkt_residual)
    << ", started from `" << r.initial_guess << "`.\n\n";
  m << GroundTruthMarkdown(r);
  if (r.ipopt_check) {
    const solvers::Summary& c = *r.ipopt_check;
    m << "Ipopt on the same problem from "
      << (r.multi_start ? "the best known optimum's solution" : "the same start") << ": status `"
      << solvers::ToString(c.status) << "`, cost " << Fmt("%.10g", c.cost)
      << ", relative difference " << Fmt("%.2e", (s.cost - c.cost) / c.cost) << ", " << c.iterations
      << " iterations, " << Fmt("%.2f", c.solve_time_s) << " s.\n\n";
  }
  if (r.cross_check) {
    const solvers::Summary& c = *r.cross_check;
    m << "Cross-check (NLopt L-BFGS, speed limits as bounds, position limits dropped"
      << (r.cross_check_applicable ? "" : " — NOT applicable: Ipopt has a position limit active")
      << "): status `" << solvers::ToString(c.status) << "`, cost " << Fmt("%.10g", c.cost)
      << ", relative difference " << Fmt("%.2e", (c.cost - s.cost) / s.cost) << ", " << c.iterations
      << " evaluations, " << Fmt("%.2f", c.solve_time_s) << " s.\n\n";
  }
  m << "| controller | cost | absolute gap | relative gap | own cost | RMS error (last 20 %) [m] "
       "| clamped steps |\n|---|---|---|---|---|---|---|\n";
  for (const auto& g : r.controllers) {
    m << "| " << g.name << " | " << Fmt("%.10g", g.cost) << " | " << Fmt("%.6g", g.absolute_gap)
      << " | " << Fmt("%.4g", g.relative_gap) << (r.optimum_converged() ? "" : " (invalid)")
      << " | " << Fmt("%.6g", g.own_cost) << " | " << Fmt("%.3e", g.simulation.rms_error_m) << " | "
      << g.simulation.clamped_steps << " |\n";
  }
  for (const auto& g : r.controllers) {
    if (g.below_best_known) {
      m << "\n> **WARNING: " << g.name << "'s cost is below the best known optimum**: the "
        << "ground truth missed a better optimum (its run is one of the starts, so a converged "
        << "solve from it should not end above it).\n";
    }
  }
  m << "\n## What the numbers mean\n\n";
  m << "- Cost: sum over k = 0..N-1 of psi(k) = 1/2 (e'Qe + u_e'Ru_e), u_e = u_d - u, no "
       "terminal term (what a simulation of N steps accumulates).\n";
  m << "- Feed-forward (`" << r.feedforward_rule << "`): " << kFeedForwardNote << "\n";
  m << "- Bounds in the ground truth: joint speed limits "
    << (r.speed_limits ? "enforced" : "not enforced") << ", joint position limits "
    << (r.position_limits ? "enforced" : "not enforced")
    << ". The controllers clamp their commands to the speed limits as the scenario says.\n";
  if (r.deadline_s) {
    m << "- Error deadline in the ground truth: ||e(k)|| <= " << r.deadline_radius_m
      << " m at every step from k = " << r.deadline_step << " (t >= " << *r.deadline_s
      << " s), a hard constraint (Ipopt). The optimum is the best plan that meets it; a "
         "controller's bound_violation includes how far it misses it (m).\n";
  }
  m << "- Every controller is simulated in closed loop from the same q(0) over the same N steps.\n";
  m << "- The optimum's error rises near the end of the horizon because the cost has no terminal "
       "term: tracking in the last steps is paid for in ψ but no longer lowers any later cost, so "
       "the optimum stops paying for it. This is the optimum of the stated problem, not a solver "
       "fault.\n";
  m << "\nFiles: gap.json, gap.csv (error norms), joint_speeds.csv, error_norm.{png,svg}, "
       "joint_speeds.{png,svg} (script: plot.gp), scenario.yaml.\n";
  return m.str();
}

verify::GapOptions ScenarioGapOptions(const scenarios::Scenario& scenario,
                                      verify::GapOptions options) {
  if (options.controllers.empty()) options.controllers = scenario.controllers;
  return options;
}

verify::GapResult ComputeScenarioGap(const scenarios::Scenario& scenario,
                                     verify::GapOptions options) {
  verify::GapResult r =
      verify::ComputeOptimalityGap(scenario, ScenarioGapOptions(scenario, std::move(options)));
  r.scenario_name = scenario.name;
  return r;
}

std::vector<std::string> WriteGapReport(const verify::GapResult& r,
                                        const scenarios::Scenario& scenario,
                                        const std::filesystem::path& out_dir,
                                        const nlohmann::json* shards) {
  RunDirectory dir(out_dir);
  scenarios::Scenario cut = scenario;  // as run: the controllers' feed-forward is for the horizon
  cut.duration_s = r.horizon_s;
  dir.Write("scenario.yaml", scenarios::ToYaml(cut));
  dir.Write("gap.csv", GapCsv(r));
  dir.Write("joint_speeds.csv", JointSpeedsCsv(r));
  std::vector<std::string> plots;
  std::string plot_error;
  const std::filesystem::path staged = dir.StagedPath("gap.csv").parent_path();
  try {
    // gnuplot writes straight into the staging directory: Commit publishes it with the rest.
    RunGnuplot(staged, "plot", PlotScript(r));
  } catch (const std::exception& e) {
    plot_error = e.what();
  }
  for (const char* name : {"error_norm.png", "joint_speeds.png"}) {
    if (std::filesystem::exists(staged / name)) plots.push_back(name);
  }
  nlohmann::json j = GapJson(r);
  j["plots"] = plots;
  if (!plot_error.empty()) j["plot_error"] = plot_error;
  if (shards) j["shards"] = *shards;
  dir.Write("gap.json", j.dump(2) + "\n");
  std::string md = GapMarkdown(r);
  if (!plot_error.empty()) md += "\n**Plots missing: " + plot_error + "**\n";
  dir.Write("gap.md", md);
  dir.Commit();
  return plots;
}

std::string GapConsoleReport(const verify::GapResult& r, const std::string& out_dir,
                             const std::vector<std::string>& plots) {
  std::ostringstream out;
  out << "optimality gap, " << r.scenario_name << ", horizon " << r.horizon_s
      << " s (N = " << r.horizon_steps << ")\n  ground truth: " << r.optimum.BriefReport() << "\n";
  if (r.multi_start) {
    const verify::MultiStartResult& ms = *r.multi_start;
    out << "  best known optimum " << Fmt("%.10g", r.optimum.cost) << " from start "
        << r.initial_guess << " (multi-start: " << ms.starts.size() << " starts, " << ms.converged
        << " converged, " << ms.optima.size() << " distinct local optima, lowest "
        << Fmt("%.10g", ms.optima.empty() ? NAN : ms.optima.front().cost) << ", highest "
        << Fmt("%.10g", ms.optima.empty() ? NAN : ms.optima.back().cost) << "; seed "
        << ms.options.seed << ")\n";
  } else {
    out << "  one start (" << r.initial_guess << "): a local optimum from that start only\n";
  }
  if (r.ipopt_check) {
    out << "  ipopt check: " << r.ipopt_check->BriefReport() << " (relative difference "
        << (r.optimum.cost - r.ipopt_check->cost) / r.ipopt_check->cost << ")\n";
  }
  if (r.cross_check) {
    out << "  cross-check: " << r.cross_check->BriefReport() << " (relative difference "
        << (r.cross_check->cost - r.optimum.cost) / r.optimum.cost
        << (r.cross_check_applicable ? ")" : ", not applicable: position limit active)") << "\n";
  }
  for (const auto& g : r.controllers) {
    out << "  " << g.name << ": cost " << g.cost << ", gap " << g.absolute_gap << " ("
        << 100.0 * g.relative_gap << " %)"
        << (g.below_best_known ? " WARNING: below the best known optimum" : "") << "\n";
  }
  out << "  wrote " << out_dir << "/{gap.json,gap.csv,gap.md,joint_speeds.csv,scenario.yaml";
  for (const auto& p : plots) out << "," << p;
  // The SVG beside each PNG and the gnuplot script, when gnuplot wrote them.
  for (const auto& p : plots) {
    const std::string svg = std::filesystem::path(p).replace_extension(".svg").string();
    if (std::filesystem::exists(std::filesystem::path(out_dir) / svg)) out << "," << svg;
  }
  if (std::filesystem::exists(std::filesystem::path(out_dir) / "plot.gp")) out << ",plot.gp";
  out << "}\n";
  return out.str();
}

}  // namespace lyapac::reports
