#pragma once
/// The main job's report: closed-loop runs of every controller a scenario names, the paper's
/// figure panels, summary tables, the paper's claims checked, and provenance, as report.md and
/// a self-contained index.html (images embedded), with PNG and SVG figures.

#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "controller/simulation.h"
#include "reports/progress.h"
#include "reports/run_directory.h"
#include "scenarios/scenario.h"

namespace lyapac::reports {

/// One controller's closed-loop run, with a decimated trace of its output-layer weights
/// (actor then critic; empty for the baselines).
struct ControllerRun {
  std::string name;
  controller::SimulationResult result;
  std::vector<double> trace_t;
  std::vector<std::vector<double>> trace_actor, trace_critic;
};

/// Runs every controller in scenario.controllers over the scenario's duration.
std::vector<ControllerRun> RunControllers(const scenarios::Scenario& scenario, Progress* progress);

/// A section contributed by another stage (gap study, verification): Markdown and HTML bodies,
/// the figure files (names relative to the run directory) it references, and its JSON.
struct ReportSection {
  std::string title;
  std::string markdown;
  std::string html;
  nlohmann::json json;
};

/// Writes data/, figures/ (PNG + SVG), report.md, index.html and report.json into dir.
void WriteReport(const scenarios::Scenario& scenario, const std::vector<ControllerRun>& runs,
                 const std::vector<ReportSection>& extra_sections, RunDirectory* dir,
                 Progress* progress);

/// The paper's Sec. IV claims evaluated on one run: error below 1 cm within 5 s and staying
/// there; joint speeds within the limits (as sent, and as the controller asked before limiting).
nlohmann::json CheckPaperClaims(const controller::SimulationSummary& summary);

/// Base64 of bytes (RFC 4648), for data: URIs.
std::string Base64(const std::string& bytes);
/// Minimal HTML escaping of text.
std::string HtmlEscape(const std::string& s);

}  // namespace lyapac::reports
