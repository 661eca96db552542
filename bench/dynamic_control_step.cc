#include "bench/dynamic_control_step.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lyapac::bench {

using Eigen::MatrixXd;
using Eigen::VectorXd;

DynamicSizeActorCritic::DynamicSizeActorCritic(const controller::ActorCriticController& fixed) {
  const auto& opt = fixed.options();
  const auto& common = fixed.common();
  if (opt.activation != controller::Activation::kSigmoid ||
      opt.critic.law != controller::CriticLaw::kLyapunov ||
      opt.critic.realization != controller::LyapunovRealization::kJoint ||
      opt.critic.scaling != controller::LyapunovScaling::kConsistent ||
      fixed.feedforward().rule() != controller::FeedForwardRule::kPreviousJacobian ||
      common.speed_limit_mode != controller::SpeedLimitMode::kClamp) {
    throw std::invalid_argument(
        "DynamicSizeActorCritic: expected sigmoid, lyapunov/joint/consistent, previous_jacobian, "
        "clamp");
  }
  const auto& model = fixed.model();
  dh_.resize(kNumJoints, 4);
  for (int i = 0; i < kNumJoints; ++i) {
    dh_(i, 0) = model.dh[i].a_m;
    dh_(i, 1) = model.dh[i].d_m;
    dh_(i, 2) = model.dh[i].alpha_rad;
    dh_(i, 3) = model.dh[i].theta_offset_rad;
  }
  T0_ = model.BaseTransform();
  T_tool_ = model.T_flange_tool;
  qd_max_ = model.qd_max_rad_s;
  T_ = common.sample_time_s;
  pinv_rel_tol_ = common.pinv_rel_tol;
  actor_rate_ = opt.actor_learning_rate;
  xi_ = opt.critic.xi;
  tol_ = opt.critic.tolerances;
  Q_ = common.Q;
  R_ = common.R;
  R_inv_ = R_.inverse();
  Wai_ = fixed.actor().W_in;
  Wao_ = fixed.actor().W_out;
  Wci_ = fixed.critic().W_in;
  Wco_ = fixed.critic().W_out;
  P_.resize(3, kNumJoints + 1);
  Z_.resize(3, kNumJoints);
  J_.resize(3, kNumJoints);
}

void DynamicSizeActorCritic::Kinematics(const VectorXd& q) {
  MatrixXd R = T0_.topLeftCorner(3, 3);
  P_.col(0) = T0_.topRightCorner(3, 1);
  for (int i = 0; i < kNumJoints; ++i) {
    const double theta = q[i] + dh_(i, 3);
    const double ct = std::cos(theta), st = std::sin(theta);
    const double ca = std::cos(dh_(i, 2)), sa = std::sin(dh_(i, 2));
    MatrixXd Ri(3, 3);
    Ri << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0.0, sa, ca;
    VectorXd pi(3);
    pi << dh_(i, 0) * ct, dh_(i, 0) * st, dh_(i, 1);
    Z_.col(i) = R.col(2);
    P_.col(i + 1) = R * pi + P_.col(i);
    R = R * Ri;
  }
  p_BE_ = R * T_tool_.topRightCorner(3, 1) + P_.col(kNumJoints);
  for (int i = 0; i < kNumJoints; ++i) {
    const VectorXd z = Z_.col(i);
    const VectorXd r = p_BE_ - P_.col(i);
    J_(0, i) = z[1] * r[2] - z[2] * r[1];
    J_(1, i) = z[2] * r[0] - z[0] * r[2];
    J_(2, i) = z[0] * r[1] - z[1] * r[0];
  }
}

void DynamicSizeActorCritic::Evaluate(const MatrixXd& W_in, const MatrixXd& W_out,
                                      const VectorXd& e, Eval* eval) const {
  eval->z = W_in.transpose() * e;
  eval->s.resize(eval->z.size());
  eval->ds.resize(eval->z.size());
  for (Eigen::Index i = 0; i < eval->z.size(); ++i) {
    const double s = 1.0 / (1.0 + std::exp(-eval->z[i]));
    eval->s[i] = s;
    eval->ds[i] = s * (1.0 - s);
  }
  eval->out = W_out.transpose() * eval->s;
}

MatrixXd DynamicSizeActorCritic::SymmetricPinv(const MatrixXd& A, double rel_tol, int* rank) const {
  Eigen::SelfAdjointEigenSolver<MatrixXd> es(A);
  const VectorXd& lambda = es.eigenvalues();
  const double lmax = lambda.cwiseAbs().maxCoeff();
  MatrixXd pinv = MatrixXd::Zero(A.rows(), A.cols());
  *rank = 0;
  if (!(lmax > 0.0)) return pinv;
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    if (lambda[i] > rel_tol * lmax) {
      pinv += (1.0 / lambda[i]) * es.eigenvectors().col(i) * es.eigenvectors().col(i).transpose();
      ++*rank;
    }
  }
  return pinv;
}

void DynamicSizeActorCritic::Step(const VectorXd& q, const VectorXd& x_d,
                                  const VectorXd& x_d_next) {
  u_ = VectorXd::Zero(kNumJoints);
  if (!q.allFinite() || !x_d.allFinite() || !x_d_next.allFinite()) return;
  Kinematics(q);
  const VectorXd e = x_d - p_BE_;
  const VectorXd G = x_d_next - x_d;
  // Feed-forward from the previous Jacobian.
  const MatrixXd& Jp = has_previous_ ? J_prev_ : J_;
  int rank = 0;
  const MatrixXd J_pinv = Jp.transpose() * SymmetricPinv(Jp * Jp.transpose(), pinv_rel_tol_, &rank);
  const VectorXd u_d = J_pinv * G / T_;
  J_prev_ = J_;
  has_previous_ = true;
  // Actor and speed limits.
  Eval actor;
  Evaluate(Wai_, Wao_, e, &actor);
  if (!actor.out.allFinite()) return;
  u_ = actor.out;
  for (int i = 0; i < kNumJoints; ++i) u_[i] = std::clamp(u_[i], -qd_max_[i], qd_max_[i]);
  const VectorXd e_next = e + G - T_ * J_ * u_;
  const VectorXd u_e = u_d - u_;
  const double psi = 0.5 * (e.dot(Q_ * e) + u_e.dot(R_ * u_e));
  // Critic at k and k+1, targets, critic error.
  Eval ck, cn;
  Evaluate(Wci_, Wco_, e, &ck);
  Evaluate(Wci_, Wco_, e_next, &cn);
  const VectorXd lambda_target = -(J_.transpose() * (Q_ * e)) + cn.out;
  const VectorXd u_star = u_d - T_ * (R_inv_ * cn.out);
  const VectorXd e_c = ck.out - lambda_target;
  // Critic update: Δe_c (eq. 28), joint minimum-norm realisation.
  const VectorXd G_minus_Gd = G - T_ * (J_ * u_d);
  const int h = static_cast<int>(Wco_.rows());
  MatrixXd dW_in = MatrixXd::Zero(kTaskDim, h), dW_out = MatrixXd::Zero(h, kNumJoints);
  const MatrixXd M = Wco_.transpose() * ck.ds.asDiagonal();
  const double ec_sq = e_c.squaredNorm();
  if (std::sqrt(ec_sq) > tol_.critic_error) {
    const VectorXd delta_ec = (-2.0 * G_minus_Gd.dot(e_next) / (xi_ * ec_sq)) * e_c;
    const double s_sq = ck.s.squaredNorm();
    const double e_sq = e.squaredNorm();
    const bool use_out = s_sq > tol_.layer_norm_sq;
    const bool use_in = e_sq > tol_.layer_norm_sq;
    if (use_out || use_in) {
      MatrixXd A = MatrixXd::Zero(kNumJoints, kNumJoints);
      if (use_out) A.diagonal().setConstant(s_sq);
      if (use_in) A += e_sq * (M * M.transpose());
      const MatrixXd A_pinv = SymmetricPinv(A, tol_.eigen_rel, &rank);
      if (rank > 0) {
        const VectorXd y = A_pinv * delta_ec;
        if (use_out) dW_out += ck.s * y.transpose();
        if (use_in) dW_in += e * (M.transpose() * y).transpose();
      }
    }
  }
  if (dW_in.allFinite() && dW_out.allFinite()) {
    Wci_ += dW_in;
    Wco_ += dW_out;
  }
  // Actor gradient step on ½‖û − u*‖².
  const VectorXd err = actor.out - u_star;
  VectorXd back = Wao_ * err;
  back.array() *= actor.ds.array();
  Wao_ -= actor_rate_ * actor.s * err.transpose();
  Wai_ -= actor_rate_ * e * back.transpose();
  const double actor_norm = std::sqrt(Wai_.squaredNorm() + Wao_.squaredNorm());
  const double critic_norm = std::sqrt(Wci_.squaredNorm() + Wco_.squaredNorm());
  diagnostics_ = actor_norm + critic_norm + psi;
}

}  // namespace lyapac::bench
