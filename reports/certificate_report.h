#pragma once
/// Files of a `lyapac certify` run directory: certificate.json (lyapunov/certificate.h) and
/// certificate.md (what is proved, the region, the constants with how they were bounded, the
/// searches, the first failure). Not in the paper.

#include <filesystem>
#include <string>
#include <vector>

#include "certify/certify.h"
#include "lyapunov/certificate.h"

namespace lyapac::reports {

/// Why a recorded run of c is not covered, in one paragraph (issue 31): its first uncovered step
/// after the entry (the first uncovered step when it never enters), with its time, and what
/// fails there: a joint outside the joint box (qN (name) = value rad, the bound it passes, and
/// the furthest it goes before the run is covered again), q in a (P1) leaf that is not proved
/// (its path and status), or ‖e‖ > E. Ends with the exit-status hint: the certificate can hold
/// while its run is not covered; `--expect runs_covered=holds` fails on it. "" when the run is
/// covered. `states`: the run's states (certify::CertifyProblem::run), aligned with
/// r.step_status; empty (certify-merge has none), the step and its time only.
std::string UncoveredRunReason(const lyapunov::Certificate& c, const lyapunov::RunCoverage& r,
                               const std::vector<certify::RunState>& states);

/// One UncoveredRunReason per run of c ("" for a covered one); `first_run_states`: the states
/// of the first run (certify's only run, certify::CertifyProblem::run; none in a merge).
std::vector<std::string> UncoveredRunReasons(
    const lyapunov::Certificate& c, const std::vector<certify::RunState>& first_run_states);

/// certificate.md content; `run_reasons`: one UncoveredRunReason per run of c.runs (or none).
std::string CertificateMarkdown(const lyapunov::Certificate& c,
                                const std::vector<std::string>& run_reasons = {});

/// Writes certificate.json and certificate.md (with `run_reasons`, as CertificateMarkdown) into
/// dir atomically (a staging directory renamed into place: a failure leaves no half-written
/// output). Throws std::runtime_error on I/O errors.
void WriteCertificateDirectory(const std::filesystem::path& dir, const lyapunov::Certificate& c,
                               const std::vector<std::string>& run_reasons = {});

/// Reads DIR/certificate.json (or the file itself when path is a file). Throws
/// std::invalid_argument naming the path or the malformed field.
lyapunov::Certificate ReadCertificate(const std::filesystem::path& path);

}  // namespace lyapac::reports
