#pragma once
/// The learning steps the actor-critic controllers share (ac and ac-certified): the check of
/// replacement weights, the critic update with a registered law, and the actor's gradient step.
/// Allocation-free: they run inside the control step.

#include <stdexcept>
#include <string>
#include <utility>

#include "controller/actor_critic.h"
#include "controller/controller.h"
#include "controller/critic_law.h"
#include "controller/network.h"

namespace lyapac::controller {

/// Throws std::invalid_argument unless both networks have h hidden units.
inline void CheckHiddenUnits(const Network& actor, const Network& critic, int h) {
  for (const auto& [field, net] : {std::pair{"actor", &actor}, std::pair{"critic", &critic}}) {
    if (net->hidden() != h) {
      throw std::invalid_argument(
          std::string("weights.") + field + ": expected h = " + std::to_string(h) +
          " hidden units (the controller's), got " + std::to_string(net->hidden()));
    }
  }
}

/// The targets and the critic error of one step, and the critic update's inputs, from λ̂(k) and
/// λ̂(k+1) already in *out: λ(k) = −Jᵀ Q e(k) + λ̂(k+1) (eq. 13), u*(k) = u_d − T R⁻¹ λ̂(k+1)
/// (eq. 12), e_c = λ̂(k) − λ(k) (eq. 15) and G − G_d with G_d = T J u_d (eq. 14). Fills
/// out->u_star and out->e_c; the inputs name `critic` and its evaluation at e(k).
inline CriticUpdateInputs CriticTargets(const CommonOptions& common, const Matrix6d& R_inv,
                                        const Network& critic, const NetworkEval& eval_k,
                                        StepOutput* out) {
  const double T = common.sample_time_s;
  Vector6d lambda_target;
  lambda_target.noalias() = -(out->J.transpose() * (common.Q * out->e));
  lambda_target += out->lambda_hat_next;
  out->u_star.noalias() = out->u_d - T * (R_inv * out->lambda_hat_next);
  out->e_c = out->lambda_hat - lambda_target;
  CriticUpdateInputs in;
  in.critic = &critic;
  in.eval_k = &eval_k;
  in.e = out->e;
  in.e_next = out->e_next;
  in.G_minus_Gd.noalias() = out->G - T * (out->J * out->u_d);
  in.e_c = out->e_c;
  return in;
}

/// One critic update with the law of `options` (eq. 19, eq. 20 or the gradient step): the
/// increments are added to *critic when finite, else skipped and flagged.
inline void ApplyCriticUpdate(const CriticLawOptions& options, const CriticUpdateInputs& in,
                              JointsByHidden* M, CriticStep* step, Network* critic,
                              StepOutput* out) {
  ComputeCriticStep(options, in, M, step);
  out->delta_ec = step->delta_ec;
  out->critic_flags = step->flags;
  if (step->dW_in.allFinite() && step->dW_out.allFinite()) {
    critic->W_in += step->dW_in;
    critic->W_out += step->dW_out;
  } else {
    out->critic_flags |= kNonFiniteUpdate;
  }
}

/// One gradient step on ½‖û − u*‖² (err = û − u*) at the weights that produced û from input e.
inline void ActorGradientStep(double rate, const Vector3d& e, const Vector6d& err,
                              const NetworkEval& eval, Network* actor) {
  HiddenVector back;
  back.noalias() = actor->W_out * err;  // ∂/∂s
  back.array() *= eval.ds.array();      // ∂/∂Z
  actor->W_out.noalias() -= rate * eval.s * err.transpose();
  actor->W_in.noalias() -= rate * e * back.transpose();
}

}  // namespace lyapac::controller
