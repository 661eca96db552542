#pragma once
/// The Lyapunov-based actor-critic kinematic controller (paper Sec. II-C, III; docs/design.md
/// "The controller, step k").

#include <cstdint>
#include <string>

#include "controller/controller.h"
#include "controller/critic_law.h"
#include "controller/network.h"
#include "controller/options.h"

namespace lyapac::controller {

/// Actor-critic options (defaults: the paper's simulation, Sec. IV-A).
struct ActorCriticOptions {
  int hidden_units = 6;  ///< h, actor and critic
  Activation activation = Activation::kSigmoid;
  double actor_learning_rate = 0.01;  ///< gradient step of ½‖û − u*‖² [1]
  CriticLawOptions critic;            ///< law, Ξ, gradient rate, degenerate rules
  double init_weight_min = -0.1;      ///< uniform initialisation range (paper: "a range")
  double init_weight_max = 0.1;
  /// Seeds the weight initialisation: the run's seed (ControllerContext::seed), not a field of
  /// the scenario section.
  std::uint64_t seed = 1;
  bool IsValid(std::string* why) const;
  /// The scenario section `actor_critic:` (controller/options.h).
  void Visit(OptionsArchive* archive);
};

/// Critic flag set when an update produced non-finite increments (skipped).
inline constexpr std::uint32_t kNonFiniteUpdate = 1u << 8;

class ActorCriticController final : public KinematicController {
 public:
  /// Throws std::invalid_argument naming the field on invalid options.
  ActorCriticController(const ur::UrModel& model, const CommonOptions& common,
                        FeedForward feedforward, const ActorCriticOptions& options);

  std::string_view name() const override { return "ac"; }
  void Reset() override;
  const Network* actor_network() const override { return &actor_; }
  const Network* critic_network() const override { return &critic_; }
  const CriticLawOptions* critic_law() const override { return &options_.critic; }
  /// Throws std::invalid_argument unless both networks have h = options().hidden_units.
  void SetWeights(const Network& actor, const Network& critic) override;

  const Network& actor() const { return actor_; }
  const Network& critic() const { return critic_; }
  Network& mutable_actor() { return actor_; }
  Network& mutable_critic() { return critic_; }
  const ActorCriticOptions& options() const { return options_; }

 protected:
  void ComputeCommand(int k, StepOutput* out) override;
  void AfterCommand(int k, StepOutput* out) override;

 private:
  ActorCriticOptions options_;
  Matrix6d R_inv_;
  Network actor_, critic_;
  Network actor0_, critic0_;
  NetworkEval actor_eval_, critic_eval_k_, critic_eval_next_;
  JointsByHidden M_;
  CriticStep critic_step_;
};

}  // namespace lyapac::controller
