#include "solvers/tracking_problem.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace lyapac::solvers {

namespace {

std::string Num(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

[[noreturn]] void Fail(const std::string& field, const std::string& expected,
                       const std::string& got) {
  throw std::invalid_argument("TrackingProblem." + field + ": expected " + expected + ", got " +
                              got);
}

template <typename M>
void CheckSpd(const M& m, const std::string& field, bool semi) {
  if (!m.allFinite()) Fail(field, "finite entries", "non-finite");
  // Symmetry to round-off of the entries' scale.
  const double scale = std::max(1.0, m.cwiseAbs().maxCoeff());
  if ((m - m.transpose()).cwiseAbs().maxCoeff() > 1e-12 * scale) {
    Fail(field, "a symmetric matrix", "an asymmetric one");
  }
  Eigen::SelfAdjointEigenSolver<M> es(m);
  const double min_eig = es.eigenvalues().minCoeff();
  if (semi ? !(min_eig >= -1e-12 * scale) : !(min_eig > 0.0)) {
    Fail(field, semi ? "positive semi-definite" : "positive definite",
         "minimum eigenvalue " + Num(min_eig));
  }
}

// Finite q_min < q_max with q(0) between them, when the position limits are enforced.
void CheckPositionLimits(const TrackingProblemSpec& s) {
  if (s.enforce_position_limits) {
    for (int i = 0; i < kNumJoints; ++i) {
      std::string idx = std::to_string(i);  // (not "[" + …: GCC 12 -Wrestrict false positive)
      idx.insert(idx.begin(), '[');
      idx.push_back(']');
      if (!std::isfinite(s.q_min_rad[i]) || !std::isfinite(s.q_max_rad[i]) ||
          !(s.q_min_rad[i] < s.q_max_rad[i])) {
        Fail("q_min_rad/q_max_rad" + idx, "finite q_min < q_max",
             Num(s.q_min_rad[i]) + " / " + Num(s.q_max_rad[i]));
      }
      if (s.q0[i] < s.q_min_rad[i] || s.q0[i] > s.q_max_rad[i]) {
        Fail("q0" + idx,
             "a value inside the position limits [" + Num(s.q_min_rad[i]) + ", " +
                 Num(s.q_max_rad[i]) + "] (otherwise the problem is infeasible)",
             Num(s.q0[i]));
      }
    }
  }
}

}  // namespace

TrackingProblem::TrackingProblem(std::shared_ptr<const TaskMap> task_map, TrackingProblemSpec spec)
    : task_map_(std::move(task_map)), spec_(std::move(spec)) {
  if (!task_map_) Fail("task_map", "a task map", "null");
  Validate();
  const Vector3d e0 = Error(0, spec_.q0);
  initial_state_cost_ = 0.5 * e0.dot(spec_.Q * e0);
}

void TrackingProblem::Validate() const {
  const TrackingProblemSpec& s = spec_;
  const int n_u = static_cast<int>(s.u_d.size());
  if (n_u == 0) Fail("horizon", "N >= 1 steps (u_d of size N)", "N = 0");
  if (static_cast<int>(s.x_d.size()) != n_u + 1) {
    Fail("x_d", "N + 1 = " + std::to_string(n_u + 1) + " samples", std::to_string(s.x_d.size()));
  }
  if (!(s.sample_time_s > 0.0) || !std::isfinite(s.sample_time_s)) {
    Fail("sample_time_s", "a finite value > 0", Num(s.sample_time_s));
  }
  CheckSpd(s.Q, "Q", false);
  CheckSpd(s.R, "R", false);
  CheckSpd(s.Q_terminal, "Q_terminal", true);
  if (!s.q0.allFinite()) Fail("q0", "finite joint angles", "non-finite");
  for (size_t k = 0; k < s.x_d.size(); ++k) {
    if (!s.x_d[k].allFinite()) {
      Fail("x_d[" + std::to_string(k) + "]", "finite reference", "non-finite (NaN or inf)");
    }
  }
  for (size_t k = 0; k < s.u_d.size(); ++k) {
    if (!s.u_d[k].allFinite()) {
      Fail("u_d[" + std::to_string(k) + "]", "finite feed-forward", "non-finite (NaN or inf)");
    }
  }
  CheckPositionLimits(s);
  if (s.enforce_speed_limits) {
    for (int i = 0; i < kNumJoints; ++i) {
      if (!(s.qd_max_rad_s[i] > 0.0) || !std::isfinite(s.qd_max_rad_s[i])) {
        Fail("qd_max_rad_s[" + std::to_string(i) + "]", "a finite value > 0",
             Num(s.qd_max_rad_s[i]));
      }
    }
  }
  if (s.deadline_step < 0 || s.deadline_step > n_u) {
    Fail("deadline_step", "0 (none) or a step in 1.." + std::to_string(n_u),
         std::to_string(s.deadline_step));
  }
  if (s.deadline_step > 0 &&
      (!(s.deadline_radius_m > 0.0) || !std::isfinite(s.deadline_radius_m))) {
    Fail("deadline_radius_m", "a finite value > 0", Num(s.deadline_radius_m));
  }
}

Trajectory TrackingProblem::Rollout(const std::vector<Vector6d>& u) const {
  const int N = horizon();
  if (static_cast<int>(u.size()) != N) {
    Fail("Rollout(u)", std::to_string(N) + " controls", std::to_string(u.size()));
  }
  Trajectory t;
  t.u = u;
  t.q.resize(N + 1);
  t.q[0] = spec_.q0;
  for (int k = 0; k < N; ++k) t.q[k + 1] = t.q[k] + spec_.sample_time_s * u[k];
  return t;
}

Trajectory TrackingProblem::ZeroControlGuess() const {
  return Rollout(std::vector<Vector6d>(horizon(), Vector6d::Zero()));
}

Vector3d TrackingProblem::Error(int k, const Vector6d& q) const {
  Vector3d x;
  Matrix36d J;
  task_map_->Evaluate(q, &x, &J);
  return spec_.x_d[k] - x;
}

void TrackingProblem::CheckTrajectory(const Trajectory& t) const {
  const int N = horizon();
  if (static_cast<int>(t.u.size()) != N || static_cast<int>(t.q.size()) != N + 1) {
    Fail("trajectory", std::to_string(N + 1) + " states and " + std::to_string(N) + " controls",
         std::to_string(t.q.size()) + " states and " + std::to_string(t.u.size()) + " controls");
  }
}

std::vector<double> TrackingProblem::StageCosts(const Trajectory& t) const {
  CheckTrajectory(t);
  const int N = horizon();
  std::vector<double> c(N + 1, 0.0);
  for (int k = 0; k < N; ++k) {
    const Vector3d e = Error(k, t.q[k]);
    const Vector6d ue = spec_.u_d[k] - t.u[k];
    c[k] = 0.5 * (e.dot(spec_.Q * e) + ue.dot(spec_.R * ue));
  }
  const Vector3d eN = Error(N, t.q[N]);
  c[N] = 0.5 * eN.dot(spec_.Q_terminal * eN);
  return c;
}

double TrackingProblem::Cost(const Trajectory& t) const {
  const std::vector<double> c = StageCosts(t);
  double sum = 0.0;
  for (double v : c) sum += v;
  return sum;
}

double TrackingProblem::StateCost(int k, const Vector6d& q, Vector6d* grad, Matrix6d* hess) const {
  return WeightedError(k, q, (k == horizon()) ? spec_.Q_terminal : spec_.Q, grad, hess);
}

void TrackingProblem::RequireNoDeadline(const char* backend) const {
  if (!has_deadline()) return;
  throw std::invalid_argument(std::string(backend) +
                              ": expected a problem without an error deadline (only the Ipopt "
                              "backend holds it), got deadline_step = " +
                              std::to_string(spec_.deadline_step));
}

double TrackingProblem::DeadlineConstraint(int k, const Vector6d& q, Vector6d* grad,
                                           Matrix6d* hess) const {
  return WeightedError(k, q, Matrix3d::Identity(), grad, hess);
}

double TrackingProblem::WeightedError(int k, const Vector6d& q, const Matrix3d& W, Vector6d* grad,
                                      Matrix6d* hess) const {
  Vector3d x;
  Matrix36d J;
  Matrix6d H_w;  // Σ_a (W(x − x_d))_a ∂²f_a/∂q² = −Σ_a (We)_a ∂²f_a/∂q²
  if (hess) {
    task_map_->EvaluateWeightedSecondOrder(q, W, spec_.x_d[k], &x, &J, &H_w);
  } else {
    task_map_->Evaluate(q, &x, &J);
  }
  const Vector3d e = spec_.x_d[k] - x;
  const Vector3d We = W * e;
  if (grad) grad->noalias() = -J.transpose() * We;
  if (hess) {
    // ∂²/∂q² ½ eᵀWe with e = x_d − f(q): JᵀWJ − Σ_a (We)_a ∂²f_a/∂q².
    hess->noalias() = J.transpose() * W * J;
    *hess += H_w;
  }
  return 0.5 * e.dot(We);
}

double TrackingProblem::ControlCost(int k, const Vector6d& u, Vector6d* grad) const {
  const Vector6d ue = spec_.u_d[k] - u;
  const Vector6d Rue = spec_.R * ue;
  if (grad) *grad = -Rue;
  return 0.5 * ue.dot(Rue);
}

double TrackingProblem::ReducedCostAndGradient(const std::vector<Vector6d>& u,
                                               std::vector<Vector6d>* grad,
                                               std::vector<Vector6d>* costate) const {
  const Trajectory t = Rollout(u);
  const int N = horizon();
  const double T = spec_.sample_time_s;
  double cost = initial_state_cost_;
  std::vector<Vector6d> dq(N + 1, Vector6d::Zero());  // ∂(state cost)/∂q(k)
  for (int k = 1; k <= N; ++k) cost += StateCost(k, t.q[k], &dq[k], nullptr);
  std::vector<Vector6d> du(N);
  for (int k = 0; k < N; ++k) cost += ControlCost(k, u[k], &du[k]);
  if (grad || costate) {
    if (grad) grad->resize(N);
    if (costate) costate->resize(N);
    Vector6d lambda = dq[N];  // λ(N)
    for (int k = N - 1; k >= 0; --k) {
      // Here lambda = λ(k+1).
      if (grad) (*grad)[k] = du[k] + T * lambda;
      if (costate) (*costate)[k] = lambda;
      if (k >= 1) lambda += dq[k];  // λ(k) = −J(k)ᵀQe(k) + λ(k+1)  (eq. 7)
    }
  }
  return cost;
}

double TrackingProblem::DynamicsResidual(const Trajectory& t) const {
  CheckTrajectory(t);
  double r = (t.q[0] - spec_.q0).cwiseAbs().maxCoeff();
  for (int k = 0; k < horizon(); ++k) {
    r = std::max(r, (t.q[k + 1] - t.q[k] - spec_.sample_time_s * t.u[k]).cwiseAbs().maxCoeff());
  }
  return r;
}

double TrackingProblem::BoundViolation(const Trajectory& t) const {
  CheckTrajectory(t);
  double v = 0.0;
  const int N = horizon();
  if (spec_.enforce_position_limits) {
    for (int k = 1; k <= N; ++k) {
      v = std::max(v, (t.q[k] - spec_.q_max_rad).maxCoeff());
      v = std::max(v, (spec_.q_min_rad - t.q[k]).maxCoeff());
    }
  }
  if (spec_.enforce_speed_limits) {
    for (int k = 0; k < N; ++k) {
      v = std::max(v, (t.u[k].cwiseAbs() - spec_.qd_max_rad_s).maxCoeff());
    }
  }
  if (has_deadline()) {
    for (int k = spec_.deadline_step; k <= N; ++k) {
      v = std::max(v, Error(k, t.q[k]).norm() - spec_.deadline_radius_m);
    }
  }
  return v;
}

double TrackingProblem::ProjectedReducedGradient(const std::vector<Vector6d>& u) const {
  if (spec_.enforce_position_limits) return std::numeric_limits<double>::quiet_NaN();
  std::vector<Vector6d> g;
  ReducedCostAndGradient(u, &g, nullptr);
  double r = 0.0;
  for (int k = 0; k < horizon(); ++k) {
    Vector6d step = u[k] - g[k];
    if (spec_.enforce_speed_limits) {
      step = step.cwiseMax(-spec_.qd_max_rad_s).cwiseMin(spec_.qd_max_rad_s);
    }
    r = std::max(r, (u[k] - step).cwiseAbs().maxCoeff());
  }
  return r;
}

}  // namespace lyapac::solvers
