#include "verify/optimality_gap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "controller/registry.h"
#include "controller/trajectory.h"
#include "solvers/ceres_solver.h"
#include "solvers/ground_truth.h"
#include "solvers/nlopt_solver.h"
#include "solvers/task_map.h"

namespace lyapac::verify {

std::string_view ToString(GapInitialGuess v) {
  return common::NameOf<GapInitialGuess>(kGapInitialGuessNames, v);
}

GapInitialGuess GapInitialGuessFromString(std::string_view name) {
  return common::ValueOf<GapInitialGuess>(kGapInitialGuessNames, name, "initial_guess");
}

bool GapOptions::IsValid(std::string* why) const {
  if (!(horizon_s > 0.0) || !std::isfinite(horizon_s)) {
    if (why) *why = "horizon_s: expected a finite value > 0, got " + std::to_string(horizon_s);
    return false;
  }
  if (backend != solvers::Backend::kIpopt && backend != solvers::Backend::kRiccati &&
      backend != solvers::Backend::kCeres) {
    if (why) {
      *why = "backend: expected ipopt, riccati or ceres, got " +
             std::string(solvers::ToString(backend));
    }
    return false;
  }
  return ipopt.IsValid(why) && riccati.IsValid(why);
}

namespace {
std::vector<double> ErrorNorms(const solvers::TrackingProblem& p, const solvers::Trajectory& t) {
  std::vector<double> e(t.q.size());
  for (size_t k = 0; k < t.q.size(); ++k) e[k] = p.Error(static_cast<int>(k), t.q[k]).norm();
  return e;
}

// The number of steps of the horizon; throws on a horizon shorter than one sample time.
int HorizonSteps(const controller::RunSpec& scenario, const GapOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw std::invalid_argument(why);
  const double T = scenario.common.sample_time_s;
  const int N = controller::NumSteps(options.horizon_s, T);
  if (N < 1) {
    throw std::invalid_argument("horizon_s: expected at least one sample time (" +
                                std::to_string(T) + " s), got " +
                                std::to_string(options.horizon_s));
  }
  return N;
}

// The ground-truth problem over N steps of the scenario s (already cut to the horizon).
solvers::GroundTruthSetup GapSetup(const controller::RunSpec& s, const GapOptions& options, int N) {
  solvers::GroundTruthSetup setup = solvers::MakeGroundTruthSetup(s, N);
  setup.enforce_speed_limits = options.enforce_speed_limits.value_or(setup.enforce_speed_limits);
  setup.enforce_position_limits = options.enforce_position_limits;
  return setup;
}

// Each controller's run over the horizon, costed by the problem.
void RunControllers(const controller::RunSpec& s, const controller::Trajectory& reference,
                    const solvers::TrackingProblem& problem, const std::vector<std::string>& names,
                    std::vector<std::unique_ptr<controller::KinematicController>>* ctls,
                    GapResult* r) {
  const int N = r->horizon_steps;
  const double T = r->sample_time_s;
  const controller::SimulationOptions sim = s.simulation();
  for (size_t i = 0; i < ctls->size(); ++i) {
    const controller::SimulationResult run = controller::Simulate(reference, (*ctls)[i].get(), sim);
    ControllerGap g;
    g.name = names[i];
    g.trajectory = solvers::TrajectoryFromRun(run.steps, N, T);
    g.cost = problem.Cost(g.trajectory);
    g.own_cost = run.summary.accumulated_cost;
    g.bound_violation = problem.BoundViolation(g.trajectory);
    g.simulation = run.summary;
    g.error_norm = ErrorNorms(problem, g.trajectory);
    r->controllers.push_back(std::move(g));
  }
}

// Initial guess: the cheapest controller run, its controls projected into the speed box so
// that the rollout is feasible for the speed limits (position limits: Ipopt's bound push).
solvers::Trajectory InitialGuess(const controller::RunSpec& s, const GapOptions& options,
                                 const solvers::TrackingProblem& problem, GapResult* r) {
  solvers::Trajectory guess = problem.ZeroControlGuess();
  r->initial_guess = "zero";
  if (options.initial_guess == GapInitialGuess::kBestController) {
    const auto best = std::min_element(
        r->controllers.begin(), r->controllers.end(),
        [](const ControllerGap& a, const ControllerGap& b) { return a.cost < b.cost; });
    std::vector<Vector6d> u = best->trajectory.u;
    if (r->speed_limits) {
      for (Vector6d& v : u) v = v.cwiseMax(-s.model.qd_max_rad_s).cwiseMin(s.model.qd_max_rad_s);
    }
    guess = problem.Rollout(u);
    r->initial_guess = best->name;
  }
  return guess;
}

// The NLopt solve of the problem without position limits; applicable when no position limit
// is active at the Ipopt optimum.
void CrossCheck(const controller::RunSpec& s, const solvers::TrackingProblem& problem,
                const solvers::Trajectory& guess, GapResult* r) {
  solvers::TrackingProblemSpec spec = problem.spec();
  spec.enforce_position_limits = false;
  const solvers::TrackingProblem relaxed(std::make_shared<solvers::Ur10TaskMap>(s.model), spec);
  r->cross_check = solvers::NloptSolver({}).Solve(relaxed, &guess);
  r->cross_check_applicable = true;
  if (r->position_limits && !r->optimum.solution.q.empty()) {
    for (const Vector6d& q : r->optimum.solution.q) {
      if (((q - s.model.q_min_rad).array() < 1e-6).any() ||
          ((s.model.q_max_rad - q).array() < 1e-6).any()) {
        r->cross_check_applicable = false;
      }
    }
  }
}
// Ceres holds speed limits only in its controls parameterisation and position limits only in
// its states one; throws std::invalid_argument (before any work) when the problem has both.
solvers::CeresSolver::Options CeresOptionsFor(const solvers::GroundTruthSetup& setup) {
  if (setup.enforce_speed_limits && setup.enforce_position_limits) {
    throw std::invalid_argument(
        "backend: ceres cannot hold joint speed and position limits together; expected "
        "--no-speed-limits or --no-position-limits, got both limits enforced");
  }
  solvers::CeresSolver::Options o;
  o.parameterization = setup.enforce_speed_limits
                           ? solvers::CeresSolver::Parameterization::kControls
                           : solvers::CeresSolver::Parameterization::kStates;
  return o;
}

// The optimum by the chosen backend and, for another backend than Ipopt, Ipopt's beside it.
void SolveGroundTruth(const GapOptions& options, const solvers::GroundTruthSetup& setup,
                      const solvers::TrackingProblem& problem, const solvers::Trajectory& guess,
                      GapResult* r) {
  switch (options.backend) {
    case solvers::Backend::kRiccati:
      r->optimum = solvers::RiccatiSolver(options.riccati).Solve(problem, &guess);
      break;
    case solvers::Backend::kCeres:
      r->optimum = solvers::CeresSolver(CeresOptionsFor(setup)).Solve(problem, &guess);
      break;
    default:
      r->optimum = solvers::IpoptSolver(options.ipopt).Solve(problem, &guess);
      break;
  }
  if (options.backend != solvers::Backend::kIpopt && options.cross_check_ipopt) {
    r->ipopt_check = solvers::IpoptSolver(options.ipopt).Solve(problem, &guess);
  }
}
}  // namespace

GapResult ComputeOptimalityGap(const controller::RunSpec& scenario, const GapOptions& options) {
  const int N = HorizonSteps(scenario, options);
  const double T = scenario.common.sample_time_s;
  const std::vector<std::string>& names = options.controllers;
  if (names.empty()) throw std::invalid_argument("controllers: expected at least one, got none");

  // The run for this horizon (controllers precompute their feed-forward for it).
  controller::RunSpec s = scenario;
  s.duration_s = N * T;
  const auto reference = controller::MakeTrajectory(s.reference);
  const solvers::GroundTruthSetup setup = GapSetup(s, options, N);
  if (options.backend == solvers::Backend::kCeres) CeresOptionsFor(setup);  // fail early
  const solvers::TrackingProblem problem(std::make_shared<solvers::Ur10TaskMap>(s.model),
                                         solvers::MakeGroundTruthSpec(setup, *reference));

  // Build every controller before simulating any, so a bad name fails before work is done.
  std::vector<std::unique_ptr<controller::KinematicController>> ctls;
  for (const std::string& n : names) ctls.push_back(controller::MakeController(s, n));

  GapResult r;
  r.horizon_s = N * T;
  r.horizon_steps = N;
  r.sample_time_s = T;
  r.feedforward_rule = std::string(controller::ToString(s.feedforward));
  r.speed_limits = setup.enforce_speed_limits;
  r.position_limits = setup.enforce_position_limits;
  RunControllers(s, *reference, problem, names, &ctls, &r);

  const solvers::Trajectory guess = InitialGuess(s, options, problem, &r);
  SolveGroundTruth(options, setup, problem, guess, &r);
  if (!r.optimum.solution.q.empty()) r.optimum_error_norm = ErrorNorms(problem, r.optimum.solution);
  if (options.cross_check_nlopt) CrossCheck(s, problem, guess, &r);

  for (ControllerGap& g : r.controllers) {
    g.absolute_gap = g.cost - r.optimum.cost;
    g.relative_gap = g.absolute_gap / r.optimum.cost;
  }
  return r;
}

}  // namespace lyapac::verify
