#pragma once
/// The report's section on the verified controller `ac-certified` (controller/certified.h):
/// whether learning helps (the controller against its two ablations, the filter alone on u_d
/// and the prior alone, on 60 s runs, Σψ over [30 s, 60 s] after the transient), and the
/// certificate the report was given (`lyapac report --certificate FILE`, a `lyapac certify`
/// result) or a note that none was.

#include <string>

#include "reports/progress.h"
#include "reports/report.h"
#include "scenarios/scenario.h"

namespace lyapac::reports {

/// Runs ac-certified (trained and untrained when the scenario loads weights, ac_certified.weights),
/// ac-certified-filter and ac-certified-prior for max(60 s, duration), scores each against the
/// best-known optimum over gap_horizon_s (0: no gap) and summarises them; reads certificate_path
/// (may be empty) for the certificate's statistics. Throws std::invalid_argument naming the file
/// when it cannot be read or parsed.
ReportSection CertifiedSection(const scenarios::Scenario& scenario,
                               const std::string& certificate_path, double gap_horizon_s,
                               Progress* progress);

}  // namespace lyapac::reports
