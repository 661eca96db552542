#pragma once
/// The optimality-gap run directory: gap.json, gap.csv, joint_speeds.csv, gap.md, scenario.yaml
/// and two PNG plots drawn by gnuplot (error norm vs time for every controller and the optimum;
/// joint speeds of the optimum vs the AC controller).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "scenarios/scenario.h"
#include "verify/optimality_gap.h"

namespace lyapac::reports {

/// The gap of a scenario's run: its controllers when options.controllers is empty, the result
/// named after the scenario. Throws what verify::ComputeOptimalityGap throws.
verify::GapResult ComputeScenarioGap(const scenarios::Scenario& scenario,
                                     verify::GapOptions options);
/// The options ComputeScenarioGap runs with: the scenario's controllers when none are listed.
verify::GapOptions ScenarioGapOptions(const scenarios::Scenario& scenario,
                                      verify::GapOptions options);

/// gap.json content: optimal_cost, optimal (converged), status and residuals of the solver,
/// controllers.<name>.{cost, absolute_gap, relative_gap, gap_valid, …}, the feed-forward
/// decision, bounds, plots and provenance.
nlohmann::json GapJson(const verify::GapResult& r);
/// gap.csv: k, t_s, optimum_e_norm_m, <controller>_e_norm_m … for k = 0..N.
std::string GapCsv(const verify::GapResult& r);
/// joint_speeds.csv: k, t_s, optimum_u1..6, <ac>_u1..6 for k = 0..N−1 (ac: the first controller
/// that learns, controller::ControllerLearns, else the first controller).
std::string JointSpeedsCsv(const verify::GapResult& r);
/// gap.md: the table, the solver status (with a warning when it did not converge) and the
/// decisions the numbers depend on.
std::string GapMarkdown(const verify::GapResult& r);
/// The multi-start's local optima (index, cost, count, first start, ‖e(N)‖, branch of q(N)) as a
/// Markdown or HTML table; "" for a single-start result. gap.md and the report show it.
std::string LocalOptimaTable(const verify::GapResult& r, bool html);

/// Writes the whole directory atomically (RunDirectory). Plots are rendered by the gnuplot
/// found at configure time; a failed plot is recorded in gap.json ("plots") and gap.md, not
/// thrown. Returns the names of the plots written.
/// scenario.yaml is the scenario the gap was computed for, cut to the horizon. `shards` (a
/// merge's bookkeeping, reports/gap_merge.h) is written as gap.json "shards" when given.
std::vector<std::string> WriteGapReport(const verify::GapResult& r,
                                        const scenarios::Scenario& scenario,
                                        const std::filesystem::path& out_dir,
                                        const nlohmann::json* shards = nullptr);

/// The console report of `lyapac gap`: the ground truth, the cross-check, one line per
/// controller, and the files written to out_dir (plots as WriteGapReport returned them).
std::string GapConsoleReport(const verify::GapResult& r, const std::string& out_dir,
                             const std::vector<std::string>& plots);

}  // namespace lyapac::reports
