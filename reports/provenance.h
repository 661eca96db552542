#pragma once
/// Provenance of a run: git revision, compiler, library versions, machine.

#include <nlohmann/json.hpp>
#include <string>

namespace lyapac::reports {

/// The git revision that built this binary ("<sha>[-dirty]" or "unknown").
std::string GitRevision();
/// {"git_revision", "lyapac_version", "compiler", "build_type", "libraries": {...}, "machine":
/// {...}} for reports.
nlohmann::json Provenance();

}  // namespace lyapac::reports
