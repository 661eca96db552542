#include "lyapunov/cost_to_go.h"

#include <stdexcept>
#include <string>

namespace lyapac::lyapunov {

std::string_view ToString(CostToGo c) {
  switch (c) {
    case CostToGo::kRollout:
      return "rollout";
    case CostToGo::kCritic:
      return "critic";
    case CostToGo::kBellman:
      return "bellman";
    case CostToGo::kGroundTruth:
      return "ground_truth";
  }
  return "unknown";
}

CostToGo CostToGoFromString(std::string_view name) {
  if (name == "rollout") return CostToGo::kRollout;
  if (name == "critic") return CostToGo::kCritic;
  if (name == "bellman") return CostToGo::kBellman;
  if (name == "ground_truth") return CostToGo::kGroundTruth;
  throw std::invalid_argument(
      "cost_to_go: expected 'rollout', 'critic', 'bellman' or 'ground_truth', got '" +
      std::string(name) + "'");
}

}  // namespace lyapac::lyapunov
