#pragma once
// Shared by the verify tests: the paper scenarios and design constants computed with small
// budgets (λ_J from 500 draws and 2 refinements, φ_cM/ε_cM from a 1 s run), enough for tests
// that check identities at given constants rather than the constants' values.
#include <string>

#include "scenarios/scenario.h"
#include "verify/constants.h"

namespace lyapac::verify::testing {

inline scenarios::Scenario Paper(const std::string& name) {
  return scenarios::LoadScenario(std::string(LYAPAC_SOURCE_DIR) + "/scenarios/" + name + ".yaml");
}

inline lyapunov::DesignConstants QuickConstants(const scenarios::Scenario& s) {
  ConstantsOptions o;
  o.jacobian_samples = 500;
  o.refine_starts = 2;
  o.fit_duration_s = 1.0;
  return ComputeDesignConstants(s, o);
}

}  // namespace lyapac::verify::testing
