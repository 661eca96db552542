#include "solvers/summary.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <utility>

namespace lyapac::solvers {

std::string_view ToString(Backend v) { return common::NameOf<Backend>(kBackendNames, v); }
Backend BackendFromString(std::string_view name) {
  return common::ValueOf<Backend>(kBackendNames, name, "backend");
}

std::string_view ToString(SolverStatus v) {
  return common::NameOf<SolverStatus>(kSolverStatusNames, v);
}
SolverStatus SolverStatusFromString(std::string_view name) {
  return common::ValueOf<SolverStatus>(kSolverStatusNames, name, "status");
}

bool IsConverged(SolverStatus status) {
  return status == SolverStatus::kOptimal || status == SolverStatus::kAcceptable;
}

std::string Summary::BriefReport() const {
  char buf[512];
  // The projected reduced gradient is defined only without position limits (state constraints
  // need their multipliers; the KKT residual covers them): "n/a" rather than "nan".
  char rg[64];
  if (std::isnan(reduced_gradient)) {
    std::snprintf(rg, sizeof(rg), "n/a (position limits: see the kkt residual)");
  } else {
    std::snprintf(rg, sizeof(rg), "%.2e", reduced_gradient);
  }
  std::snprintf(buf, sizeof(buf),
                "%s: %s, cost %.12g, %d iterations, %.3f s, constraint violation %.2e, "
                "kkt residual %.2e, reduced gradient %s",
                std::string(ToString(backend)).c_str(), std::string(ToString(status)).c_str(), cost,
                iterations, solve_time_s, constraint_violation, kkt_residual, rg);
  return buf;
}

std::string Summary::FullReport() const {
  std::string s = BriefReport();
  s += "\n  horizon N = " + std::to_string(solution.horizon());
  s += "\n  backend message: " + message;
  s += "\n  multipliers: dynamics " + std::to_string(multipliers.dynamics.size()) +
       ", position bounds " + std::to_string(multipliers.position_lower.size()) +
       ", speed bounds " + std::to_string(multipliers.speed_lower.size());
  return s + "\n";
}

void FillCommonFields(const TrackingProblem& problem, Summary* summary) {
  const Trajectory& t = summary->solution;
  if (t.horizon() != problem.horizon() || static_cast<int>(t.q.size()) != problem.horizon() + 1) {
    return;  // no iterate (e.g. the backend failed before producing one)
  }
  summary->cost = problem.Cost(t);
  summary->constraint_violation = std::max(problem.DynamicsResidual(t), problem.BoundViolation(t));
  summary->reduced_gradient = problem.ProjectedReducedGradient(t.u);
  problem.ReducedCostAndGradient(t.u, nullptr, &summary->costate);
}

}  // namespace lyapac::solvers
