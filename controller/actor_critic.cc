#include "controller/actor_critic.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <utility>

#include "controller/learning_steps.h"

namespace lyapac::controller {

void ActorCriticOptions::Visit(OptionsArchive* a) {
  a->Integer("hidden_units", &hidden_units, 1, kMaxHidden);
  a->Enum<Activation>("activation", &activation, kActivationNames);
  a->Number("actor_learning_rate", &actor_learning_rate);
  a->Number("critic_learning_rate", &critic.gradient_rate);
  a->Enum<CriticLaw>("critic_law", &critic.law, kCriticLawNames);
  a->Enum<LyapunovRealization>("lyapunov_realization", &critic.realization,
                               kLyapunovRealizationNames);
  a->Enum<LyapunovScaling>("lyapunov_scaling", &critic.scaling, kLyapunovScalingNames);
  a->Number("xi", &critic.xi);
  double range[2] = {init_weight_min, init_weight_max};
  a->Numbers("init_weight_range", range);
  init_weight_min = range[0];
  init_weight_max = range[1];
}

bool ActorCriticOptions::IsValid(std::string* why) const {
  auto fail = [why](std::string m) {
    if (why) *why = std::move(m);
    return false;
  };
  if (hidden_units < 1 || hidden_units > kMaxHidden) {
    return fail("actor_critic.hidden_units: expected 1.." + std::to_string(kMaxHidden) + ", got " +
                std::to_string(hidden_units));
  }
  if (!(actor_learning_rate >= 0.0) || !std::isfinite(actor_learning_rate)) {
    return fail("actor_critic.actor_learning_rate: expected a finite value >= 0");
  }
  if (!std::isfinite(init_weight_min) || !std::isfinite(init_weight_max) ||
      !(init_weight_min < init_weight_max)) {
    return fail("actor_critic.init_weight_range: expected finite [lo, hi] with lo < hi");
  }
  std::string w;
  if (!critic.IsValid(&w)) return fail("actor_critic." + w);
  return true;
}

ActorCriticController::ActorCriticController(const ur::UrModel& model, const CommonOptions& common,
                                             FeedForward feedforward,
                                             const ActorCriticOptions& options)
    : KinematicController(model, common, std::move(feedforward)), options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  R_inv_ = common_.R.inverse();
  std::mt19937_64 rng(options_.seed);
  actor_.activation = critic_.activation = options_.activation;
  actor_.Initialize(options_.hidden_units, options_.init_weight_min, options_.init_weight_max,
                    &rng);
  critic_.Initialize(options_.hidden_units, options_.init_weight_min, options_.init_weight_max,
                     &rng);
  actor0_ = actor_;
  critic0_ = critic_;
  critic_step_.Reset(options_.hidden_units);
  M_.resize(kNumJoints, options_.hidden_units);
}

void ActorCriticController::Reset() {
  KinematicController::Reset();
  actor_ = actor0_;
  critic_ = critic0_;
}

void ActorCriticController::SetWeights(const Network& actor, const Network& critic) {
  CheckHiddenUnits(actor, critic, options_.hidden_units);
  actor_ = actor;
  critic_ = critic;
}

void ActorCriticController::ComputeCommand(int /*k*/, StepOutput* out) {
  // Actor (eq. 11): û(k) = W_aoᵀ ρ(W_aiᵀ e(k)).
  Evaluate(actor_, out->e, &actor_eval_);
  out->u_raw = actor_eval_.out;
}

void ActorCriticController::AfterCommand(int /*k*/, StepOutput* out) {
  // Critic at k and at the predicted k+1 (eq. 10, eq. 14).
  Evaluate(critic_, out->e, &critic_eval_k_);
  Evaluate(critic_, out->e_next, &critic_eval_next_);
  out->lambda_hat = critic_eval_k_.out;
  out->lambda_hat_next = critic_eval_next_.out;
  // Targets (eq. 12, eq. 13), critic error (eq. 15), then the update.
  const CriticUpdateInputs in = CriticTargets(common_, R_inv_, critic_, critic_eval_k_, out);
  ApplyCriticUpdate(options_.critic, in, &M_, &critic_step_, &critic_, out);

  // Actor: one gradient step on ½‖û − u*‖² at the weights that produced û.
  const Vector6d err = actor_eval_.out - out->u_star;
  const double a = options_.actor_learning_rate;
  ActorGradientStep(a, out->e, err, actor_eval_, &actor_);

  out->actor_norm = actor_.WeightNorm();
  out->critic_norm = critic_.WeightNorm();
}

}  // namespace lyapac::controller
