#pragma once
/// Verdicts: one per claim of the paper, each holds / fails / not applicable, with its evidence.
/// The claims and how each is judged are registered in verify/checks.h.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "common/enum_names.h"

namespace lyapac::verify {

enum class VerdictStatus { kHolds, kFails, kNotApplicable };
/// The names of VerdictStatus values (common/enum_names.h).
inline constexpr common::EnumName<VerdictStatus> kVerdictStatusNames[] = {
    {VerdictStatus::kHolds, "holds"},
    {VerdictStatus::kFails, "fails"},
    {VerdictStatus::kNotApplicable, "not applicable"},
};
std::string_view ToString(VerdictStatus s);
VerdictStatus VerdictStatusFromString(std::string_view name);

struct Verdict {
  std::string id;     ///< stable name, e.g. "bound_21"
  std::string claim;  ///< the paper's claim, with its equation
  VerdictStatus status = VerdictStatus::kNotApplicable;
  std::string evidence;             ///< counts, worst case
  std::string counterexample_file;  ///< relative to the run directory ("" if none)
};
nlohmann::json ToJson(const Verdict& v);

}  // namespace lyapac::verify
