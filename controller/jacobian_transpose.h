#pragma once
/// The Jacobian-transpose controller u = u_d + K Jᵀ e (Wolovich and Elliott's transpose
/// Jacobian method, with the run's feed-forward u_d): no inverse of J, so nothing blows up at a
/// singularity, at the price of a direction that is not the error's. A baseline of the
/// kinematic-control literature, registered as "jt". Where T J u_d = G (u_d = J⁺G/T away from
/// singularities), the linear model (eq. 3) gives e(k+1) = (I − T K J Jᵀ) e(k), so ‖e‖ decreases
/// wherever Jᵀe ≠ 0 and 0 < T K λ_max(J Jᵀ) < 2.

#include <string>

#include "controller/controller.h"
#include "controller/options.h"

namespace lyapac::controller {

/// The scenario section `jt:`.
struct JacobianTransposeOptions {
  /// K [rad/(m²·s)]: u = u_d + K Jᵀ e (Jᵀ e in m²/rad). 20: paper-sim reaches 1 cm in 3.3 s
  /// (5: 15 s); T K λ_max(J Jᵀ) ≤ T K λ_J² = 0.094 with the UR10's λ_J = 1.53 m/rad at 2 ms.
  double gain = 20.0;
  /// K finite and ≥ 0 (named jt.gain).
  bool IsValid(std::string* why) const;
  void Visit(OptionsArchive* archive);
};

class JacobianTransposeController final : public KinematicController {
 public:
  /// Throws std::invalid_argument naming the field on invalid options.
  JacobianTransposeController(const ur::UrModel& model, const CommonOptions& common,
                              FeedForward feedforward, const JacobianTransposeOptions& options);
  std::string_view name() const override { return "jt"; }

 protected:
  void ComputeCommand(int k, StepOutput* out) override;

 private:
  JacobianTransposeOptions options_;
};

}  // namespace lyapac::controller
