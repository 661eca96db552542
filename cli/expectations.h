#pragma once
// Verdict expectations of `lyapac verify`, `certify` and `gap` (issue 16): `--expect
// CLAIM=holds|fails`, `--junit FILE` and `gap --expect-gap-below X`. The claim ids come from
// the one registry, verify/claims.h; README "Bound-checking suites" lists them. Exit status: 0 when
// every expectation is met, 1 otherwise, 2 bad input.

#include <CLI/CLI.hpp>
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
  bool all_met() const { return unmet == 0; }
};

/// One case per verdict (registry order), then one per expected claim that has no verdict.
/// A counterexample file is given relative to `run_dir` (joined when both are set).
ExpectationReport JudgeExpectations(const std::string& suite, const std::string& source,
                                    const std::vector<verify::Verdict>& verdicts,
                                    const std::vector<Expectation>& expectations,
                                    const std::string& run_dir);

/// The report as JUnit XML: one <testcase> per case; a case with an unmet expectation has a
/// <failure> whose message is the evidence, a case without an expectation is <skipped> (its
/// verdict is in <system-out>). Text is XML-escaped; characters XML 1.0 forbids become U+FFFD.
std::string JunitXml(const ExpectationReport& report);

/// The expectation lines printed after a run ("expect bound_21=holds: FAILED (...)").
std::string ExpectationConsoleReport(const ExpectationReport& report);

/// Writes the JUnit file (when `junit` is set, atomically: a temporary file in the same
/// directory renamed into place), prints the expectation lines when there are expectations,
/// and throws ExitStatus{1} when one is not met.
void FinishExpectations(const ExpectationReport& report, const std::string& junit);

/// Escapes &, <, >, " and ' for XML text and attributes; control characters other than tab,
/// newline and carriage return become U+FFFD.
std::string XmlEscape(std::string_view text);

/// `gap --expect-gap-below X`: X finite and > 0, else UsageError naming the flag.
void CheckGapThreshold(double x);
/// Prints the gap expectations and throws ExitStatus{1} when a controller's gap is not below X.
void FinishGapExpectation(const verify::GapResult& result, double threshold);

}  // namespace lyapac::cli
