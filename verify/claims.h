#pragma once
/// The one registry of the claims lyapac judges: the paper's claims that `lyapac verify` checks,
/// the certificate's (`lyapac certify`), the optimality gap's (`lyapac gap --expect-gap-below`)
/// and the checks behind the lyapac::testing matchers. Everything that names a claim comes from
/// it: verify.json's and the certificate's verdicts, `--expect CLAIM=holds|fails` and its
/// errors, JUnit test cases, the verdict tables and README's claim table (`lyapac claims
/// --markdown`, checked by ctest against README.md).
///
/// Adding a claim judged on existing evidence: one judge function and one Claims() row in
/// verify/claims.cc, plus its expected verdict in tests/verify/verdicts_test.cc (verify) or
/// tests/cli/expectations_test.cc (certify). Claim ids are stable: users' --expect depends on
/// them, so renaming or removing one is a breaking change, named in CHANGELOG.md.

#include <string>
#include <string_view>
#include <vector>

#include "lyapunov/certificate.h"
#include "verify/optimality_gap.h"
#include "verify/run.h"
#include "verify/verdicts.h"

namespace lyapac::verify {

/// What a claim is judged on.
enum class ClaimSource {
  kVerify,   ///< a verify run (VerifyOutcome): verify.json's verdicts
  kCertify,  ///< a certificate (lyapunov::Certificate)
  kGap,      ///< an optimality gap (GapResult) with its threshold; one claim per controller
  kTesting,  ///< a lyapac::testing check (its matcher and the kind of its counterexample file)
};
/// The names of ClaimSource values (common/enum_names.h): the command or library that judges.
inline constexpr common::EnumName<ClaimSource> kClaimSourceNames[] = {
    {ClaimSource::kVerify, "verify"},
    {ClaimSource::kCertify, "certify"},
    {ClaimSource::kGap, "gap"},
    {ClaimSource::kTesting, "lyapac::testing"},
};
std::string_view ToString(ClaimSource s);

/// The ids of the lyapac::testing checks (testing/checks.h): each counterexample file's kind.
inline constexpr std::string_view kLyapunovDecreaseClaim = "lyapunov_decrease";
inline constexpr std::string_view kUubBallClaim = "uub_ball";
inline constexpr std::string_view kKktClaim = "kkt";
inline constexpr std::string_view kOptimalityGapClaim = "optimality_gap";
/// The gap's claims are "gap_below:<controller>".
inline constexpr std::string_view kGapBelowPrefix = "gap_below:";

/// One registered claim.
struct ClaimEntry {
  std::string_view id;  ///< stable; "gap_below:<controller>" for the gap's
  ClaimSource source;
  /// The claim as a verdict states it (verify.json `verdicts[].claim`, the certificate's).
  std::string_view claim;
  std::string_view
      equation;            ///< where it comes from: "(eq. 21)", "Assumption 1", "not in the paper"
  std::string_view holds;  ///< what "holds" means, in numbers
  std::string_view estimator;  ///< how the evidence is computed
  /// kVerify: fills status, evidence and counterexample file (id and claim preset); false when
  /// the evidence was not produced (its stage did not run): then there is no verdict.
  bool (*judge_verify)(const VerifyOutcome& outcome, Verdict* verdict) = nullptr;
  /// kCertify: fills status and evidence.
  void (*judge_certificate)(const lyapunov::Certificate& c, Verdict* verdict) = nullptr;
};

/// Every registered claim: verify's in verdict order, then certify's, the gap's, the testing
/// checks'.
const std::vector<ClaimEntry>& Claims();
/// The entry of `id` ("gap_below:clik" finds the gap_below entry), or nullptr.
const ClaimEntry* FindClaim(std::string_view id);
/// The ids `--expect` takes for a source ("gap_below:<controller>" for the gap).
std::vector<std::string> ClaimIds(ClaimSource source);
/// The registered id nearest to `id` by edit distance, case-insensitive (for "did you mean …?":
/// "bound21" and "BOUND_21" give bound_21); "" when none is within a third of its length.
std::string NearestClaimId(std::string_view id, ClaimSource source);

/// The verdicts of a complete verify outcome: one per verify claim whose evidence exists.
std::vector<Verdict> ComputeVerdicts(const VerifyOutcome& outcome);
/// One verdict per certify claim.
std::vector<Verdict> CertificateVerdicts(const lyapunov::Certificate& c);
/// One verdict per controller, id "gap_below:<controller>": holds when the ground truth
/// converged and the controller's relative gap (cost − optimum)/optimum is below `threshold`.
std::vector<Verdict> GapVerdicts(const GapResult& result, double threshold);

/// README's claim table (Markdown): id, source, equation, what "holds" means, estimator.
std::string ClaimTableMarkdown();

}  // namespace lyapac::verify
