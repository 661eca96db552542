#pragma once
/// For comparison only: the actor-critic control step of controller::ActorCriticController
/// (KinematicController::Step + ComputeCommand + AfterCommand) re-written with dynamic-size
/// Eigen (MatrixXd / VectorXd, temporaries on the heap), so controller_benchmark can put
/// fixed-size and dynamic-size Eigen side by side. Same math in the same order; it supports only
/// the configuration the benchmark runs (below) and is never used by the library.

#include <Eigen/Core>

#include "controller/actor_critic.h"

namespace lyapac::bench {

class DynamicSizeActorCritic {
 public:
  /// Copies the model, options and current weights of `fixed`. Supported: sigmoid networks,
  /// the Lyapunov critic law realised jointly with the consistent scaling, feed-forward from the
  /// previous Jacobian, clamped speed limits. Throws std::invalid_argument otherwise.
  explicit DynamicSizeActorCritic(const controller::ActorCriticController& fixed);

  /// One control step at q(k) [rad] (6), x_d(k), x_d(k+1) [m] (3); the command is u().
  void Step(const Eigen::VectorXd& q, const Eigen::VectorXd& x_d, const Eigen::VectorXd& x_d_next);

  const Eigen::VectorXd& u() const { return u_; }  ///< command after clamping [rad/s] (6)
  const Eigen::MatrixXd& actor_W_in() const { return Wai_; }
  const Eigen::MatrixXd& actor_W_out() const { return Wao_; }
  const Eigen::MatrixXd& critic_W_in() const { return Wci_; }
  const Eigen::MatrixXd& critic_W_out() const { return Wco_; }
  /// ψ(k) plus both weight norms of the last step (computed as the fixed controller does).
  double diagnostics() const { return diagnostics_; }

 private:
  struct Eval {
    Eigen::VectorXd z, s, ds, out;
  };
  void Kinematics(const Eigen::VectorXd& q);
  void Evaluate(const Eigen::MatrixXd& W_in, const Eigen::MatrixXd& W_out, const Eigen::VectorXd& e,
                Eval* eval) const;
  Eigen::MatrixXd SymmetricPinv(const Eigen::MatrixXd& A, double rel_tol, int* rank) const;

  // Model.
  Eigen::MatrixXd dh_;  // 6 × 4: a, d, α, θ offset
  Eigen::MatrixXd T0_, T_tool_;
  Eigen::VectorXd qd_max_;
  // Options.
  double T_, pinv_rel_tol_, actor_rate_, xi_;
  controller::CriticTolerances tol_;
  Eigen::MatrixXd Q_, R_, R_inv_;
  // Weights.
  Eigen::MatrixXd Wai_, Wao_, Wci_, Wco_;
  // Feed-forward state.
  bool has_previous_ = false;
  Eigen::MatrixXd J_prev_;
  // Per-step results.
  Eigen::MatrixXd P_, Z_;  // joint origins (3 × 7), joint axes (3 × 6)
  Eigen::VectorXd p_BE_;
  Eigen::MatrixXd J_;  // 3 × 6
  Eigen::VectorXd u_;
  double diagnostics_ = 0.0;
};

}  // namespace lyapac::bench
