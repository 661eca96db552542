// CheckOptimalityGap: a user's controller against the Ipopt optimum of the ground-truth problem
// (the problem of verify/optimality_gap.h, for a controller the registry does not know).
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "solvers/ground_truth.h"
#include "solvers/task_map.h"
#include "testing/checks.h"
#include "testing/detail/json_util.h"
#include "verify/claims.h"

namespace lyapac::bounds {

using detail_json::ToJson;

namespace {

nlohmann::json TrajectoryJson(const solvers::Trajectory& t) {
  nlohmann::json q = nlohmann::json::array(), u = nlohmann::json::array();
  for (const Vector6d& v : t.q) q.push_back(ToJson(v));
  for (const Vector6d& v : t.u) u.push_back(ToJson(v));
  return {{"q", q}, {"u", u}};
}

// The step whose stage cost exceeds the optimum's the most.
void LocateExcess(const solvers::TrackingProblem& p, const solvers::Trajectory& mine,
                  const solvers::Trajectory& opt, GapCheckResult* r) {
  const std::vector<double> a = p.StageCosts(mine), b = p.StageCosts(opt);
  for (std::size_t k = 0; k < a.size() && k < b.size(); ++k) {
    if (r->worst_step < 0 || a[k] - b[k] > r->worst_excess) {
      r->worst_step = static_cast<int>(k);
      r->worst_excess = a[k] - b[k];
    }
  }
  if (r->worst_step >= 0) {
    const std::size_t k = static_cast<std::size_t>(r->worst_step);
    r->worst_q = mine.q[k];
    r->worst_e = p.Error(r->worst_step, mine.q[k]);
  }
}

// The ground-truth problem of verify/optimality_gap.h over N steps of the scenario s.
solvers::TrackingProblem GroundTruthProblem(const scenarios::Scenario& s,
                                            const controller::Trajectory& reference, int N,
                                            const GapCheckOptions& options) {
  solvers::GroundTruthSetup setup = solvers::MakeGroundTruthSetup(s, N);
  setup.enforce_position_limits = options.enforce_position_limits;
  return solvers::TrackingProblem(std::make_shared<solvers::Ur10TaskMap>(s.model),
                                  solvers::MakeGroundTruthSpec(setup, reference));
}

nlohmann::json GapJson(const GapCheckResult& r, const std::string& scenario,
                       const solvers::Trajectory& mine, const solvers::Trajectory& optimum) {
  nlohmann::json j = {
      {"kind", std::string(verify::kOptimalityGapClaim)},
      {"what",
       "the controller's trajectory and the optimum over the horizon; read either back "
       "with lyapac::testing::ReadTrajectoryFile (the top level is the controller's)"},
      {"controller", r.controller},
      {"scenario", scenario},
      {"horizon_steps", r.horizon_steps},
      {"sample_time_s", r.sample_time_s},
      {"found",
       {{"cost", r.cost},
        {"optimum_cost", r.optimum_cost},
        {"relative_gap", r.relative_gap},
        {"optimum_status", std::string(solvers::ToString(r.optimum_status))},
        {"worst_step", r.worst_step}}},
      {"optimum", TrajectoryJson(optimum)}};
  j.update(TrajectoryJson(mine));
  return j;
}

}  // namespace

GapCheckResult CheckOptimalityGap(const ControllerFactory& make, double threshold,
                                  const GapHorizon& horizon, const GapCheckOptions& options) {
  if (!(threshold > 0.0) || !std::isfinite(threshold)) {
    throw std::invalid_argument("threshold: expected a finite relative gap > 0, got " +
                                std::to_string(threshold));
  }
  scenarios::Scenario s = horizon.scenario;
  const double T = s.common.sample_time_s;
  const int N = controller::NumSteps(horizon.horizon_s, T);
  if (!(horizon.horizon_s > 0.0) || N < 1) {
    throw std::invalid_argument("horizon.horizon_s: expected at least one sample time (" +
                                std::to_string(T) + " s), got " +
                                std::to_string(horizon.horizon_s));
  }
  std::unique_ptr<controller::KinematicController> c = make ? make() : nullptr;
  if (!c) throw std::invalid_argument("controller factory: expected a controller, got null");
  s.duration_s = N * T;
  const auto reference = controller::MakeTrajectory(s.reference);
  const solvers::TrackingProblem problem = GroundTruthProblem(s, *reference, N, options);
  const bool speed_limits = problem.spec().enforce_speed_limits;
  GapCheckResult r;
  r.controller = std::string(c->name());
  r.horizon_steps = N;
  r.sample_time_s = T;
  r.threshold = threshold;
  c->Reset();
  controller::SimulationOptions sim = s.simulation();
  sim.duration_s = N * T;
  const controller::SimulationResult run = controller::Simulate(*reference, c.get(), sim);
  const solvers::Trajectory mine = solvers::TrajectoryFromRun(run.steps, N, T);
  r.cost = problem.Cost(mine);
  // Warm start: the controller's commands, projected into the speed box when it is enforced.
  std::vector<Vector6d> u = mine.u;
  if (speed_limits) {
    for (Vector6d& v : u) v = v.cwiseMax(-s.model.qd_max_rad_s).cwiseMin(s.model.qd_max_rad_s);
  }
  const solvers::Trajectory guess = problem.Rollout(u);
  const solvers::Summary opt = solvers::IpoptSolver(options.ipopt).Solve(problem, &guess);
  r.optimum_cost = opt.cost;
  r.optimum_status = opt.status;
  r.optimum_iterations = opt.iterations;
  r.relative_gap = (r.cost - r.optimum_cost) / r.optimum_cost;
  if (!opt.solution.q.empty()) LocateExcess(problem, mine, opt.solution, &r);
  if (!r.holds()) {
    r.counterexample_file = WriteCounterexampleFile(options.counterexample_dir,
                                                    std::string(verify::kOptimalityGapClaim),
                                                    GapJson(r, s.name, mine, opt.solution));
  }
  return r;
}

std::string GapCheckResult::Describe() const {
  char b[640];
  std::snprintf(b, sizeof b,
                "%s: relative gap %.9g (threshold %.6g): cost %.10g against the optimum %.10g "
                "(Ipopt %s, %d iterations) over N = %d steps of T = %.6g s\n",
                controller.c_str(), relative_gap, threshold, cost, optimum_cost,
                std::string(solvers::ToString(optimum_status)).c_str(), optimum_iterations,
                horizon_steps, sample_time_s);
  std::string s = b;
  if (worst_step >= 0) {
    std::snprintf(b, sizeof b,
                  "  largest stage-cost excess %.6g at step k = %d: q = [%.6g, %.6g, %.6g, %.6g, "
                  "%.6g, %.6g] rad, e = [%.6g, %.6g, %.6g] m\n",
                  worst_excess, worst_step, worst_q(0), worst_q(1), worst_q(2), worst_q(3),
                  worst_q(4), worst_q(5), worst_e(0), worst_e(1), worst_e(2));
    s += b;
  }
  if (!counterexample_file.empty()) s += "counterexample: " + counterexample_file + "\n";
  return s;
}

}  // namespace lyapac::bounds
