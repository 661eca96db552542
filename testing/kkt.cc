// CheckKkt: first-order optimality of a trajectory for a tracking problem.
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "testing/checks.h"
#include "testing/detail/json_util.h"
#include "verify/claims.h"

namespace lyapac::bounds {

using detail_json::ToJson;

namespace {

// The worst entry of the projected reduced gradient u − Π(u − ∇V(u)) (the measure of
// TrackingProblem::ProjectedReducedGradient, located).
void LocateStationarity(const solvers::TrackingProblem& p, const solvers::Trajectory& t,
                        KktResult* r) {
  std::vector<Vector6d> grad;
  p.ReducedCostAndGradient(t.u, &grad, nullptr);
  const solvers::TrackingProblemSpec& spec = p.spec();
  double worst = -1.0;
  for (std::size_t k = 0; k < t.u.size(); ++k) {
    Vector6d step = grad[k];
    if (spec.enforce_speed_limits) {
      const Vector6d moved =
          (t.u[k] - grad[k]).cwiseMax(-spec.qd_max_rad_s).cwiseMin(spec.qd_max_rad_s);
      step = t.u[k] - moved;
    }
    Eigen::Index j = 0;
    const double m = step.cwiseAbs().maxCoeff(&j);
    if (m > worst) {
      worst = m;
      r->worst_step = static_cast<int>(k);
      r->worst_joint = static_cast<int>(j);
      r->worst_u = t.u[k];
      r->worst_gradient = grad[k];
    }
  }
}

nlohmann::json TrajectoryJson(const solvers::Trajectory& t, const KktResult& r) {
  nlohmann::json q = nlohmann::json::array(), u = nlohmann::json::array();
  for (const Vector6d& v : t.q) q.push_back(ToJson(v));
  for (const Vector6d& v : t.u) u.push_back(ToJson(v));
  return {{"kind", std::string(verify::kKktClaim)},
          {"what",
           "the trajectory that is not a first-order point; read it back with "
           "lyapac::testing::ReadTrajectoryFile(file)"},
          {"q", q},
          {"u", u},
          {"tol", r.tol},
          {"found",
           {{"dynamics_residual", r.dynamics_residual},
            {"bound_violation", r.bound_violation},
            {"stationarity", r.stationarity},
            {"stationarity_source", r.stationarity_source},
            {"worst_step", r.worst_step},
            {"worst_joint", r.worst_joint}}}};
}

}  // namespace

KktResult CheckKkt(const solvers::TrackingProblem& problem, const solvers::Trajectory& trajectory,
                   double tol, double backend_kkt_residual, const std::string& counterexample_dir) {
  if (!(tol > 0.0) || !std::isfinite(tol)) {
    throw std::invalid_argument("tol: expected a finite tolerance > 0, got " + std::to_string(tol));
  }
  KktResult r;
  r.tol = tol;
  if (trajectory.horizon() != problem.horizon() || trajectory.q.size() != trajectory.u.size() + 1) {
    r.why_not = "the trajectory has " + std::to_string(trajectory.u.size()) + " controls and " +
                std::to_string(trajectory.q.size()) +
                " states, the problem N = " + std::to_string(problem.horizon());
    return r;
  }
  r.dynamics_residual = problem.DynamicsResidual(trajectory);
  r.bound_violation = problem.BoundViolation(trajectory);
  r.stationarity = problem.ProjectedReducedGradient(trajectory.u);
  r.stationarity_source = "projected reduced gradient ‖u − Π(u − ∇V(u))‖_∞";
  if (std::isnan(r.stationarity)) {
    // Position limits: stationarity needs their multipliers, which only the backend has.
    if (std::isnan(backend_kkt_residual)) {
      r.why_not =
          "position limits are enforced: first-order optimality needs their multipliers; match "
          "the solver's solvers::Summary (its kkt_residual) instead of a bare trajectory";
    } else {
      r.stationarity = backend_kkt_residual;
      r.stationarity_source = "backend KKT residual (position limits enforced)";
    }
  } else {
    LocateStationarity(problem, trajectory, &r);
  }
  if (!r.holds()) {
    r.counterexample_file = WriteCounterexampleFile(
        counterexample_dir, std::string(verify::kKktClaim), TrajectoryJson(trajectory, r));
  }
  return r;
}

std::string KktResult::Describe() const {
  char b[640];
  if (!why_not.empty()) {
    return "cannot be judged: " + why_not + "\n";
  }
  std::snprintf(b, sizeof b,
                "dynamics residual %.3e rad, bound violation %.3e, stationarity %.3e (%s), "
                "against tol %.3e\n",
                dynamics_residual, bound_violation, stationarity, stationarity_source.c_str(), tol);
  std::string s = b;
  if (worst_step >= 0) {
    std::snprintf(b, sizeof b,
                  "  worst at step k = %d, joint %d: u(k) = [%.6g, %.6g, %.6g, %.6g, %.6g, %.6g] "
                  "rad/s, ∂V/∂u(k) = [%.6g, %.6g, %.6g, %.6g, %.6g, %.6g]\n",
                  worst_step, worst_joint + 1, worst_u(0), worst_u(1), worst_u(2), worst_u(3),
                  worst_u(4), worst_u(5), worst_gradient(0), worst_gradient(1), worst_gradient(2),
                  worst_gradient(3), worst_gradient(4), worst_gradient(5));
    s += b;
  }
  if (!counterexample_file.empty()) {
    s += "counterexample: " + counterexample_file +
         " (lyapac::testing::ReadTrajectoryFile(file) reads it back)\n";
  }
  return s;
}

solvers::Trajectory ReadTrajectoryFile(const std::string& file) {
  using detail_json::Field;
  const nlohmann::json j = detail_json::ReadJsonFile(file);
  solvers::Trajectory t;
  for (const nlohmann::json& v : Field(j, "q", file)) {
    t.q.push_back(detail_json::VectorFromJson<Vector6d>(v, file + ": q"));
  }
  for (const nlohmann::json& v : Field(j, "u", file)) {
    t.u.push_back(detail_json::VectorFromJson<Vector6d>(v, file + ": u"));
  }
  return t;
}

}  // namespace lyapac::bounds
