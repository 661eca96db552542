#include "controller/feedforward.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "controller/linalg.h"

namespace lyapac::controller {

std::string_view ToString(FeedForwardRule v) {
  return common::NameOf<FeedForwardRule>(kFeedForwardRuleNames, v);
}

FeedForwardRule FeedForwardRuleFromString(std::string_view name) {
  return common::ValueOf<FeedForwardRule>(kFeedForwardRuleNames, name, "feedforward");
}

double SolvePositionIk(const ur::UrModel& model, const Vector3d& x_target, const Vector6d& q_start,
                       int max_iterations, Vector6d* q) {
  ur::Ur10Data data(model);
  *q = q_start;
  double err = INFINITY;
  double mu = 1e-3;  // Levenberg damping [m], adapted
  for (int it = 0; it < max_iterations; ++it) {
    ur::ComputeKinematics(model, *q, &data);
    const Vector3d r = x_target - data.p_BE;
    err = r.norm();
    if (err < 1e-12) break;
    const Matrix36d& J = data.J_position;
    const Matrix3d A = J * J.transpose() + mu * mu * Matrix3d::Identity();
    const Vector6d dq = J.transpose() * A.ldlt().solve(r);
    const Vector6d q_try = *q + dq;
    ur::ComputeForwardKinematics(model, q_try, &data);
    const double err_try = (x_target - data.p_BE).norm();
    if (err_try < err) {
      *q = q_try;
      mu = std::max(mu * 0.3, 1e-9);
    } else {
      mu *= 10.0;
      if (mu > 1e3) break;
    }
  }
  ur::ComputeForwardKinematics(model, *q, &data);
  return (x_target - data.p_BE).norm();
}

FeedForward::FeedForward(FeedForwardRule rule, const ur::UrModel& model,
                         const Trajectory& reference, double sample_time_s, int num_steps,
                         const Vector6d& q0, double pinv_rel_tol)
    : rule_(rule), T_(sample_time_s), pinv_rel_tol_(pinv_rel_tol) {
  if (rule_ != FeedForwardRule::kReferenceJoint) return;
  q_ref_.resize(static_cast<size_t>(num_steps) + 1);
  Vector6d q = q0;
  for (int k = 0; k <= num_steps; ++k) {
    const Vector3d x = reference.Position(k * sample_time_s);
    Vector6d sol;
    const double err = SolvePositionIk(model, x, q, k == 0 ? 500 : 50, &sol);
    if (!(err < 1e-9)) {
      throw std::invalid_argument(
          "feedforward: reference_joint: the reference is unreachable at t = " +
          std::to_string(k * sample_time_s) + " s (IK residual " + std::to_string(err) + " m)");
    }
    q_ref_[static_cast<size_t>(k)] = sol;
    q = sol;
  }
}

void FeedForward::Reset() { has_previous_ = false; }

void FeedForward::Compute(int k, const Matrix36d& J, const Vector3d& G, Vector6d* u_d) {
  switch (rule_) {
    case FeedForwardRule::kZero:
      u_d->setZero();
      return;
    case FeedForwardRule::kJacobianPinv: {
      Matrix63d J_pinv;
      JacobianPseudoInverse(J, pinv_rel_tol_, &J_pinv);
      u_d->noalias() = J_pinv * G / T_;
      return;
    }
    case FeedForwardRule::kPreviousJacobian: {
      const Matrix36d& Jp = has_previous_ ? J_prev_ : J;
      Matrix63d J_pinv;
      JacobianPseudoInverse(Jp, pinv_rel_tol_, &J_pinv);
      u_d->noalias() = J_pinv * G / T_;
      J_prev_ = J;
      has_previous_ = true;
      return;
    }
    case FeedForwardRule::kReferenceJoint: {
      const size_t n = q_ref_.size();
      const size_t i = std::min(static_cast<size_t>(std::max(k, 0)), n >= 2 ? n - 2 : 0);
      if (n < 2) {
        u_d->setZero();
        return;
      }
      *u_d = (q_ref_[i + 1] - q_ref_[i]) / T_;
      return;
    }
  }
}

}  // namespace lyapac::controller
