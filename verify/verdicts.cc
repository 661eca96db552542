#include "verify/verdicts.h"

#include <stdexcept>

namespace lyapac::verify {

std::string_view ToString(VerdictStatus s) {
  switch (s) {
    case VerdictStatus::kHolds:
      return "holds";
    case VerdictStatus::kFails:
      return "fails";
    case VerdictStatus::kNotApplicable:
      return "not applicable";
  }
  return "unknown";
}

VerdictStatus VerdictStatusFromString(std::string_view n) {
  if (n == "holds") return VerdictStatus::kHolds;
  if (n == "fails") return VerdictStatus::kFails;
  if (n == "not applicable") return VerdictStatus::kNotApplicable;
  throw std::invalid_argument("verdict: expected 'holds', 'fails' or 'not applicable', got '" +
                              std::string(n) + "'");
}

nlohmann::json ToJson(const Verdict& v) {
  return {{"id", v.id},
          {"claim", v.claim},
          {"status", std::string(ToString(v.status))},
          {"evidence", v.evidence},
          {"counterexample_file", v.counterexample_file}};
}

}  // namespace lyapac::verify
