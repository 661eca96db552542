#include "verify/verdicts.h"

#include <stdexcept>

namespace lyapac::verify {

std::string_view ToString(VerdictStatus v) {
  return common::NameOf<VerdictStatus>(kVerdictStatusNames, v);
}

VerdictStatus VerdictStatusFromString(std::string_view name) {
  return common::ValueOf<VerdictStatus>(kVerdictStatusNames, name, "verdict");
}

nlohmann::json ToJson(const Verdict& v) {
  return {{"id", v.id},
          {"claim", v.claim},
          {"status", std::string(ToString(v.status))},
          {"evidence", v.evidence},
          {"counterexample_file", v.counterexample_file}};
}

}  // namespace lyapac::verify
