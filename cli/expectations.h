#pragma once
// Verdict expectations of `lyapac verify`, `certify` and `gap` (issue 16): `--expect
// CLAIM=holds|fails`, `--junit FILE` and `gap --expect-gap-below X`. The claim ids come from
// the one registry, verify/claims.h; README "Bound-checking suites" lists them. Exit status: 0 when
// every expectation is met, 1 otherwise, 2 bad input.

#include <CLI/CLI.hpp>
#include <chrono>
#include <string>
#include <string_view>
#include <vector>

#include "lyapunov/certificate.h"
#include "verify/claims.h"
#include "verify/optimality_gap.h"
#include "verify/verdicts.h"

namespace lyapac::cli {

/// One `--expect CLAIM=holds|fails`.
struct Expectation {
  std::string claim;
  verify::VerdictStatus status = verify::VerdictStatus::kHolds;  ///< kHolds or kFails
};

/// The expectation flags of one command, as parsed by CLI11.
struct ExpectationArgs {
  std::vector<std::string> expect;  ///< raw `CLAIM=holds|fails` values
  std::string junit;                ///< JUnit XML file ("" none)
  bool any() const { return !expect.empty() || !junit.empty(); }
};

/// Adds `--expect` (repeatable) and `--junit FILE` to a subcommand.
void AddExpectationOptions(CLI::App* command, ExpectationArgs* args);

/// Parses the `--expect` values against the claim ids of the command's source
/// (verify/claims.h). Throws UsageError (exit 2) naming the value when it is not
/// CLAIM=holds|fails, the claim id is unknown (the message suggests the nearest id and lists the
/// known ones) or a claim is given twice.
std::vector<Expectation> ParseExpectations(const std::vector<std::string>& values,
                                           verify::ClaimSource source);

/// Checks `--junit FILE` before any work is done: the file's directory exists and the name is
/// not a directory. Throws UsageError naming --junit otherwise. "" is accepted (no file).
void CheckJunitPath(const std::string& path);

/// One JUnit test case: a verdict (or an expected claim without one) and its expectation.
struct ExpectationCase {
  std::string id, claim;
  bool has_verdict = false;  ///< false: the claim's evidence was not produced (stage skipped)
  verify::Verdict verdict;
  bool expected = false;  ///< an --expect names this claim
  verify::VerdictStatus expected_status = verify::VerdictStatus::kHolds;
  bool met = true;             ///< the expectation holds (true when there is none)
  std::string message;         ///< one line: "expected holds, got fails: <evidence>"
  std::string counterexample;  ///< path of the verdict's counterexample file ("" none)
};

/// Every verdict and every expectation, judged.
struct ExpectationReport {
  std::string suite;   ///< "lyapac verify", "lyapac certify", "lyapac gap"
  std::string source;  ///< the scenario file or run directory
  std::vector<ExpectationCase> cases;
  int expectations = 0, unmet = 0;
  /// The measured wall time of the stage that produced the verdicts [s] (StageTimer): every
  /// case is judged on that one computation, so each case and the suite carry it.
  double wall_time_s = 0.0;
  bool all_met() const { return unmet == 0; }
};

/// Measures a stage's wall time (steady clock) from construction, for ExpectationReport.
class StageTimer {
 public:
  StageTimer() : start_(std::chrono::steady_clock::now()) {}
  /// Seconds since construction.
  double seconds() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }

 private:
  std::chrono::steady_clock::time_point start_;
};

/// One case per verdict (registry order), then one per expected claim that has no verdict.
/// A counterexample file is given relative to `run_dir` (joined when both are set).
/// `wall_time_s` [s] is the measured wall time of the stage that produced the verdicts (the
/// JUnit `time` of the suite and of each case).
ExpectationReport JudgeExpectations(const std::string& suite, const std::string& source,
                                    const std::vector<verify::Verdict>& verdicts,
                                    const std::vector<Expectation>& expectations,
                                    const std::string& run_dir, double wall_time_s);

/// The report as JUnit XML: one <testcase> per case, with `time` the stage's wall time [s]; a
/// case with an unmet expectation has a <failure> whose message is the evidence; a case without
/// an expectation passes (no <failure>, no <skipped>) and, like every case, has its verdict in
/// <system-out>. Text is XML-escaped; characters XML 1.0 forbids become U+FFFD.
std::string JunitXml(const ExpectationReport& report);

/// Writes JunitXml(report) to `path` atomically (a temporary file in the same directory renamed
/// into place); the one JUnit writer of verify, verify-merge, certify, certify-merge and gap.
/// Check the path first with CheckJunitPath. Throws std::runtime_error on I/O errors.
void WriteJunitFile(const std::string& path, const ExpectationReport& report);

/// The expectation lines printed after a run ("expect bound_21=holds: FAILED (...)").
std::string ExpectationConsoleReport(const ExpectationReport& report);

/// Writes the JUnit file (when `junit` is set: WriteJunitFile), prints the expectation lines when
/// there are expectations, and throws ExitStatus{1} when one is not met.
void FinishExpectations(const ExpectationReport& report, const std::string& junit);

/// Escapes &, <, >, " and ' for XML text and attributes; control characters other than tab,
/// newline and carriage return become U+FFFD.
std::string XmlEscape(std::string_view text);

/// `gap --expect-gap-below X`: X finite and > 0, else UsageError naming the flag.
void CheckGapThreshold(double x);
/// The gap's report: one case per controller, `gap_below:<controller>` (verify::GapVerdicts at
/// `threshold`), each expected to hold; `wall_time_s` [s] the gap stage's measured wall time.
/// For `gap --junit FILE`: FinishExpectations(GapExpectationReport(...), file).
ExpectationReport GapExpectationReport(const verify::GapResult& result, double threshold,
                                       double wall_time_s);

}  // namespace lyapac::cli
