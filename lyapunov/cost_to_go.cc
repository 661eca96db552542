#include "lyapunov/cost_to_go.h"

#include <stdexcept>
#include <string>

namespace lyapac::lyapunov {

std::string_view ToString(CostToGo v) { return common::NameOf<CostToGo>(kCostToGoNames, v); }

CostToGo CostToGoFromString(std::string_view name) {
  return common::ValueOf<CostToGo>(kCostToGoNames, name, "cost_to_go");
}

}  // namespace lyapac::lyapunov
