#pragma once
/// The verified controller `ac-certified`: an actor-critic in the paper's framework whose
/// command passes through the one-step Lyapunov filter (controller/lyapunov_filter.h), and its
/// two ablations. Departures from the paper, each named where it is implemented:
///   - actor (eq. 11): û = u_d + u_fb + W_aoᵀ ρ(W_aiᵀ e), a learned joint-space correction on
///     top of a prior u_fb = s J⁺ K e (K the feedback gain, s ≤ 1 the largest factor that keeps
///     u_d + u_fb inside 95 % of the speed limits); the paper's actor is the network alone;
///   - critic (eq. 10): λ̂(e) = λ_p(e) + W_coᵀ σ(W_ciᵀ e) with the prior λ_p(e) = −Jᵀ Q e /(K T),
///     the co-state of the prior policy (Σ_i Q e(k+i) for the geometric decay e(k+i) =
///     (1 − KT)^i e); the network learns the rest with the scenario's critic law applied to
///     the network part, so its target (eq. 13) is not identically zero;
///   - an optional null-space term u_σ = k_σ (I − J⁺J) ∇σ_min(J_pos) in the prior
///     (`nullspace_sigma_gain`, 0 by default): it moves the joints the 3-D task leaves free
///     toward larger σ_min, so that a run stays where the certificate's region
///     (σ_min ≥ s) is; it does not change J u, so the task sees none of it to first order;
///   - the command sent is the filter's, not the actor's (u_raw = filtered command: every
///     output is inside the speed limits, never clamped).
/// Variants: "ac-certified-filter" (actor replaced by u_d, no learning: the filter alone) and
/// "ac-certified-prior" (û = u_d + u_fb, no networks, no learning), so that a report can say
/// whether learning helps.

#include <limits>
#include <memory>
#include <string>
#include <string_view>

#include "controller/actor_critic.h"
#include "controller/controller.h"
#include "controller/lyapunov_filter.h"
#include "controller/options.h"
#include "controller/trained_correction.h"

namespace lyapac::controller {

/// What drives the filter's input û.
enum class CertifiedActor {
  kLearning,     ///< prior + network, actor and critic learn ("ac-certified")
  kFeedForward,  ///< û = u_d, nothing learns ("ac-certified-filter")
  kPrior,        ///< û = u_d + u_fb, nothing learns ("ac-certified-prior")
};

struct CertifiedOptions {
  LyapunovFilterOptions filter;
  double feedback_gain_1_s = 5.0;      ///< K of the prior u_fb and of λ_p [1/s], K T < 1
  double prior_speed_fraction = 0.95;  ///< u_d + u_fb kept inside this fraction of the limits
  /// k_σ of the null-space term u_σ = k_σ (I − J⁺J) ∇σ_min(J_pos) [rad²/(m s)]; 0: none.
  double nullspace_sigma_gain = 0.0;
  /// The trained correction's file (`lyapac train`; scenario key ac_certified.weights, CLI
  /// --weights FILE), read at the edge into `correction` (scenarios/weights_file.h); empty: none.
  std::string weights;
  /// The trained correction c(e, q, t) added to ac-certified's actor (trained_correction.h);
  /// null: none. The ablations ac-certified-filter and ac-certified-prior never use it.
  std::shared_ptr<const TrainedCorrection> correction;
  bool IsValid(std::string* why) const;
  /// The scenario section `ac_certified:` (controller/options.h).
  void Visit(OptionsArchive* archive);
};

class CertifiedController final : public KinematicController {
 public:
  /// Throws std::invalid_argument naming the field on invalid options.
  CertifiedController(const ur::UrModel& model, const CommonOptions& common,
                      FeedForward feedforward, const ActorCriticOptions& actor_critic,
                      const CertifiedOptions& options, CertifiedActor actor);

  std::string_view name() const override;
  void Reset() override;
  /// The commands in flight and the rate box's reference u(k−1) back to rest (zero); the
  /// actor, the critic and the filter's state are kept.
  void ForgetMotion() override;
  const Network* actor_network() const override;
  const Network* critic_network() const override;
  const CriticLawOptions* critic_law() const override;
  void SetWeights(const Network& actor, const Network& critic) override;
  const LyapunovFilter* lyapunov_filter() const override { return &filter_; }
  /// The actuator's latency d: the command is computed for the state d periods ahead
  /// (lyapunov_filter.h), predicted with the d commands in flight.
  int lookahead_periods() const override { return filter_.constants().latency_periods; }

  const LyapunovFilter& filter() const { return filter_; }
  const CertifiedOptions& options() const { return options_; }
  CertifiedActor actor_kind() const { return actor_kind_; }
  /// The actor's command û of the last step (before the filter).
  const Vector6d& last_actor_command() const { return u_hat_; }
  /// The last filter call.
  const LyapunovFilterResult& last_filter() const { return filter_result_; }
  /// The prior u_d + u_fb + u_σ at the kinematics kin (Jacobian kin.J_position), task error e and
  /// feed-forward u_d: what the actor's correction is added to (verify/train.h fits to it).
  Vector6d PriorCommand(const ur::Ur10Data& kin, const Vector3d& e, const Vector6d& u_d) const;

 protected:
  void ComputeCommand(int k, StepOutput* out) override;
  void AfterCommand(int k, StepOutput* out) override;
  Vector6d PlantSpeed(const Vector6d& u) override;

 private:
  // The prior u_fb with J⁺ of the step's Jacobian.
  void PriorFeedback(const Matrix63d& J_pinv, const Vector3d& e, const Vector6d& u_d,
                     Vector6d* u_fb) const;
  // The null-space term u_σ for the kinematics kin (J⁺ of its Jacobian), scaled into what base
  // leaves of prior_speed_fraction of each limit.
  void NullspaceSigma(const ur::Ur10Data& kin, const Matrix63d& J_pinv, const Vector6d& base,
                      Vector6d* u_sigma) const;
  // q̂(k+d), ê, Ĝ and J(q̂) into out->q_pred, e_pred, G_pred and *J (d = 0: q, e, G, J); the
  // kinematics at q̂.
  const ur::Ur10Data& Predict(int k, StepOutput* out, Matrix36d* J);
  void PriorCostate(const Matrix36d& J, const Vector3d& e, Vector6d* lambda) const;

  ActorCriticOptions ac_;
  CertifiedOptions options_;
  CertifiedActor actor_kind_;
  LyapunovFilter filter_;
  Matrix6d R_inv_;
  Network actor_, critic_;
  Network actor0_, critic0_;
  NetworkEval actor_eval_, critic_eval_k_, critic_eval_next_;
  JointsByHidden M_;
  CriticStep critic_step_;
  Vector6d u_hat_ = Vector6d::Zero();
  Vector6d u_last_ = Vector6d::Zero();  ///< the last command (the rate limit's reference)
  LyapunovFilterResult filter_result_;
  BarrierState barrier_state_;  // h and ∇h at q̂ (the barrier on)
  // The average joint speed of period p behind a latency d (the command acting in it); *none
  // (if given) is set when no command written so far acts in it.
  Vector6d SpeedInPeriod(int p, bool* none = nullptr, bool* infeasible = nullptr) const;

  // The last d = lookahead_periods() commands written: the step, the command as sent and the
  // ramp's average it gives in the period it acts in; oldest at in_flight_head_.
  struct Written {
    int step = std::numeric_limits<int>::min() / 2;  ///< long ago: the arm at rest
    Vector6d u = Vector6d::Zero();
    Vector6d v = Vector6d::Zero();
    bool infeasible = false;  ///< the filter found no decreasing command for it
  };
  static constexpr int kMaxInFlight = 16;
  Written in_flight_[kMaxInFlight];
  int in_flight_head_ = 0;
  ur::Ur10Data pred_data_;
};

}  // namespace lyapac::controller
