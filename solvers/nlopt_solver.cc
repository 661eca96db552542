#include "solvers/nlopt_solver.h"

#include <algorithm>
#include <chrono>
#include <nlopt.hpp>
#include <stdexcept>

namespace lyapac::solvers {

namespace {

struct ObjectiveData {
  const TrackingProblem* problem;
  std::vector<Vector6d> u;
  std::vector<Vector6d> grad;
};

double Objective(unsigned n, const double* x, double* grad, void* data) {
  auto* d = static_cast<ObjectiveData*>(data);
  const int N = static_cast<int>(n) / kNumJoints;
  for (int k = 0; k < N; ++k) d->u[k] = Eigen::Map<const Vector6d>(x + kNumJoints * k);
  const double f = d->problem->ReducedCostAndGradient(d->u, grad ? &d->grad : nullptr, nullptr);
  if (grad) {
    for (int k = 0; k < N; ++k) Eigen::Map<Vector6d>(grad + kNumJoints * k) = d->grad[k];
  }
  return f;
}

// Position limits, c(u) ≤ 0: rows [q(k) − q_max; q_min − q(k)] for k = 1..N, 12 N in all,
// with q(k) = q0 + T Σ_{j<k} u(j). grad is m × n row-major.
void PositionConstraints(unsigned m, double* result, unsigned n, const double* x, double* grad,
                         void* data) {
  const auto* p = static_cast<const TrackingProblem*>(data);
  const TrackingProblemSpec& s = p->spec();
  const int N = static_cast<int>(n) / kNumJoints;
  const double T = s.sample_time_s;
  Vector6d q = s.q0;
  if (grad) std::fill(grad, grad + static_cast<size_t>(m) * n, 0.0);
  for (int k = 1; k <= N; ++k) {
    q += T * Eigen::Map<const Vector6d>(x + kNumJoints * (k - 1));
    for (int i = 0; i < kNumJoints; ++i) {
      const size_t row_hi = 2 * kNumJoints * (k - 1) + i;
      const size_t row_lo = row_hi + kNumJoints;
      result[row_hi] = q[i] - s.q_max_rad[i];
      result[row_lo] = s.q_min_rad[i] - q[i];
      if (grad) {
        for (int j = 0; j < k; ++j) {
          grad[row_hi * n + kNumJoints * j + i] = T;
          grad[row_lo * n + kNumJoints * j + i] = -T;
        }
      }
    }
  }
}

SolverStatus MapResult(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
    case nlopt::STOPVAL_REACHED:
    case nlopt::FTOL_REACHED:
    case nlopt::XTOL_REACHED:
      return SolverStatus::kOptimal;
    case nlopt::ROUNDOFF_LIMITED:
      return SolverStatus::kAcceptable;
    case nlopt::MAXEVAL_REACHED:
      return SolverStatus::kMaxIterations;
    case nlopt::MAXTIME_REACHED:
      return SolverStatus::kMaxTime;
    case nlopt::FAILURE:
      return SolverStatus::kNumericalFailure;
    default:
      return SolverStatus::kFailed;
  }
}

const char* ResultName(nlopt::result r) {
  switch (r) {
    case nlopt::SUCCESS:
      return "NLOPT_SUCCESS";
    case nlopt::STOPVAL_REACHED:
      return "NLOPT_STOPVAL_REACHED";
    case nlopt::FTOL_REACHED:
      return "NLOPT_FTOL_REACHED";
    case nlopt::XTOL_REACHED:
      return "NLOPT_XTOL_REACHED";
    case nlopt::MAXEVAL_REACHED:
      return "NLOPT_MAXEVAL_REACHED";
    case nlopt::MAXTIME_REACHED:
      return "NLOPT_MAXTIME_REACHED";
    case nlopt::FAILURE:
      return "NLOPT_FAILURE";
    case nlopt::INVALID_ARGS:
      return "NLOPT_INVALID_ARGS";
    case nlopt::OUT_OF_MEMORY:
      return "NLOPT_OUT_OF_MEMORY";
    case nlopt::ROUNDOFF_LIMITED:
      return "NLOPT_ROUNDOFF_LIMITED (halted by round-off)";
    case nlopt::FORCED_STOP:
      return "NLOPT_FORCED_STOP";
    default:
      return "NLOPT unknown result";
  }
}

}  // namespace

std::string_view ToString(NloptSolver::Algorithm v) {
  return common::NameOf<NloptSolver::Algorithm>(kNloptAlgorithmNames, v);
}

NloptSolver::Algorithm NloptAlgorithmFromString(std::string_view name) {
  return common::ValueOf<NloptSolver::Algorithm>(kNloptAlgorithmNames, name, "nlopt.algorithm");
}

bool NloptSolver::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = "NloptSolver::Options." + m;
    return false;
  };
  if (!(ftol_rel >= 0.0)) return fail("ftol_rel: expected >= 0, got " + std::to_string(ftol_rel));
  if (!(xtol_rel >= 0.0)) return fail("xtol_rel: expected >= 0, got " + std::to_string(xtol_rel));
  if (max_evaluations < 1) {
    return fail("max_evaluations: expected >= 1, got " + std::to_string(max_evaluations));
  }
  if (!(max_time_s > 0.0))
    return fail("max_time_s: expected > 0, got " + std::to_string(max_time_s));
  if (vector_storage < 0) {
    return fail("vector_storage: expected >= 0, got " + std::to_string(vector_storage));
  }
  return true;
}

NloptSolver::NloptSolver(Options options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

namespace {

// Speed limits as bounds on u, the start clamped into them.
void SetSpeedBounds(const TrackingProblemSpec& s, int N, std::vector<double>* x, nlopt::opt* opt) {
  const std::size_t n = x->size();
  std::vector<double> lo(n), hi(n);
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < kNumJoints; ++i) {
      lo[kNumJoints * k + i] = -s.qd_max_rad_s[i];
      hi[kNumJoints * k + i] = s.qd_max_rad_s[i];
      (*x)[kNumJoints * k + i] =
          std::clamp((*x)[kNumJoints * k + i], -s.qd_max_rad_s[i], s.qd_max_rad_s[i]);
    }
  }
  opt->set_lower_bounds(lo);
  opt->set_upper_bounds(hi);
}

// opt.optimize with NLopt's exceptions turned back into its result codes; *message gets the
// exception text where there is one.
nlopt::result Optimize(nlopt::opt* opt, std::vector<double>* x, std::string* message) {
  double f = 0.0;
  try {
    return opt->optimize(*x, f);
  } catch (const nlopt::roundoff_limited&) {
    return nlopt::ROUNDOFF_LIMITED;
  } catch (const nlopt::forced_stop&) {
    return nlopt::FORCED_STOP;
  } catch (const std::invalid_argument& e) {
    *message = e.what();
    return nlopt::INVALID_ARGS;
  } catch (const std::bad_alloc&) {
    return nlopt::OUT_OF_MEMORY;
  } catch (const std::runtime_error& e) {
    *message = e.what();
    return nlopt::FAILURE;
  }
}

}  // namespace

Summary NloptSolver::Solve(const TrackingProblem& problem, const Trajectory* initial_guess) const {
  problem.RequireNoDeadline("NloptSolver");
  const TrackingProblemSpec& s = problem.spec();
  if (s.enforce_position_limits && options_.algorithm != Algorithm::kSlsqp) {
    throw std::invalid_argument(
        "NloptSolver::Options.algorithm: expected 'slsqp' for a problem with position limits "
        "(L-BFGS handles bounds only), got 'lbfgs'");
  }
  const auto t0 = std::chrono::steady_clock::now();
  const int N = problem.horizon();
  const unsigned n = static_cast<unsigned>(kNumJoints * N);
  nlopt::opt opt(options_.algorithm == Algorithm::kLbfgs ? nlopt::LD_LBFGS : nlopt::LD_SLSQP, n);
  ObjectiveData data{&problem, std::vector<Vector6d>(N), std::vector<Vector6d>(N)};
  opt.set_min_objective(&Objective, &data);
  std::vector<double> x(n, 0.0);
  if (initial_guess != nullptr) {
    problem.Rollout(initial_guess->u);  // size check
    for (int k = 0; k < N; ++k) Eigen::Map<Vector6d>{&x[kNumJoints * k]} = initial_guess->u[k];
  }
  if (s.enforce_speed_limits) SetSpeedBounds(s, N, &x, &opt);
  if (s.enforce_position_limits) {
    // Linear constraints: 1e-12 rad slack is round-off of q at |q| ≲ 2π.
    opt.add_inequality_mconstraint(&PositionConstraints, const_cast<TrackingProblem*>(&problem),
                                   std::vector<double>(2 * n, 1e-12));
  }
  opt.set_ftol_rel(options_.ftol_rel);
  opt.set_xtol_rel(options_.xtol_rel);
  opt.set_maxeval(options_.max_evaluations);
  opt.set_maxtime(options_.max_time_s);
  if (options_.vector_storage > 0) opt.set_vector_storage(options_.vector_storage);

  Summary summary;
  summary.backend = Backend::kNlopt;
  const nlopt::result r = Optimize(&opt, &x, &summary.message);
  summary.status = MapResult(r);
  summary.message =
      std::string(ResultName(r)) + (summary.message.empty() ? "" : ": ") + summary.message;
  summary.iterations = opt.get_numevals();
  std::vector<Vector6d> u(N);
  for (int k = 0; k < N; ++k) u[k] = Eigen::Map<const Vector6d>(&x[kNumJoints * k]);
  summary.solution = problem.Rollout(u);
  summary.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  FillCommonFields(problem, &summary);
  summary.kkt_residual = summary.reduced_gradient;
  return summary;
}

}  // namespace lyapac::solvers
