#pragma once
/// The interface every kinematic controller in lyapac implements, and the pieces they share:
/// kinematics at q(k), the tracking error (eq. 3), the feed-forward, joint-speed limiting and
/// the one-step cost ψ(k) (eq. 5).

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "controller/feedforward.h"
#include "ur/kinematics.h"
#include "ur/model.h"
#include "ur/types.h"

namespace lyapac::controller {

struct Network;           // controller/network.h
struct CriticLawOptions;  // controller/critic_law.h
class LyapunovFilter;     // controller/lyapunov_filter.h

/// What a control step returned.
enum class StepStatus {
  kOk,
  kNonFiniteInput,   ///< q, x_d or x_d(k+1) had NaN/Inf: zero command returned
  kNonFiniteOutput,  ///< the controller produced NaN/Inf: zero command returned
  /// The controller predicts across its actuator's latency (lookahead_periods() > 0) and the
  /// caller passed no reference that far ahead: zero command returned.
  kMissingLookahead,
};
/// The names of StepStatus values (common/enum_names.h).
inline constexpr common::EnumName<StepStatus> kStepStatusNames[] = {
    {StepStatus::kOk, "ok"},
    {StepStatus::kNonFiniteInput, "non_finite_input"},
    {StepStatus::kNonFiniteOutput, "non_finite_output"},
    {StepStatus::kMissingLookahead, "missing_lookahead"},
};
std::string_view ToString(StepStatus s);

/// How commands beyond the joint speed limits are handled.
enum class SpeedLimitMode {
  kClamp,  ///< saturate each joint at ±qd_max (default)
  kScale,  ///< scale the whole vector so the most violating joint sits at its limit
  kNone,   ///< pass through (violations are counted, never hidden)
};
/// The names of SpeedLimitMode values (common/enum_names.h).
inline constexpr common::EnumName<SpeedLimitMode> kSpeedLimitModeNames[] = {
    {SpeedLimitMode::kClamp, "clamp"},
    {SpeedLimitMode::kScale, "scale"},
    {SpeedLimitMode::kNone, "none"},
};
std::string_view ToString(SpeedLimitMode m);
SpeedLimitMode SpeedLimitModeFromString(std::string_view name);

/// Options every controller shares.
struct CommonOptions {
  double sample_time_s = 0.002;              ///< T [s] (eq. 1)
  Matrix3d Q = 10.0 * Matrix3d::Identity();  ///< task error weight (eq. 5), SPD
  Matrix6d R = 0.1 * Matrix6d::Identity();   ///< control deviation weight (eq. 5), SPD
  SpeedLimitMode speed_limit_mode = SpeedLimitMode::kClamp;
  double pinv_rel_tol = 1e-12;  ///< eigenvalues of J Jᵀ below this·λ_max dropped in J⁺
  /// Checks T > 0, Q and R symmetric positive definite (named fields in *why).
  bool IsValid(std::string* why) const;
};

/// Everything a control step produced (filled in place: no allocation).
struct StepOutput {
  StepStatus status = StepStatus::kOk;
  Vector6d u = Vector6d::Zero();  ///< command sent (after speed limiting) [rad/s]
  /// The average joint speed the controller expects over the period for u: u itself, unless
  /// its actuator model says otherwise (ac-certified behind speedj's ramp: the ramp's average
  /// from the last command). The robot loop's actuator check differences against T · this.
  Vector6d u_plant = Vector6d::Zero();
  Vector6d u_raw = Vector6d::Zero();   ///< controller output before limiting [rad/s]
  Vector6d u_d = Vector6d::Zero();     ///< feed-forward u_d(k) [rad/s]
  Vector3d x = Vector3d::Zero();       ///< f(q(k)) [m]
  Vector3d e = Vector3d::Zero();       ///< e(k) = x_d(k) − x(k) [m]
  Vector3d G = Vector3d::Zero();       ///< G(k) = x_d(k+1) − x_d(k) [m]
  Vector3d e_next = Vector3d::Zero();  ///< predicted e(k+1) = e + G − T J u (eq. 3) [m]
  Matrix36d J = Matrix36d::Zero();     ///< position Jacobian at q(k)
  double psi = 0.0;                    ///< ψ(k) = ½(eᵀQe + u_eᵀRu_e), u_e = u_d − u
  bool clamped = false;                ///< speed limiting changed the command
  int limited_joints = 0;              ///< joints beyond their limit before limiting
  // Actor-critic diagnostics (zero for the baselines).
  Vector6d lambda_hat = Vector6d::Zero();       ///< λ̂(k)
  Vector6d lambda_hat_next = Vector6d::Zero();  ///< λ̂(k+1)
  Vector6d e_c = Vector6d::Zero();              ///< critic error (eq. 15)
  Vector6d delta_ec = Vector6d::Zero();         ///< Δe_c asked by (eq. 28)
  Vector6d u_star = Vector6d::Zero();           ///< actor target (eq. 12)
  std::uint32_t critic_flags = 0;
  double actor_norm = 0.0;
  // Lyapunov filter diagnostics (ac-certified; zero otherwise).
  Vector6d u_actor = Vector6d::Zero();  ///< the actor's û before the filter
  std::uint32_t filter_flags = 0;       ///< controller/lyapunov_filter.h FilterFlag bits
  double critic_norm = 0.0;
  // The state the command is computed for. A controller that predicts across its actuator's
  // latency of d periods (lookahead_periods() = d > 0) acts on q̂(k+d) = q(k) + T Σ u_plant of
  // the d commands in flight, with ê = x_d(k+d) − f(q̂), Ĝ = x_d(k+d+1) − x_d(k+d); otherwise
  // these are q(k), e and G. The certified region is checked on them.
  Vector6d q_pred = Vector6d::Zero();
  Vector3d e_pred = Vector3d::Zero();
  Vector3d G_pred = Vector3d::Zero();
  /// The average joint speed expected over the period now starting (k to k+1): u_plant of the
  /// command written d periods ago (u_plant when d = 0; zero before the first d commands).
  /// The robot loop's actuator check differences the next measured step against T · this.
  Vector6d u_acting = Vector6d::Zero();
  /// True in the first d periods behind a latency: no command of this controller acts in the
  /// period now starting (the arm holds its state at rest), so no claim of its filter covers it.
  bool no_command_acting = false;
  /// True when the command acting in the period now starting found no decreasing command
  /// (its filter flags had kFilterInfeasible): no claim of the filter covers the period.
  bool acting_infeasible = false;
};

/// The reference d = lookahead_periods() periods ahead: x_d(k+d) and x_d(k+d+1).
struct ReferenceAhead {
  Vector3d x_d = Vector3d::Zero();
  Vector3d x_d_next = Vector3d::Zero();
};

/// The reference d periods ahead of step k: x_d((k+d) T) and x_d((k+d+1) T).
inline ReferenceAhead ReferenceAheadOf(const Trajectory& reference, int k, int d, double T) {
  return {reference.Position((k + d) * T), reference.Position((k + d + 1) * T)};
}

/// A kinematic controller: joint velocity command from the measured joints and the reference.
class KinematicController {
 public:
  KinematicController(const ur::UrModel& model, const CommonOptions& common,
                      FeedForward feedforward);
  virtual ~KinematicController() = default;

  /// Short name ("ac", "clik", "dls"; see controller/registry.h).
  virtual std::string_view name() const = 0;
  /// One control step at sample k with q(k), x_d(k), x_d(k+1), and, for a controller with
  /// lookahead_periods() = d > 0, the reference d periods ahead. Never throws, never allocates;
  /// on non-finite input or output, or a missing lookahead, it returns a zero command and an
  /// error status.
  StepStatus Step(int k, const Vector6d& q, const Vector3d& x_d, const Vector3d& x_d_next,
                  StepOutput* out, const ReferenceAhead* ahead = nullptr);
  /// d: the periods between a command written and the period it acts in that the controller
  /// predicts across (its actuator's latency; 0 for a controller that does not predict).
  virtual int lookahead_periods() const { return 0; }
  /// Back to the state at construction (weights, feed-forward).
  virtual void Reset();
  /// The arm was brought to rest by someone else (the robot loop braked it after its last
  /// command ran out during a gap): a controller that models its actuator forgets the commands
  /// in flight and the speed its ramp starts from, and continues from rest; what it learned is
  /// kept. No-op for a controller without such a model. Never allocates.
  virtual void ForgetMotion() {}

  // What a learning controller exposes of itself (nullptr / false for the baselines), so that
  // callers ask the interface instead of casting to a concrete type.
  /// The actor network û(e) (eq. 11), or nullptr for a controller without one.
  virtual const Network* actor_network() const { return nullptr; }
  /// The critic network λ̂(e) (eq. 10), or nullptr for a controller without a critic.
  virtual const Network* critic_network() const { return nullptr; }
  /// The critic update law with its Ξ (eq. 16) and rates, or nullptr without a critic.
  virtual const CriticLawOptions* critic_law() const { return nullptr; }
  /// The one-step Lyapunov filter the command passes through (ac-certified), or nullptr for a
  /// controller without one. A runtime monitor checks the filter's claim, not the critic's.
  virtual const LyapunovFilter* lyapunov_filter() const { return nullptr; }
  /// True for a controller whose actor and critic learn online: then actor_network(),
  /// critic_network() and critic_law() are not null and SetWeights() works.
  bool learns() const { return critic_network() != nullptr; }
  /// Replaces the actor and critic weights (e.g. with a sampled state); Reset() restores the
  /// initial ones. Throws std::invalid_argument for a controller that does not learn, or for
  /// networks whose hidden size h differs from the controller's.
  virtual void SetWeights(const Network& actor, const Network& critic);

  const ur::UrModel& model() const { return model_; }
  const CommonOptions& common() const { return common_; }
  const FeedForward& feedforward() const { return feedforward_; }

 protected:
  /// Fills out->u_raw (and any diagnostics) given the prepared out->x, e, G, J, u_d (and
  /// out->q_pred, e_pred, G_pred = q, e, G). ahead_ is the step's lookahead (null when none).
  virtual void ComputeCommand(int k, StepOutput* out) = 0;
  /// Called after limiting with the final command in out->u (learning happens here).
  virtual void AfterCommand(int /*k*/, StepOutput* /*out*/) {}
  /// The average joint speed over the period for the command u as sent (StepOutput::u_plant):
  /// u, unless the controller models its actuator. Called once per step, before AfterCommand.
  virtual Vector6d PlantSpeed(const Vector6d& u) { return u; }

  ur::UrModel model_;
  CommonOptions common_;
  FeedForward feedforward_;
  ur::Ur10Data data_;
  const ReferenceAhead* ahead_ = nullptr;  ///< valid during Step only
};

/// Applies the speed limit mode to u in place; returns the number of joints beyond the limit.
int ApplySpeedLimits(SpeedLimitMode mode, const Vector6d& qd_max, Vector6d* u);

}  // namespace lyapac::controller
