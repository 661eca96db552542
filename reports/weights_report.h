#pragma once
/// weights.json of `lyapac train` (and the Python module's train()): the trained correction with
/// its provenance (scenario name and hash, seed, ground-truth settings, git revision) and the
/// training's statistics (scenarios/weights_file.h's format).

#include <string>

#include "scenarios/scenario.h"
#include "verify/train.h"

namespace lyapac::reports {

/// Fills r's provenance (the scenario's name and the FNV-1a hash of its resolved YAML, the git
/// revision, the options as JSON) and returns weights.json's text.
std::string TrainedWeightsText(const scenarios::Scenario& scenario,
                               const verify::TrainOptions& options, verify::TrainResult* r);

/// One line: labels, re-solves, RMS target and residual, times, seed.
std::string TrainSummaryLine(const std::string& scenario_name, const verify::TrainResult& r);

}  // namespace lyapac::reports
