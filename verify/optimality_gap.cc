#include "verify/optimality_gap.h"

#include <algorithm>
#include <array>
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
#include "ur/ik.h"
#include "ur/kinematics.h"
#include "verify/train.h"

namespace lyapac::verify {

std::string_view ToString(GapInitialGuess v) {
  return common::NameOf<GapInitialGuess>(kGapInitialGuessNames, v);
}

GapInitialGuess GapInitialGuessFromString(std::string_view name) {
  return common::ValueOf<GapInitialGuess>(kGapInitialGuessNames, name, "initial_guess");
}

namespace {
// Why the options' deadline is invalid (empty: valid).
std::string DeadlineProblem(const GapOptions& o) {
  std::string w;
  if (!(*o.deadline_s > 0.0) || !std::isfinite(*o.deadline_s)) {
    w = "deadline_s: expected a finite time > 0, got " + std::to_string(*o.deadline_s);
  } else if (!(o.deadline_radius_m > 0.0) || !std::isfinite(o.deadline_radius_m)) {
    w = "deadline_radius_m: expected a finite radius > 0, got " +
        std::to_string(o.deadline_radius_m);
  } else if (o.backend != solvers::Backend::kIpopt) {
    w = "backend: expected ipopt with a deadline (the only backend that holds state "
        "constraints), got " +
        std::string(solvers::ToString(o.backend));
  } else if (o.cross_check_nlopt) {
    w = "cross_check_nlopt: expected off with a deadline (NLopt's L-BFGS holds bounds only), got "
        "on";
  }
  return w;
}
}  // namespace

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
  if (deadline_s) {
    const std::string w = DeadlineProblem(*this);
    if (!w.empty()) {
      if (why) *why = w;
      return false;
    }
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
  if (options.deadline_s) {
    // The first step at or after the deadline (1e-9: a deadline on a sample counts that sample).
    const double T = s.common.sample_time_s;
    setup.deadline_step = std::max(1, static_cast<int>(std::ceil(*options.deadline_s / T - 1e-9)));
    if (setup.deadline_step > N) {
      throw std::invalid_argument("deadline_s: expected a time within the horizon (" +
                                  std::to_string(N * T) + " s), got " +
                                  std::to_string(*options.deadline_s));
    }
    setup.deadline_radius_m = options.deadline_radius_m;
  }
  return setup;
}

// A controller's run over the horizon, costed by the problem.
ControllerGap RunController(const controller::RunSpec& s, const controller::Trajectory& reference,
                            const solvers::TrackingProblem& problem, const std::string& name,
                            controller::KinematicController* ctl, int N) {
  const double T = s.common.sample_time_s;
  const controller::SimulationResult run = controller::Simulate(reference, ctl, s.simulation());
  ControllerGap g;
  g.name = name;
  g.trajectory = solvers::TrajectoryFromRun(run.steps, N, T);
  g.cost = problem.Cost(g.trajectory);
  g.own_cost = run.summary.accumulated_cost;
  g.bound_violation = problem.BoundViolation(g.trajectory);
  g.simulation = run.summary;
  g.error_norm = ErrorNorms(problem, g.trajectory);
  return g;
}

// The multi-start's controller starts: every registered controller that is not an alias, in
// the registry's order (never the user's list), each run once without trained weights
// (verify/train.h), so that the ground truth depends neither on the list nor on the weights; a
// listed one reuses its run when the run has no weights.
std::vector<NamedStart> RegisteredRuns(const controller::RunSpec& given,
                                       const controller::Trajectory& reference,
                                       const solvers::TrackingProblem& problem,
                                       const std::vector<ControllerGap>& listed, int N) {
  const bool reuse = !HasTrainedWeights(given);
  const controller::RunSpec s = WithoutTrainedWeights(given);
  std::vector<NamedStart> runs;
  for (const controller::ControllerEntry& e : controller::Controllers()) {
    if (e.alias) continue;
    NamedStart start{e.name, {}, {}};
    const auto it = std::find_if(listed.begin(), listed.end(),
                                 [&](const ControllerGap& g) { return g.name == e.name; });
    if (reuse && it != listed.end()) {
      start.guess = it->trajectory;
    } else {
      try {
        const auto ctl = controller::MakeController(s, e.name);
        start.guess = RunController(s, reference, problem, e.name, ctl.get(), N).trajectory;
      } catch (const std::exception& ex) {
        start.failure = std::string("the controller's run failed: ") + ex.what();
      }
    }
    runs.push_back(std::move(start));
  }
  return runs;
}

// Initial guess: the cheapest controller run, its controls projected into the speed box so
// that the rollout is feasible for the speed limits (position limits: Ipopt's bound push).
solvers::Trajectory InitialGuess(const controller::RunSpec& s, const GapOptions& options,
                                 const solvers::TrackingProblem& problem, GapResult* r) {
  solvers::Trajectory guess = problem.ZeroControlGuess();
  r->initial_guess = "zero";
  if (options.initial_guess == GapInitialGuess::kBestController && !r->controllers.empty()) {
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

// One solve of a problem (the gap's or a cut of it) by the chosen backend.
StartSolver BackendSolver(const GapOptions& options, const solvers::GroundTruthSetup& setup) {
  switch (options.backend) {
    case solvers::Backend::kRiccati:
      return
          [o = options.riccati](const solvers::TrackingProblem& p, const solvers::Trajectory& g) {
            return solvers::RiccatiSolver(o).Solve(p, &g);
          };
    case solvers::Backend::kCeres:
      return [o = CeresOptionsFor(setup)](const solvers::TrackingProblem& p,
                                          const solvers::Trajectory& g) {
        return solvers::CeresSolver(o).Solve(p, &g);
      };
    default:
      return [o = options.ipopt](const solvers::TrackingProblem& p, const solvers::Trajectory& g) {
        return solvers::IpoptSolver(o).Solve(p, &g);
      };
  }
}

// The optimum from one start by the chosen backend.
void SolveSingleStart(const GapOptions& options, const solvers::GroundTruthSetup& setup,
                      const solvers::TrackingProblem& problem, const solvers::Trajectory& guess,
                      GapResult* r) {
  r->optimum = BackendSolver(options, setup)(problem, guess);
}

// The IK reference path continued along each other closed-form IK branch of its tool pose
// (ur/ik.h): q_b(k) solves the TCP pose at q_r(k) on branch b, the 2π-equivalent nearest
// q_b(k−1) (q_r(0) at k = 0); at a wrist singularity q6 is q_r(k)'s. A branch that is missing at
// some k, has no equivalent within the joint limits or jumps by more than 0.5 rad in one sample
// (it crossed a singularity) is left out; q_r's own branch is the ik-path start.
std::vector<std::pair<std::string, std::vector<Vector6d>>> BranchPaths(
    const ur::UrModel& model, const std::vector<Vector6d>& q_r) {
  std::vector<std::pair<std::string, std::vector<Vector6d>>> out;
  if (q_r.empty()) return out;
  ur::Ur10Data data(model);
  std::array<std::vector<Vector6d>, ur::kNumIkBranches> paths;
  std::array<bool, ur::kNumIkBranches> alive;
  alive.fill(true);
  alive[ur::BranchIndex(ur::BranchOf(model, q_r.front()))] = false;
  ur::IkOptions options;
  for (size_t k = 0; k < q_r.size(); ++k) {
    ur::ComputeForwardKinematics(model, q_r[k], &data);
    options.wrist_singular_q6_rad = q_r[k][5];
    const ur::IkSolutions sol = ur::SolveIk(model, ur::TcpTransform(data), options);
    for (int b = 0; b < ur::kNumIkBranches; ++b) {
      if (!alive[b]) continue;
      const Vector6d seed = k == 0 ? q_r[0] : paths[b].back();
      Vector6d q;
      alive[b] = sol.valid[b] && ur::NearestEquivalent(model, sol.q[b], seed, &q) &&
                 (k == 0 || (q - seed).cwiseAbs().maxCoeff() <= 0.5);
      if (alive[b]) paths[b].push_back(q);
    }
  }
  for (int b = 0; b < ur::kNumIkBranches; ++b) {
    if (alive[b]) {
      out.emplace_back(std::string(ur::ToString(ur::BranchFromIndex(b))), std::move(paths[b]));
    }
  }
  return out;
}

// What every path of the gap sets up before solving: the run cut to the horizon, its
// reference, the ground-truth problem and its IK reference path, the multi-start's options
// (seed resolved) and the result with the listed controllers' runs scored.
struct GapContext {
  controller::RunSpec s;
  std::unique_ptr<controller::Trajectory> reference;
  solvers::GroundTruthSetup setup;
  std::vector<Vector6d> reference_path;
  std::unique_ptr<solvers::TrackingProblem> problem;
  MultiStartOptions ms;
  GapResult r;
};

// Validates everything, then builds the context. Throws std::invalid_argument before any solve.
GapContext PrepareGap(const controller::RunSpec& scenario, const GapOptions& options) {
  const int N = HorizonSteps(scenario, options);
  const double T = scenario.common.sample_time_s;
  const std::vector<std::string>& names = options.controllers;
  if (names.empty()) throw std::invalid_argument("controllers: expected at least one, got none");
  if (options.initial_guess == GapInitialGuess::kBestController && HasTrainedWeights(scenario)) {
    // The cheapest listed run may be the trained controller's: the optimum would then depend on
    // the weights (verify/train.h).
    throw std::invalid_argument(
        "initial_guess: 'best' starts from the cheapest listed run, which with trained weights "
        "(ac_certified.weights) may be the trained controller's; use multi-start or zero");
  }
  GapContext c;
  c.ms = options.multi_start;
  c.ms.seed = options.seed.value_or(scenario.seed);
  std::string why;
  if (options.initial_guess == GapInitialGuess::kMultiStart && !c.ms.IsValid(&why)) {
    throw std::invalid_argument(why);
  }
  // The run for this horizon (controllers precompute their feed-forward for it).
  c.s = scenario;
  c.s.duration_s = N * T;
  c.reference = controller::MakeTrajectory(c.s.reference);
  c.setup = GapSetup(c.s, options, N);
  if (options.backend == solvers::Backend::kCeres) CeresOptionsFor(c.setup);  // fail early
  c.problem = std::make_unique<solvers::TrackingProblem>(
      std::make_shared<solvers::Ur10TaskMap>(c.s.model),
      solvers::MakeGroundTruthSpec(c.setup, *c.reference, &c.reference_path));
  // Build every listed controller before simulating any, so a bad name fails before work is
  // done.
  std::vector<std::unique_ptr<controller::KinematicController>> ctls;
  for (const std::string& n : names) ctls.push_back(controller::MakeController(c.s, n));
  GapResult& r = c.r;
  r.horizon_s = N * T;
  r.horizon_steps = N;
  r.sample_time_s = T;
  r.feedforward_rule = std::string(controller::ToString(c.s.feedforward));
  r.speed_limits = c.setup.enforce_speed_limits;
  r.position_limits = c.setup.enforce_position_limits;
  r.deadline_s = options.deadline_s;
  r.deadline_step = c.setup.deadline_step;
  r.deadline_radius_m = c.setup.deadline_radius_m;
  r.policy = std::string(ToString(options.initial_guess));
  r.seed = c.ms.seed;
  for (size_t i = 0; i < ctls.size(); ++i) {
    r.controllers.push_back(
        RunController(c.s, *c.reference, *c.problem, names[i], ctls[i].get(), N));
  }
  return c;
}

// The multi-start's start set (verify/multi_start.h) of the context.
std::vector<NamedStart> GapStarts(const GapContext& c) {
  const std::vector<NamedStart> runs =
      RegisteredRuns(c.s, *c.reference, *c.problem, c.r.controllers, c.r.horizon_steps);
  return BuildStarts(*c.problem, c.reference_path, BranchPaths(c.s.model, c.reference_path), runs,
                     c.ms);
}

// The shard's solves of the multi-start. Ipopt's MUMPS (the sequential libseq build) is not
// thread-safe, and Ceres is left alone: only the Riccati backend solves starts concurrently.
StartSolves SolveGapStarts(const GapContext& c, const GapOptions& options,
                           const std::vector<NamedStart>& starts, StartShard shard) {
  return SolveStarts(*c.problem, c.reference_path, starts, BackendSolver(options, c.setup),
                     options.backend == solvers::Backend::kRiccati, c.ms, shard);
}

// The best known optimum of the multi-start's solves (every start once) into c->r.
void ConcludeMultiStartGap(GapContext* c, std::vector<SolvedStart> solved, int threads) {
  const ur::UrModel& model = c->s.model;
  MultiStartResult m = ConcludeMultiStart(
      *c->problem, std::move(solved), threads, c->ms,
      [&model](const Vector6d& q) { return std::string(ur::ToString(ur::BranchOf(model, q))); });
  GapResult& r = c->r;
  r.optimum = std::move(m.best_summary);
  m.best_summary = solvers::Summary{};
  r.initial_guess = m.best >= 0 ? m.starts[m.best].name : "none";
  r.multi_start = std::move(m);
}

// After the optimum: the Ipopt and NLopt checks from `guess`, the optimum's error norms and
// every controller's gap.
GapResult FinishGap(GapContext c, const GapOptions& options, const solvers::Trajectory& guess) {
  GapResult& r = c.r;
  const solvers::TrackingProblem& problem = *c.problem;
  if (options.backend != solvers::Backend::kIpopt && options.cross_check_ipopt) {
    r.ipopt_check = solvers::IpoptSolver(options.ipopt).Solve(problem, &guess);
  }
  if (!r.optimum.solution.q.empty()) r.optimum_error_norm = ErrorNorms(problem, r.optimum.solution);
  if (options.cross_check_nlopt) CrossCheck(c.s, problem, guess, &r);
  for (ControllerGap& g : r.controllers) {
    g.absolute_gap = g.cost - r.optimum.cost;
    g.relative_gap = g.absolute_gap / r.optimum.cost;
    // Below the best known by more than the solvers' tolerances (tol 1e-9 on stationarity).
    g.below_best_known = r.optimum_converged() && g.cost < r.optimum.cost * (1.0 - 1e-8);
  }
  return std::move(c.r);
}

// The checks start from the best known optimum's solution (zero when there is none).
solvers::Trajectory MultiStartCheckGuess(const GapContext& c) {
  return c.r.optimum.solution.u.empty() ? c.problem->ZeroControlGuess() : c.r.optimum.solution;
}

void RequireMultiStart(const GapOptions& options, const char* what) {
  if (options.initial_guess != GapInitialGuess::kMultiStart) {
    throw std::invalid_argument(std::string(what) +
                                ": expected initial_guess multi-start (one start cannot be "
                                "sharded), got " +
                                std::string(ToString(options.initial_guess)));
  }
}
}  // namespace

GapResult ComputeOptimalityGap(const controller::RunSpec& scenario, const GapOptions& options) {
  GapContext c = PrepareGap(scenario, options);
  if (options.initial_guess != GapInitialGuess::kMultiStart) {
    const solvers::Trajectory guess = InitialGuess(c.s, options, *c.problem, &c.r);
    SolveSingleStart(options, c.setup, *c.problem, guess, &c.r);
    return FinishGap(std::move(c), options, guess);
  }
  StartSolves solves = SolveGapStarts(c, options, GapStarts(c), StartShard{});
  ConcludeMultiStartGap(&c, std::move(solves.solved), solves.threads);
  const solvers::Trajectory guess = MultiStartCheckGuess(c);
  return FinishGap(std::move(c), options, guess);
}

GapShard ComputeGapShard(const controller::RunSpec& scenario, const GapOptions& options,
                         StartShard shard) {
  RequireMultiStart(options, "shard");
  std::string why;
  if (!shard.IsValid(&why)) throw std::invalid_argument(why);
  const GapContext c = PrepareGap(scenario, options);
  const std::vector<NamedStart> starts = GapStarts(c);
  GapShard out;
  out.shard = shard;
  out.seed = c.ms.seed;
  out.start_names = MultiStartNames(starts, c.r.horizon_steps, c.ms);
  out.solves = SolveGapStarts(c, options, starts, shard);
  return out;
}

GapResult ConcludeOptimalityGap(const controller::RunSpec& scenario, const GapOptions& options,
                                std::vector<SolvedStart> solved, int threads) {
  RequireMultiStart(options, "merge");
  GapContext c = PrepareGap(scenario, options);
  const std::vector<std::string> names = MultiStartNames(GapStarts(c), c.r.horizon_steps, c.ms);
  if (solved.size() != names.size()) {
    throw std::invalid_argument("solved starts: expected " + std::to_string(names.size()) +
                                " (the start set), got " + std::to_string(solved.size()));
  }
  for (size_t i = 0; i < names.size(); ++i) {
    if (solved[i].index != static_cast<int>(i) || solved[i].outcome.name != names[i]) {
      throw std::invalid_argument("solved starts[" + std::to_string(i) + "]: expected start " +
                                  std::to_string(i) + " '" + names[i] + "', got start " +
                                  std::to_string(solved[i].index) + " '" + solved[i].outcome.name +
                                  "'");
    }
  }
  ConcludeMultiStartGap(&c, std::move(solved), threads);
  const solvers::Trajectory guess = MultiStartCheckGuess(c);
  return FinishGap(std::move(c), options, guess);
}

}  // namespace lyapac::verify
