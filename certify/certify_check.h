#pragma once
/// The independent re-check of a certificate (`lyapac certify --check FILE`), with MPFI (interval
/// arithmetic over MPFR, 128-bit by default, its own sin/cos enclosures) instead of lyapac's
/// double intervals: from the JSON alone it re-verifies every recorded constant as a valid bound,
/// re-evaluates every proved leaf of (P1) (the region; excluded and undecided leaves are not
/// part of it) and every leaf of (P2), (P3) (boxes recomputed from the bisection paths), and
/// checks the coverage of all leaves structurally (prefix-free paths, Kraft sum 1). Not in the
/// paper.
///
/// A constant is verified, not trusted: e.g. λ_min(L Lᵀ) ≥ the recorded value because the MPFI
/// Cholesky of L Lᵀ − t I succeeds at that t; H_rig ≥ the MPFI bound; G_max ≥ the MPFI bound for
/// the ellipse (a sampled G_max of another reference type is accepted as recorded, and said so).
/// The leaves are then evaluated with the verified constants.

#include <string>
#include <vector>

#include "lyapunov/certificate.h"

namespace lyapac::certify {

struct CheckOptions {
  int precision_bits = 128;      ///< MPFR precision of every MPFI number
  int max_failures_listed = 50;  ///< failures kept in the summary (all are counted)
};

/// One failed item of the re-check.
struct CheckFailure {
  std::string obligation;  ///< "P0" … "P3", "coverage", "claim"
  std::string path;        ///< leaf path, or the constant's name
  std::string message;
};

struct CheckSummary {
  bool passed = false;
  long long joint_leaves_checked = 0;  ///< proved (P1) leaves re-evaluated
  long long error_leaves_checked = 0;
  long long failures_total = 0;
  std::vector<CheckFailure> failures;  ///< the first max_failures_listed
  std::vector<std::string> notes;      ///< what was accepted without re-proof, and why
  double wall_time_s = 0.0;
  /// Several lines: verdict, counts, failures, notes.
  std::string FullReport() const;
};

/// Re-checks c. Never throws for an outcome; throws std::invalid_argument on malformed data.
CheckSummary CheckCertificate(const lyapunov::Certificate& c, const CheckOptions& options = {});

}  // namespace lyapac::certify
