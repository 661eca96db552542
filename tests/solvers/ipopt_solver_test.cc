#include "solvers/ipopt_solver.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "solvers/ceres_solver.h"
#include "solvers/kkt_check.h"
#include "solvers/nlopt_solver.h"
#include "solvers/riccati_solver.h"
#include "tests/solvers/test_problems.h"

namespace lyapac::solvers {
namespace {

using testing::MakeUr10Map;
using testing::MakeUr10Spec;

// Ipopt's checker compares first and second derivatives (gradient, constraint Jacobian,
// Hessian of the Lagrangian) with forward differences at a randomly perturbed start;
// derivative_test_tol is Ipopt's default relative threshold (forward differences with
// Ipopt's 1e-8 relative perturbation carry a relative error ~1e-8·|f''|/|f'|, far below it).
void ExpectDerivativeCheckerPasses(const TrackingProblem& p) {
  IpoptSolver::Options o;
  o.derivative_test = "second-order";
  o.max_iter = 0;
  const Summary summary = IpoptSolver(o).Solve(p);
  EXPECT_NE(summary.log.find("Starting derivative checker"), std::string::npos) << summary.log;
  EXPECT_NE(summary.log.find("No errors detected by derivative checker"), std::string::npos)
      << summary.log;
}

TEST(IpoptSolver, DerivativeCheckerFindsNoErrors) {
  auto map = MakeUr10Map();
  TrackingProblemSpec s = MakeUr10Spec(*map, 8);
  s.enforce_speed_limits = true;
  s.qd_max_rad_s = Vector6d::Constant(3.0);
  ExpectDerivativeCheckerPasses(TrackingProblem(map, s));
}

TEST(IpoptSolver, NonConvergenceIsReportedAsSuchNeverAsOptimal) {
  auto map = MakeUr10Map();
  const TrackingProblem p(map, MakeUr10Spec(*map, 50));
  IpoptSolver::Options o;
  o.max_iter = 1;
  const Summary summary = IpoptSolver(o).Solve(p);
  EXPECT_EQ(summary.status, SolverStatus::kMaxIterations) << summary.FullReport();
  EXPECT_FALSE(summary.converged());
  EXPECT_EQ(summary.message, "Maximum_Iterations_Exceeded");
}

TEST(IpoptSolver, InvalidOptionsAreRejected) {
  IpoptSolver::Options o;
  o.tol = 0.0;
  EXPECT_THROW(IpoptSolver{o}, std::invalid_argument);
  o = {};
  o.hessian_approximation = "bfgs";
  EXPECT_THROW(IpoptSolver{o}, std::invalid_argument);
  // An option Ipopt itself does not know is an outcome, not a crash.
  o = {};
  o.string_options["no_such_option"] = "yes";
  auto map = MakeUr10Map();
  const Summary s = IpoptSolver(o).Solve(TrackingProblem(map, MakeUr10Spec(*map, 5)));
  EXPECT_FALSE(s.converged());
}

// At a KKT point the dynamics multipliers are the negated co-states of (eq. 7):
// ∇_u L = −R u_e(k) − T μ(k) and ∂V/∂u(k) = −R u_e(k) + T λ(k+1), so
// T |μ(k) + λ(k+1)| ≤ |∇_u L| + |∂V/∂u|, and λ, recomputed by the adjoint recursion from Ipopt's
// q, inherits the q-stationarity residual summed over at most N steps.
TEST(IpoptSolver, DynamicsMultipliersAreNegatedCostates) {
  auto map = MakeUr10Map();
  const int N = 100;
  const TrackingProblem p(map, MakeUr10Spec(*map, N));
  const Summary s = IpoptSolver({}).Solve(p);
  ASSERT_EQ(s.status, SolverStatus::kOptimal) << s.FullReport();
  ASSERT_EQ(static_cast<int>(s.multipliers.dynamics.size()), N);
  const double bound = 2.0 * (s.reduced_gradient + N * s.kkt_residual) / p.sample_time_s();
  double worst = 0.0;
  for (int k = 0; k < N; ++k) {
    worst = std::max(worst, (s.multipliers.dynamics[k] + s.costate[k]).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, bound) << s.FullReport();
  EXPECT_LE(s.constraint_violation, 1e-10);
}

TEST(IpoptSolver, BindingBoundsHoldAndCostIsAtLeastTheUnconstrainedOptimum) {
  auto map = MakeUr10Map();
  const int N = 100;
  TrackingProblemSpec s = MakeUr10Spec(*map, N);
  const IpoptSolver solver({});
  const Summary free = solver.Solve(TrackingProblem(map, s));
  ASSERT_EQ(free.status, SolverStatus::kOptimal) << free.FullReport();

  // Limits at half of what the unconstrained optimum uses, so that both kinds bind.
  Vector6d u_max = Vector6d::Zero(), dq_max = Vector6d::Zero();
  for (int k = 0; k < N; ++k) {
    u_max = u_max.cwiseMax(free.solution.u[k].cwiseAbs());
    dq_max = dq_max.cwiseMax((free.solution.q[k + 1] - s.q0).cwiseAbs());
  }
  s.enforce_speed_limits = true;
  s.qd_max_rad_s = 0.5 * u_max;
  s.enforce_position_limits = true;
  s.q_min_rad = s.q0 - 0.5 * dq_max - Vector6d::Constant(1e-3);
  s.q_max_rad = s.q0 + 0.5 * dq_max + Vector6d::Constant(1e-3);
  const TrackingProblem bounded(map, s);
  const Summary b = solver.Solve(bounded);
  ASSERT_TRUE(b.converged()) << b.FullReport();
  EXPECT_LE(bounded.BoundViolation(b.solution), 1e-8);
  EXPECT_LE(b.constraint_violation, 1e-8);
  // Both solved to Ipopt tol 1e-10 (scaled NLP error): the bounded cost may not undercut the
  // free optimum by more than that relative slack.
  EXPECT_GE(b.cost, free.cost * (1.0 - 1e-9));
  EXPECT_GT(b.cost, free.cost * (1.0 + 1e-6)) << "bounds were meant to bind";
  int active = 0;
  for (int k = 0; k < N; ++k) {
    active += ((b.solution.u[k].cwiseAbs() - s.qd_max_rad_s).array() > -1e-6).count();
    active += ((b.solution.q[k + 1] - s.q_max_rad).array() > -1e-6).count();
    active += ((s.q_min_rad - b.solution.q[k + 1]).array() > -1e-6).count();
  }
  EXPECT_GT(active, 0);

  // Warm start from the bounded solution: converges to the same cost.
  IpoptSolver::Options warm_options;
  warm_options.warm_start = true;
  warm_options.numeric_options["warm_start_bound_push"] = 1e-9;
  warm_options.numeric_options["warm_start_mult_bound_push"] = 1e-9;
  warm_options.numeric_options["mu_init"] = 1e-9;
  const Summary w = IpoptSolver(warm_options).Solve(bounded, nullptr, &b);
  ASSERT_TRUE(w.converged()) << w.FullReport();
  EXPECT_NEAR(w.cost, b.cost, 1e-8 * b.cost);
  EXPECT_LE(w.iterations, b.iterations);
}

TEST(IpoptSolver, LimitedMemoryHessianReachesTheSameOptimum) {
  auto map = MakeUr10Map();
  const TrackingProblem p(map, MakeUr10Spec(*map, 50));
  const Summary exact = IpoptSolver({}).Solve(p);
  IpoptSolver::Options o;
  o.hessian_approximation = "limited-memory";
  o.tol = 1e-9;
  const Summary lbfgs = IpoptSolver(o).Solve(p);
  ASSERT_EQ(exact.status, SolverStatus::kOptimal);
  ASSERT_TRUE(lbfgs.converged()) << lbfgs.FullReport();
  EXPECT_NEAR(lbfgs.cost, exact.cost, 1e-6 * exact.cost);
}

// The error deadline ½‖e(k)‖² ≤ ½r² for k ≥ k_dl: the derivative checker sees its Jacobian rows
// and its multiplier-weighted Hessian (a start where every row is violated, so that the
// Lagrangian's Hessian carries it).
TEST(IpoptSolver, DeadlineDerivativesPassTheDerivativeChecker) {
  auto map = MakeUr10Map();
  TrackingProblemSpec s = MakeUr10Spec(*map, 8);
  s.deadline_step = 3;
  s.deadline_radius_m = 1e-3;
  ExpectDerivativeCheckerPasses(TrackingProblem(map, s));
}

// With the deadline at a fifth of what the unconstrained optimum leaves, the optimum meets it
// (to Ipopt's constr_viol_tol, 1e-10 in ½‖e‖²), its multipliers bind it, the KKT conditions
// with them hold, and the cost rises above the unconstrained one.
TEST(IpoptSolver, ADeadlineBindsHoldsAndRaisesTheCost) {
  auto map = MakeUr10Map();
  const int N = 100;
  TrackingProblemSpec s = MakeUr10Spec(*map, N);
  const IpoptSolver solver({});
  const TrackingProblem free_problem(map, s);
  const Summary free = solver.Solve(free_problem);
  ASSERT_EQ(free.status, SolverStatus::kOptimal) << free.FullReport();
  s.deadline_step = 40;
  double worst = 0.0;
  for (int k = s.deadline_step; k <= N; ++k) {
    worst = std::max(worst, free_problem.Error(k, free.solution.q[k]).norm());
  }
  ASSERT_GT(worst, 1e-4) << "the free optimum already tracks too well for the test";
  s.deadline_radius_m = 0.2 * worst;
  const TrackingProblem p(map, s);
  const Summary d = solver.Solve(p);
  ASSERT_TRUE(d.converged()) << d.FullReport();
  for (int k = s.deadline_step; k <= N; ++k) {
    // ½‖e‖² ≤ ½r² + 1e-10, i.e. ‖e‖ ≤ r + 1e-10 / r.
    EXPECT_LE(p.Error(k, d.solution.q[k]).norm(), s.deadline_radius_m + 1e-10 / s.deadline_radius_m)
        << "k = " << k;
  }
  EXPECT_LE(p.BoundViolation(d.solution), 1e-10 / s.deadline_radius_m);
  ASSERT_EQ(static_cast<int>(d.multipliers.deadline.size()), N);
  double nu_max = 0.0;
  for (int k = 1; k < s.deadline_step; ++k) EXPECT_EQ(d.multipliers.deadline[k - 1], 0.0);
  for (double nu : d.multipliers.deadline) nu_max = std::max(nu_max, nu);
  EXPECT_GT(nu_max, 1e-3) << "the deadline was meant to bind";
  const KktResiduals kkt = CheckKkt(p, d.solution, d.multipliers);
  EXPECT_LE(kkt.stationarity_u, 1e-6) << kkt.ToString();
  EXPECT_LE(kkt.stationarity_q, 1e-6) << kkt.ToString();
  EXPECT_LE(kkt.complementarity, 1e-8) << kkt.ToString();
  EXPECT_LE(kkt.dual_sign, 1e-12) << kkt.ToString();
  EXPECT_GT(d.cost, free.cost * (1.0 + 1e-6));
  // A warm start from the free solve (no deadline multipliers) starts cold rather than fail; one
  // from the deadline solve itself reaches the same optimum.
  IpoptSolver::Options warm_options;
  warm_options.warm_start = true;
  const Summary from_free = IpoptSolver(warm_options).Solve(p, nullptr, &free);
  ASSERT_TRUE(from_free.converged()) << from_free.FullReport();
  EXPECT_NEAR(from_free.cost, d.cost, 1e-8 * d.cost);
  const Summary from_d = IpoptSolver(warm_options).Solve(p, nullptr, &d);
  ASSERT_TRUE(from_d.converged()) << from_d.FullReport();
  EXPECT_NEAR(from_d.cost, d.cost, 1e-8 * d.cost);
  // The check needs the deadline's multipliers and says which field is missing.
  Multipliers without = d.multipliers;
  without.deadline.clear();
  try {
    CheckKkt(p, d.solution, without);
    ADD_FAILURE() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("multipliers.deadline"), std::string::npos) << e.what();
  }
}

TEST(TrackingProblem, ADeadlineOutsideTheHorizonOrWithoutARadiusIsRefused) {
  auto map = MakeUr10Map();
  TrackingProblemSpec s = MakeUr10Spec(*map, 10);
  for (const auto& [step, radius, field] :
       {std::tuple{11, 0.01, "deadline_step"}, std::tuple{-1, 0.01, "deadline_step"},
        std::tuple{5, 0.0, "deadline_radius_m"},
        std::tuple{5, std::numeric_limits<double>::infinity(), "deadline_radius_m"}}) {
    s.deadline_step = step;
    s.deadline_radius_m = radius;
    try {
      TrackingProblem p(map, s);
      ADD_FAILURE() << "no throw for step " << step << ", radius " << radius;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  }
}

// Only Ipopt holds state constraints: the other backends refuse a deadline, naming themselves,
// rather than return an optimum that ignores it.
TEST(TrackingProblem, TheBackendsWithoutStateConstraintsRefuseADeadline) {
  auto map = MakeUr10Map();
  TrackingProblemSpec s = MakeUr10Spec(*map, 10);
  s.deadline_step = 5;
  s.deadline_radius_m = 0.01;
  const TrackingProblem p(map, s);
  const auto expect_refusal = [](const auto& solve, const char* backend) {
    try {
      solve();
      ADD_FAILURE() << backend << " did not refuse";
    } catch (const std::invalid_argument& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(backend), std::string::npos) << what;
      EXPECT_NE(what.find("deadline"), std::string::npos) << what;
    }
  };
  expect_refusal([&] { RiccatiSolver({}).Solve(p); }, "RiccatiSolver");
  expect_refusal([&] { CeresSolver({}).Solve(p); }, "CeresSolver");
  expect_refusal([&] { NloptSolver({}).Solve(p); }, "NloptSolver");
}

}  // namespace
}  // namespace lyapac::solvers
