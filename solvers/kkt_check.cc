#include "solvers/kkt_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

namespace lyapac::solvers {

namespace {

void CheckSize(const std::vector<Vector6d>& v, int n, const char* field) {
  if (static_cast<int>(v.size()) != n) {
    throw std::invalid_argument(std::string("CheckKkt: multipliers.") + field + ": expected " +
                                std::to_string(n) + " entries, got " + std::to_string(v.size()));
  }
}

double MaxAbs(const Vector6d& v) { return v.cwiseAbs().maxCoeff(); }

}  // namespace

double KktResiduals::max() const {
  return std::max({stationarity_u, stationarity_q, complementarity, dual_sign, primal});
}

std::string KktResiduals::ToString() const {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "stationarity u %.3e, q %.3e, complementarity %.3e, dual sign %.3e, primal %.3e",
                stationarity_u, stationarity_q, complementarity, dual_sign, primal);
  return buf;
}

KktResiduals CheckKkt(const TrackingProblem& problem, const Trajectory& t, const Multipliers& m) {
  const int N = problem.horizon();
  if (t.horizon() != N || static_cast<int>(t.q.size()) != N + 1) {
    throw std::invalid_argument("CheckKkt: trajectory: expected N = " + std::to_string(N) +
                                " controls and N + 1 states, got " + std::to_string(t.u.size()) +
                                " and " + std::to_string(t.q.size()));
  }
  CheckSize(m.dynamics, N, "dynamics");
  CheckSize(m.speed_lower, N, "speed_lower");
  CheckSize(m.speed_upper, N, "speed_upper");
  CheckSize(m.position_lower, N, "position_lower");
  CheckSize(m.position_upper, N, "position_upper");
  const bool deadline = problem.has_deadline();
  if (deadline && static_cast<int>(m.deadline.size()) != N) {
    throw std::invalid_argument("CheckKkt: multipliers.deadline: expected " + std::to_string(N) +
                                " entries (the problem has an error deadline), got " +
                                std::to_string(m.deadline.size()));
  }
  const TrackingProblemSpec& s = problem.spec();
  const double T = problem.sample_time_s();
  KktResiduals r;
  Vector6d g, g_c;
  for (int k = 0; k < N; ++k) {
    problem.ControlCost(k, t.u[k], &g);
    r.stationarity_u = std::max(
        r.stationarity_u, MaxAbs(g - T * m.dynamics[k] - m.speed_lower[k] + m.speed_upper[k]));
    problem.StateCost(k + 1, t.q[k + 1], &g, nullptr);  // q(k+1): index k in the bound vectors
    if (deadline && k + 1 >= s.deadline_step) {  // + ν(k+1) ∇c(k+1), ν ≥ 0, ν (c − c_max) = 0
      const double nu = m.deadline[k];
      const double c = problem.DeadlineConstraint(k + 1, t.q[k + 1], &g_c, nullptr);
      g += nu * g_c;
      r.dual_sign = std::max(r.dual_sign, -nu);
      r.complementarity = std::max(r.complementarity, std::abs(nu * (problem.DeadlineBound() - c)));
    }
    const Vector6d mu_next = (k + 1 < N) ? m.dynamics[k + 1] : Vector6d::Zero();
    r.stationarity_q =
        std::max(r.stationarity_q,
                 MaxAbs(g + m.dynamics[k] - mu_next - m.position_lower[k] + m.position_upper[k]));
    for (const Vector6d* z :
         {&m.speed_lower[k], &m.speed_upper[k], &m.position_lower[k], &m.position_upper[k]}) {
      r.dual_sign = std::max(r.dual_sign, -z->minCoeff());
    }
    if (s.enforce_speed_limits) {
      r.complementarity = std::max(
          {r.complementarity, MaxAbs((t.u[k] + s.qd_max_rad_s).cwiseProduct(m.speed_lower[k])),
           MaxAbs((s.qd_max_rad_s - t.u[k]).cwiseProduct(m.speed_upper[k]))});
    }
    if (s.enforce_position_limits) {
      r.complementarity = std::max(
          {r.complementarity, MaxAbs((t.q[k + 1] - s.q_min_rad).cwiseProduct(m.position_lower[k])),
           MaxAbs((s.q_max_rad - t.q[k + 1]).cwiseProduct(m.position_upper[k]))});
    }
  }
  r.primal = std::max(problem.DynamicsResidual(t), problem.BoundViolation(t));
  return r;
}

}  // namespace lyapac::solvers
