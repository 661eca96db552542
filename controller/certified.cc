#include "controller/certified.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <utility>

#include "controller/learning_steps.h"
#include "controller/linalg.h"
#include "ur/barrier_measure.h"
#include "ur/fk_hessian.h"

namespace lyapac::controller {

namespace {

// The networks of ac-certified are centred, y = W_oᵀ (act(W_iᵀ e) − act(0)), so that a
// correction vanishes at e = 0 (a sigmoid network of (eq. 10, eq. 11) outputs W_oᵀ·½ there,
// a constant bias the filter would only fight by the factor 1 − α). The update laws see the
// centred activations, for which their gradients are the same expressions.
void EvaluateCentred(const Network& net, const Vector3d& e, NetworkEval* eval) {
  Evaluate(net, e, eval);
  const double s0 = net.activation == Activation::kSigmoid ? 0.5 : 0.0;
  eval->s.array() -= s0;
  eval->out.noalias() = net.W_out.transpose() * eval->s;
}

}  // namespace

void CertifiedOptions::Visit(OptionsArchive* a) {
  a->Number("alpha", &filter.alpha);
  a->Number("decrease_cap_m_s", &filter.decrease_cap_m_s);
  a->Number("ball_radius_m", &filter.ball_radius_m);
  a->Number("feedback_gain_1_s", &feedback_gain_1_s);
  a->Number("prior_speed_fraction", &prior_speed_fraction);
  a->Number("nullspace_sigma_gain", &nullspace_sigma_gain);
  a->Number("remainder_bound_m", &filter.remainder_bound_m);
  a->Flag("include_remainder", &filter.include_remainder);
  a->Number("command_accel_rad_s2", &filter.command_accel_rad_s2);
  a->Text("weights", &weights);
  // The singularity barrier (lyapunov_filter.h BarrierOptions), off by default.
  a->Flag("barrier", &filter.barrier.enabled);
  a->Number("barrier_h_min", &filter.barrier.h_min);
  a->Number("barrier_gamma", &filter.barrier.gamma);
  a->Number("barrier_hessian_bound", &filter.barrier.hessian_bound);
}

bool CertifiedOptions::IsValid(std::string* why) const {
  if (!filter.IsValid(why)) return false;
  if (!(feedback_gain_1_s > 0.0) || !std::isfinite(feedback_gain_1_s)) {
    if (why) *why = "ac_certified.feedback_gain_1_s: expected a finite value > 0";
    return false;
  }
  if (!(prior_speed_fraction > 0.0 && prior_speed_fraction <= 1.0)) {
    if (why) *why = "ac_certified.prior_speed_fraction: expected 0 < value <= 1";
    return false;
  }
  if (!(nullspace_sigma_gain >= 0.0) || !std::isfinite(nullspace_sigma_gain)) {
    if (why) *why = "ac_certified.nullspace_sigma_gain: expected a finite value >= 0";
    return false;
  }
  if (!weights.empty() && !correction) {
    if (why)
      *why = "ac_certified.weights: '" + weights + "' was not read (scenarios/weights_file.h)";
    return false;
  }
  if (correction && !correction->IsValid(why)) return false;
  return true;
}

CertifiedController::CertifiedController(const ur::UrModel& model, const CommonOptions& common,
                                         FeedForward feedforward,
                                         const ActorCriticOptions& actor_critic,
                                         const CertifiedOptions& options, CertifiedActor actor)
    : KinematicController(model, common, std::move(feedforward)),
      ac_(actor_critic),
      options_(options),
      actor_kind_(actor),
      filter_(model, common.sample_time_s, common.Q, common.R, options.filter),
      pred_data_(model) {
  std::string why;
  if (!ac_.IsValid(&why)) throw std::invalid_argument(why);
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  if (!(options_.feedback_gain_1_s * common_.sample_time_s < 1.0)) {
    throw std::invalid_argument(
        "ac_certified.feedback_gain_1_s: expected K·T < 1 (the prior's one-step decay), got "
        "K·T = " +
        std::to_string(options_.feedback_gain_1_s * common_.sample_time_s));
  }
  R_inv_ = common_.R.inverse();
  std::mt19937_64 rng(ac_.seed);
  actor_.activation = critic_.activation = ac_.activation;
  actor_.Initialize(ac_.hidden_units, ac_.init_weight_min, ac_.init_weight_max, &rng);
  critic_.Initialize(ac_.hidden_units, ac_.init_weight_min, ac_.init_weight_max, &rng);
  actor0_ = actor_;
  critic0_ = critic_;
  critic_step_.Reset(ac_.hidden_units);
  M_.resize(kNumJoints, ac_.hidden_units);
}

std::string_view CertifiedController::name() const {
  switch (actor_kind_) {
    case CertifiedActor::kFeedForward:
      return "ac-certified-filter";
    case CertifiedActor::kPrior:
      return "ac-certified-prior";
    case CertifiedActor::kLearning:
      break;
  }
  return "ac-certified";
}

void CertifiedController::Reset() {
  KinematicController::Reset();
  actor_ = actor0_;
  critic_ = critic0_;
  u_hat_.setZero();
  filter_result_ = LyapunovFilterResult{};
  ForgetMotion();
}

void CertifiedController::ForgetMotion() {
  u_last_.setZero();
  // At rest: every command "written" long ago, zero.
  for (Written& w : in_flight_) w = Written{};
  in_flight_head_ = 0;
}

const Network* CertifiedController::actor_network() const {
  return actor_kind_ == CertifiedActor::kLearning ? &actor_ : nullptr;
}
const Network* CertifiedController::critic_network() const {
  return actor_kind_ == CertifiedActor::kLearning ? &critic_ : nullptr;
}
const CriticLawOptions* CertifiedController::critic_law() const {
  return actor_kind_ == CertifiedActor::kLearning ? &ac_.critic : nullptr;
}

void CertifiedController::SetWeights(const Network& actor, const Network& critic) {
  if (actor_kind_ != CertifiedActor::kLearning) {
    KinematicController::SetWeights(actor, critic);  // throws: nothing learns
  }
  CheckHiddenUnits(actor, critic, ac_.hidden_units);
  actor_ = actor;
  critic_ = critic;
}

namespace {

// The largest s ≤ 1 keeping |base + s·add| inside fraction of each limit (0 when base alone is
// beyond it).
double ScaleIntoRoom(const Vector6d& base, const Vector6d& add, double fraction,
                     const Vector6d& limits) {
  double s = 1.0;
  for (int j = 0; j < kNumJoints; ++j) {
    const double room = fraction * limits[j] - std::abs(base[j]);
    const double need = std::abs(add[j]);
    if (room <= 0.0) return 0.0;
    if (need > room) s = std::min(s, room / need);
  }
  return s;
}

}  // namespace

// The prior u_fb = s J⁺ K e, s ≤ 1 the largest factor keeping |u_d + u_fb| inside
// prior_speed_fraction of each limit (0 when u_d alone is beyond it).
void CertifiedController::PriorFeedback(const Matrix63d& J_pinv, const Vector3d& e,
                                        const Vector6d& u_d, Vector6d* u_fb) const {
  u_fb->noalias() = J_pinv * (options_.feedback_gain_1_s * e);
  *u_fb *= ScaleIntoRoom(u_d, *u_fb, options_.prior_speed_fraction, model_.qd_max_rad_s);
}

// Not in the paper: u_σ = k_σ (I − J⁺J) ∇σ_min(J_pos) (∇σ_min: ur/fk_hessian.h). The
// projection leaves J u unchanged, so the task error sees u_σ only through the remainder.
void CertifiedController::NullspaceSigma(const ur::Ur10Data& kin, const Matrix63d& J_pinv,
                                         const Vector6d& base, Vector6d* u_sigma) const {
  u_sigma->setZero();
  if (options_.nullspace_sigma_gain == 0.0) return;
  Vector6d grad;
  if (!(ur::PositionSigmaMinGradient(kin, &grad) > 0.0)) return;  // singular: no direction
  *u_sigma = options_.nullspace_sigma_gain * (grad - J_pinv * (kin.J_position * grad));
  *u_sigma *= ScaleIntoRoom(base, *u_sigma, options_.prior_speed_fraction, model_.qd_max_rad_s);
}

// λ_p(e) = −Jᵀ Q e / (K T): Σ_i of −Jᵀ Q e(k+i) with e(k+i) = (1 − K T)^i e, the co-state of
// the prior policy (not in the paper; the network learns what it leaves out).
void CertifiedController::PriorCostate(const Matrix36d& J, const Vector3d& e,
                                       Vector6d* lambda) const {
  const double KT = options_.feedback_gain_1_s * common_.sample_time_s;
  lambda->noalias() = -(J.transpose() * (common_.Q * e)) / KT;
}

// Behind a latency of d periods the command written at step j acts from period j + d on: in
// period p the arm averages the ramp v(j) of the command written at j = p − d, or, when none
// was written then (the loop missed or coalesced a package), holds the last command written
// before at its speed u(j) (its ramp finished within its own period).
Vector6d CertifiedController::SpeedInPeriod(int p, bool* none, bool* infeasible) const {
  const int d = lookahead_periods();
  const Written* last = nullptr;
  for (int i = 0; i < d; ++i) {
    const Written& w = in_flight_[i];
    if (w.step <= p - d && (!last || w.step > last->step)) last = &w;
  }
  // Of d commands written at distinct steps ≤ k − 1, at most d − 1 lie above p − d ≥ k − d: one
  // is found (before the first d commands, the sentinel: the arm at rest).
  if (none) *none = !last || last->step == Written{}.step;
  if (infeasible) *infeasible = last && last->infeasible;
  if (!last) return Vector6d::Zero();
  return last->step == p - d ? last->v : last->u;
}

// Behind a latency of d periods the command written now acts in period k + d: the joints will
// then be at q̂ = q(k) + T Σ_{p=k}^{k+d−1} (the speed of period p) (lyapunov_filter.h), and the
// filter and the actor act on that state. Not in the paper: its plant (eq. 1) has no latency.
const ur::Ur10Data& CertifiedController::Predict(int k, StepOutput* out, Matrix36d* J) {
  const int d = lookahead_periods();
  if (d == 0) {
    *J = out->J;
    return data_;
  }
  const double T = common_.sample_time_s;
  for (int p = k; p < k + d; ++p) out->q_pred += T * SpeedInPeriod(p);
  ur::ComputeKinematics(model_, out->q_pred, &pred_data_);
  *J = pred_data_.J_position;
  out->e_pred = ahead_->x_d - pred_data_.p_BE;  // Step checked that ahead_ is set
  out->G_pred = ahead_->x_d_next - ahead_->x_d;
  return pred_data_;
}

Vector6d CertifiedController::PriorCommand(const ur::Ur10Data& kin, const Vector3d& e,
                                           const Vector6d& u_d) const {
  Matrix63d J_pinv;
  JacobianPseudoInverse(kin.J_position, common_.pinv_rel_tol, &J_pinv);
  Vector6d u_fb, u_sigma;
  PriorFeedback(J_pinv, e, u_d, &u_fb);
  NullspaceSigma(kin, J_pinv, u_d + u_fb, &u_sigma);
  return u_d + u_fb + u_sigma;
}

void CertifiedController::ComputeCommand(int k, StepOutput* out) {
  Matrix36d J;
  const ur::Ur10Data& kin = Predict(k, out, &J);
  const Vector3d& e = out->e_pred;
  Vector6d u_fb, u_sigma;
  Matrix63d J_pinv;
  if (actor_kind_ != CertifiedActor::kFeedForward) {
    JacobianPseudoInverse(J, common_.pinv_rel_tol, &J_pinv);  // J(q̂) = kin's Jacobian
  }
  switch (actor_kind_) {
    case CertifiedActor::kFeedForward:
      u_hat_ = out->u_d;
      break;
    case CertifiedActor::kPrior:
      PriorFeedback(J_pinv, e, out->u_d, &u_fb);
      NullspaceSigma(kin, J_pinv, out->u_d + u_fb, &u_sigma);
      u_hat_ = out->u_d + u_fb + u_sigma;
      break;
    case CertifiedActor::kLearning:
      // Actor (eq. 11), departing from the paper: û = u_d + u_fb + u_σ + c(ê, q̂, t) +
      // W_aoᵀ ρ(W_aiᵀ e) (at the predicted ê, q̂ and time (k + d) T behind a latency), c the
      // trained correction (trained_correction.h; zero without weights).
      PriorFeedback(J_pinv, e, out->u_d, &u_fb);
      NullspaceSigma(kin, J_pinv, out->u_d + u_fb, &u_sigma);
      EvaluateCentred(actor_, e, &actor_eval_);
      u_hat_ = out->u_d + u_fb + u_sigma + actor_eval_.out;
      if (options_.correction) {
        const double t = (k + lookahead_periods()) * common_.sample_time_s;
        u_hat_ += EvaluateCorrection(*options_.correction, e, out->q_pred, t);
      }
      break;
  }
  out->u_actor = u_hat_;
  if (!u_hat_.allFinite()) {
    out->u_raw = u_hat_;  // the step reports kNonFiniteOutput and sends zero
    return;
  }
  // The rate box (u_last_ ± a_c T) is the filter's: the command as sent changes by at most
  // a_c T + q per period, what the actuator's residual bound W assumes.
  if (filter_.options().barrier.enabled) {
    // The barrier at the state the filter acts on (q̂ behind a latency).
    barrier_state_.h = ur::BarrierMeasure(kin, &barrier_state_.grad);
    filter_.Filter(u_hat_, e, out->G_pred, J, &filter_result_, &u_last_, &barrier_state_);
  } else {
    filter_.Filter(u_hat_, e, out->G_pred, J, &filter_result_, &u_last_);
  }
  out->u_raw = filter_result_.u;
  out->filter_flags = filter_result_.flags;
}

Vector6d CertifiedController::PlantSpeed(const Vector6d& u) {
  // Behind speedj's ramp the joints average the ramp from the last command (ur/actuator.h): the
  // filter returned it for its own command; a command changed after it (the speed limiter,
  // which the filter's in-limit output does not trigger) gets its own.
  if (!filter_.RampAware()) return u;
  if (u == filter_result_.u) return filter_result_.u_plant;
  return ur::AverageSpeedOfRamp(u_last_, u, filter_.constants().ramp_accel_rad_s2,
                                common_.sample_time_s);
}

void CertifiedController::AfterCommand(int k, StepOutput* out) {
  u_last_ = out->u;
  const bool infeasible = (out->filter_flags & kFilterInfeasible) != 0;
  out->acting_infeasible = infeasible;  // no latency: this command acts in the period
  if (const int d = lookahead_periods(); d > 0) {
    // What acts in the period now starting; then this command replaces the oldest written.
    out->u_acting = SpeedInPeriod(k, &out->no_command_acting, &out->acting_infeasible);
    in_flight_[in_flight_head_] = Written{k, out->u, out->u_plant, infeasible};
    in_flight_head_ = (in_flight_head_ + 1) % d;
    // The model's e(k+1) (eq. 3) with what acts in the period, not with this command.
    out->e_next.noalias() = out->e + out->G - common_.sample_time_s * out->J * out->u_acting;
  }
  if (actor_kind_ != CertifiedActor::kLearning) return;
  // Critic (eq. 10) with the prior: λ̂(e) = λ_p(e) + W_coᵀ σ(W_ciᵀ e), at k and at the
  // predicted k+1 (eq. 14); λ_p at k+1 uses J(k) (the step's only Jacobian).
  EvaluateCentred(critic_, out->e, &critic_eval_k_);
  EvaluateCentred(critic_, out->e_next, &critic_eval_next_);
  Vector6d prior_k, prior_next;
  PriorCostate(out->J, out->e, &prior_k);
  PriorCostate(out->J, out->e_next, &prior_next);
  out->lambda_hat = prior_k + critic_eval_k_.out;
  out->lambda_hat_next = prior_next + critic_eval_next_.out;
  // Targets (eq. 12, eq. 13) and critic error (eq. 15); the prior is fixed, so the law moves
  // the network part.
  const CriticUpdateInputs in = CriticTargets(common_, R_inv_, critic_, critic_eval_k_, out);
  ApplyCriticUpdate(ac_.critic, in, &M_, &critic_step_, &critic_, out);

  // Actor: one gradient step on ½‖û − u*‖²; ∂û/∂W is the network's (the prior is fixed). Not in
  // the paper: no step where the trained correction acts (its target is (eq. 12) with the ground
  // truth's co-state, which the online critic only approximates: stepping there too raised
  // paper-sim's gap at H = 5 s from 0.10 % to 9.7 %).
  const bool trained_acts =
      options_.correction && CorrectionGate(*options_.correction, out->e_pred.norm()) > 0.0;
  if (!trained_acts) {
    const Vector6d err = u_hat_ - out->u_star;
    const double a = ac_.actor_learning_rate;
    // Its input is the e û was evaluated at (ê behind a latency).
    ActorGradientStep(a, out->e_pred, err, actor_eval_, &actor_);
  }

  out->actor_norm = actor_.WeightNorm();
  out->critic_norm = critic_.WeightNorm();
}

}  // namespace lyapac::controller
