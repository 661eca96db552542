#pragma once
/// The main job's other stages as report sections: the optimality-gap study (multi-start ground
/// truth, issue 3) and the verification sweep (issue 4). Each writes its own sub-directory (`gap/`,
/// `verify/`) inside the report's staging directory and returns Markdown/HTML/JSON for the page.

#include "reports/progress.h"
#include "reports/report.h"
#include "reports/run_directory.h"
#include "scenarios/scenario.h"

namespace lyapac::reports {

/// Gap study over horizon_s for the scenario's controllers, written to `gap/`.
ReportSection GapSection(const scenarios::Scenario& scenario, const std::string& scenario_path,
                         const std::vector<std::string>& overrides, double horizon_s,
                         RunDirectory* dir, Progress* progress);

/// Verification sweep of `samples` states (uniform + Halton), trajectory check, falsification and
/// the CVODE discretisation check, written to `verify/`. threads only changes the speed.
ReportSection VerifySection(const scenarios::Scenario& scenario, const std::string& scenario_path,
                            const std::vector<std::string>& overrides, std::int64_t samples,
                            int discretization_states, int threads, RunDirectory* dir,
                            Progress* progress);

}  // namespace lyapac::reports
