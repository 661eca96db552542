#include "solvers/ceres_solver.h"

#include <ceres/ceres.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <stdexcept>

namespace lyapac::solvers {

namespace {

template <int D>
Eigen::Matrix<double, D, D> SymmetricSqrt(const Eigen::Matrix<double, D, D>& W) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, D, D>> es(W);
  const Eigen::Matrix<double, D, 1> s = es.eigenvalues().cwiseMax(0.0).cwiseSqrt();
  return es.eigenvectors() * s.asDiagonal() * es.eigenvectors().transpose();
}

using RowMajor36 = Eigen::Matrix<double, 3, 6, Eigen::RowMajor>;
using RowMajor66 = Eigen::Matrix<double, 6, 6, Eigen::RowMajor>;

// r = S (x_d(k) − f(q(k))) on the block q(k) (kStates).
class StateResidual final : public ceres::SizedCostFunction<3, 6> {
 public:
  StateResidual(const TaskMap& map, const Vector3d& x_d, const Matrix3d& S)
      : map_(map), x_d_(x_d), S_(S) {}
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const Vector6d q = Eigen::Map<const Vector6d>(p[0]);
    Vector3d x;
    Matrix36d J;
    map_.Evaluate(q, &x, &J);
    Eigen::Map<Vector3d>{r} = S_ * (x_d_ - x);
    if (jac && jac[0]) Eigen::Map<RowMajor36>{jac[0]} = -S_ * J;
    return true;
  }

 private:
  const TaskMap& map_;
  Vector3d x_d_;
  Matrix3d S_;
};

// r = S_R (u_d(k) − (q(k+1) − q(k))/T) on blocks [q(k+1), q(k)] (kStates, k ≥ 1).
class DifferenceResidual final : public ceres::SizedCostFunction<6, 6, 6> {
 public:
  DifferenceResidual(const Vector6d& u_d, const Matrix6d& S, double T) : u_d_(u_d), S_(S), T_(T) {}
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const Vector6d q1 = Eigen::Map<const Vector6d>(p[0]);
    const Vector6d q0 = Eigen::Map<const Vector6d>(p[1]);
    Eigen::Map<Vector6d>{r} = S_ * (u_d_ - (q1 - q0) / T_);
    if (jac) {
      if (jac[0]) Eigen::Map<RowMajor66>{jac[0]} = -S_ / T_;
      if (jac[1]) Eigen::Map<RowMajor66>{jac[1]} = S_ / T_;
    }
    return true;
  }

 private:
  Vector6d u_d_;
  Matrix6d S_;
  double T_;
};

// r = S_R (u_d(0) − (q(1) − q0)/T) on block q(1) (kStates, k = 0), or, with T = 1 and
// q0 = 0, r = S_R (u_d − u) on block u(k) (kControls).
class FirstDifferenceResidual final : public ceres::SizedCostFunction<6, 6> {
 public:
  FirstDifferenceResidual(const Vector6d& u_d, const Vector6d& q0, const Matrix6d& S, double T)
      : u_d_(u_d), q0_(q0), S_(S), T_(T) {}
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    const Vector6d q1 = Eigen::Map<const Vector6d>(p[0]);
    Eigen::Map<Vector6d>{r} = S_ * (u_d_ - (q1 - q0_) / T_);
    if (jac && jac[0]) Eigen::Map<RowMajor66>{jac[0]} = -S_ / T_;
    return true;
  }

 private:
  Vector6d u_d_, q0_;
  Matrix6d S_;
  double T_;
};

// r = S (x_d(k) − f(q0 + T Σ_{j<k} u(j))) on blocks u(0..k−1) (kControls).
class RolloutStateResidual final : public ceres::CostFunction {
 public:
  RolloutStateResidual(const TaskMap& map, int k, const Vector3d& x_d, const Vector6d& q0,
                       const Matrix3d& S, double T)
      : map_(map), k_(k), x_d_(x_d), q0_(q0), S_(S), T_(T) {
    set_num_residuals(3);
    for (int j = 0; j < k; ++j) mutable_parameter_block_sizes()->push_back(6);
  }
  bool Evaluate(double const* const* p, double* r, double** jac) const override {
    Vector6d q = q0_;
    for (int j = 0; j < k_; ++j) q += T_ * Eigen::Map<const Vector6d>(p[j]);
    Vector3d x;
    Matrix36d J;
    map_.Evaluate(q, &x, &J);
    Eigen::Map<Vector3d>{r} = S_ * (x_d_ - x);
    if (jac) {
      const RowMajor36 d = -T_ * S_ * J;  // ∂r/∂u(j), the same for every j < k
      for (int j = 0; j < k_; ++j) {
        if (jac[j]) Eigen::Map<RowMajor36>{jac[j]} = d;
      }
    }
    return true;
  }

 private:
  const TaskMap& map_;
  int k_;
  Vector3d x_d_;
  Vector6d q0_;
  Matrix3d S_;
  double T_;
};

SolverStatus MapStatus(const ceres::Solver::Summary& s) {
  switch (s.termination_type) {
    case ceres::CONVERGENCE:
      return SolverStatus::kOptimal;
    case ceres::NO_CONVERGENCE:
      return s.message.find("time") != std::string::npos ? SolverStatus::kMaxTime
                                                         : SolverStatus::kMaxIterations;
    case ceres::FAILURE:
      return SolverStatus::kNumericalFailure;
    default:
      return SolverStatus::kFailed;
  }
}

}  // namespace

std::string_view ToString(CeresSolver::Parameterization v) {
  return common::NameOf<CeresSolver::Parameterization>(kCeresParameterizationNames, v);
}

CeresSolver::Parameterization CeresParameterizationFromString(std::string_view name) {
  return common::ValueOf<CeresSolver::Parameterization>(kCeresParameterizationNames, name,
                                                        "ceres.parameterization");
}

bool CeresSolver::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = "CeresSolver::Options." + m;
    return false;
  };
  if (max_iterations < 0) {
    return fail("max_iterations: expected >= 0, got " + std::to_string(max_iterations));
  }
  if (!(function_tolerance >= 0.0) || !(gradient_tolerance >= 0.0) ||
      !(parameter_tolerance >= 0.0)) {
    return fail("*_tolerance: expected >= 0, got a negative or NaN value");
  }
  if (!(stall_gradient_tolerance > 0.0)) {
    return fail("stall_gradient_tolerance: expected > 0, got " +
                std::to_string(stall_gradient_tolerance));
  }
  if (!(max_time_s > 0.0))
    return fail("max_time_s: expected > 0, got " + std::to_string(max_time_s));
  ceres::LinearSolverType type;
  if (!ceres::StringToLinearSolverType(linear_solver, &type)) {
    return fail("linear_solver: expected a Ceres linear solver name, got '" + linear_solver + "'");
  }
  if (num_threads < 1)
    return fail("num_threads: expected >= 1, got " + std::to_string(num_threads));
  return true;
}

CeresSolver::CeresSolver(Options options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

namespace {

// The parameterization's limits: each supports one kind of bound only.
void CheckLimitsFit(const TrackingProblemSpec& s, bool controls) {
  if (controls && s.enforce_position_limits) {
    throw std::invalid_argument(
        "TrackingProblem.enforce_position_limits: expected false for the Ceres 'controls' "
        "parameterization (position limits are not parameter bounds on u), got true");
  }
  if (!controls && s.enforce_speed_limits) {
    throw std::invalid_argument(
        "TrackingProblem.enforce_speed_limits: expected false for the Ceres 'states' "
        "parameterization (speed limits couple neighbouring q blocks), got true");
  }
}

// Square roots of the cost weights: the residuals are S (·) with Sᵀ S = W.
struct ResidualWeights {
  Matrix3d S_Q, S_Qf;
  Matrix6d S_R;
  bool terminal = false;  // Q_f ≠ 0: the state residual at k = N exists
};

ResidualWeights MakeResidualWeights(const TrackingProblemSpec& s) {
  ResidualWeights w;
  w.S_Q = SymmetricSqrt<3>(s.Q);
  w.S_Qf = SymmetricSqrt<3>(s.Q_terminal);
  w.S_R = SymmetricSqrt<6>(s.R);
  w.terminal = s.Q_terminal.cwiseAbs().maxCoeff() > 0.0;
  return w;
}

// lo ≤ block k ≤ hi, entry by entry, for the N blocks.
void SetBoxBounds(const Vector6d& lo, const Vector6d& hi, int N, std::vector<double>* x,
                  ceres::Problem* cp) {
  for (int k = 0; k < N; ++k) {
    for (int i = 0; i < kNumJoints; ++i) {
      cp->SetParameterLowerBound(&(*x)[6 * k], i, lo[i]);
      cp->SetParameterUpperBound(&(*x)[6 * k], i, hi[i]);
    }
  }
}

// kControls: block k holds u(k); speed limits are parameter bounds.
void AddControlsResiduals(const TrackingProblem& problem, const ResidualWeights& w,
                          std::vector<double>* x, ceres::Problem* cp) {
  const TrackingProblemSpec& s = problem.spec();
  const int N = problem.horizon();
  const double T = problem.sample_time_s();
  auto block = [x](int i) { return &(*x)[6 * i]; };
  for (int k = 0; k < N; ++k) {
    cp->AddResidualBlock(new FirstDifferenceResidual(s.u_d[k], Vector6d::Zero(), w.S_R, 1.0),
                         nullptr, block(k));
  }
  for (int k = 1; k <= N; ++k) {
    if (k == N && !w.terminal) continue;
    std::vector<double*> blocks;
    for (int j = 0; j < k; ++j) blocks.push_back(block(j));
    cp->AddResidualBlock(
        new RolloutStateResidual(problem.task_map(), k, s.x_d[k], s.q0, k == N ? w.S_Qf : w.S_Q, T),
        nullptr, blocks);
  }
  if (s.enforce_speed_limits) SetBoxBounds(-s.qd_max_rad_s, s.qd_max_rad_s, N, x, cp);
}

// kStates: block i holds q(i+1); position limits are parameter bounds.
void AddStatesResiduals(const TrackingProblem& problem, const ResidualWeights& w,
                        std::vector<double>* x, ceres::Problem* cp) {
  const TrackingProblemSpec& s = problem.spec();
  const int N = problem.horizon();
  const double T = problem.sample_time_s();
  auto block = [x](int i) { return &(*x)[6 * i]; };
  cp->AddResidualBlock(new FirstDifferenceResidual(s.u_d[0], s.q0, w.S_R, T), nullptr, block(0));
  for (int k = 1; k < N; ++k) {
    cp->AddResidualBlock(new DifferenceResidual(s.u_d[k], w.S_R, T), nullptr, block(k),
                         block(k - 1));
  }
  for (int k = 1; k <= N; ++k) {
    if (k == N && !w.terminal) continue;
    cp->AddResidualBlock(new StateResidual(problem.task_map(), s.x_d[k], k == N ? w.S_Qf : w.S_Q),
                         nullptr, block(k - 1));
  }
  if (s.enforce_position_limits) SetBoxBounds(s.q_min_rad, s.q_max_rad, N, x, cp);
}

ceres::Solver::Options MakeCeresOptions(const CeresSolver::Options& o) {
  ceres::Solver::Options co;
  co.minimizer_type = ceres::TRUST_REGION;
  co.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  ceres::StringToLinearSolverType(o.linear_solver, &co.linear_solver_type);
  co.max_num_iterations = o.max_iterations;
  co.function_tolerance = o.function_tolerance;
  co.gradient_tolerance = o.gradient_tolerance;
  co.parameter_tolerance = o.parameter_tolerance;
  co.max_solver_time_in_seconds = o.max_time_s;
  co.num_threads = o.num_threads;
  co.minimizer_progress_to_stdout = o.verbose;
  co.logging_type = o.verbose ? ceres::PER_MINIMIZER_ITERATION : ceres::SILENT;
  return co;
}

// The trajectory the parameter blocks describe.
Trajectory SolutionFromBlocks(const TrackingProblem& problem, bool controls,
                              const std::vector<double>& x) {
  const int N = problem.horizon();
  const double T = problem.sample_time_s();
  auto block = [&x](int i) { return &x[6 * i]; };
  if (controls) {
    std::vector<Vector6d> u(N);
    for (int k = 0; k < N; ++k) u[k] = Eigen::Map<const Vector6d>(block(k));
    return problem.Rollout(u);
  }
  Trajectory t;
  t.q.resize(N + 1);
  t.u.resize(N);
  t.q[0] = problem.spec().q0;
  for (int k = 1; k <= N; ++k) t.q[k] = Eigen::Map<const Vector6d>(block(k - 1));
  for (int k = 0; k < N; ++k) t.u[k] = (t.q[k + 1] - t.q[k]) / T;
  return t;
}

// Ceres' CONVERGENCE includes stalls (function/parameter tolerance); accept it as optimal only
// with a small projected gradient: the common reduced gradient when defined, else Ceres' own.
void RejectStall(double stall_gradient_tolerance, Summary* summary) {
  const double g =
      std::isnan(summary->reduced_gradient) ? summary->kkt_residual : summary->reduced_gradient;
  if (summary->status == SolverStatus::kOptimal && !(g <= stall_gradient_tolerance)) {
    summary->status = SolverStatus::kNumericalFailure;
    summary->message += " [lyapac: stalled, projected gradient " + std::to_string(g) + " > " +
                        std::to_string(stall_gradient_tolerance) + "]";
  }
}

}  // namespace

Summary CeresSolver::Solve(const TrackingProblem& problem, const Trajectory* initial_guess) const {
  problem.RequireNoDeadline("CeresSolver");
  const TrackingProblemSpec& s = problem.spec();
  const bool controls = options_.parameterization == Parameterization::kControls;
  CheckLimitsFit(s, controls);
  const auto t0 = std::chrono::steady_clock::now();
  const int N = problem.horizon();
  const Trajectory guess =
      initial_guess ? problem.Rollout(initial_guess->u) : problem.ZeroControlGuess();
  const ResidualWeights weights = MakeResidualWeights(s);

  // Parameter storage: u(0..N−1) or q(1..N), 6 doubles each, contiguous.
  std::vector<double> x(6 * N);
  for (int k = 0; k < N; ++k) {
    Eigen::Map<Vector6d>{&x[6 * k]} = controls ? guess.u[k] : guess.q[k + 1];
  }
  ceres::Problem cp;
  if (controls) {
    AddControlsResiduals(problem, weights, &x, &cp);
  } else {
    AddStatesResiduals(problem, weights, &x, &cp);
  }
  // A terminal block without a residual (Q_f = 0) would be a free parameter with no cost in
  // kStates only if nothing touched it; the difference residual always does.

  const ceres::Solver::Options co = MakeCeresOptions(options_);
  Summary summary;
  summary.backend = Backend::kCeres;
  std::string why;
  if (!co.IsValid(&why)) {
    summary.status = SolverStatus::kFailed;
    summary.message = "Ceres options: " + why;
    return summary;
  }
  ceres::Solver::Summary cs;
  ceres::Solve(co, &cp, &cs);
  summary.status = MapStatus(cs);
  summary.message =
      std::string(ceres::TerminationTypeToString(cs.termination_type)) + ": " + cs.message;
  summary.iterations = cs.iterations.empty() ? 0 : static_cast<int>(cs.iterations.size()) - 1;
  if (!cs.iterations.empty()) summary.kkt_residual = cs.iterations.back().gradient_max_norm;
  summary.solution = SolutionFromBlocks(problem, controls, x);
  summary.solve_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  FillCommonFields(problem, &summary);
  RejectStall(options_.stall_gradient_tolerance, &summary);
  return summary;
}

}  // namespace lyapac::solvers
