#pragma once
/// Feed-forward joint velocity u_d(k) (eq. 9: u_d = g_d⁻¹ Δx_d). The paper leaves g_d
/// open; each reading below is a configuration choice and is reported. With kJacobianPinv,
/// G_d = T J J⁺ G = G away from singularities, so G − G_d = 0 and the Lyapunov critic law (eq. 28)
/// does not move the critic (docs/design.md "Caveat"); the verification layer shows this.

#include <string_view>
#include <vector>

#include "common/enum_names.h"
#include "controller/trajectory.h"
#include "ur/kinematics.h"
#include "ur/types.h"

namespace lyapac::controller {

enum class FeedForwardRule {
  kZero,              ///< u_d = 0 (G_d = 0)
  kJacobianPinv,      ///< u_d = J(q(k))⁺ G(k) / T (the paper's g_d = T J(k))
  kPreviousJacobian,  ///< u_d = J(q(k−1))⁺ G(k) / T (J(q(0)) at k = 0)
  kReferenceJoint,    ///< u_d = (q_d(k+1) − q_d(k)) / T along an IK reference joint path
};
/// The names of FeedForwardRule values (common/enum_names.h).
inline constexpr common::EnumName<FeedForwardRule> kFeedForwardRuleNames[] = {
    {FeedForwardRule::kZero, "zero"},
    {FeedForwardRule::kJacobianPinv, "jacobian_pinv"},
    {FeedForwardRule::kPreviousJacobian, "previous_jacobian"},
    {FeedForwardRule::kReferenceJoint, "reference_joint"},
};
std::string_view ToString(FeedForwardRule r);
FeedForwardRule FeedForwardRuleFromString(std::string_view name);

/// Computes u_d(k). Create once per run; Compute is allocation-free.
class FeedForward {
 public:
  /// For kReferenceJoint, the joint path is precomputed here for num_steps + 1 samples by
  /// damped Newton IK from q0 along the reference; throws std::invalid_argument when the IK
  /// cannot reach the reference to 1e-9 m (an unreachable target) at some sample.
  FeedForward(FeedForwardRule rule, const ur::UrModel& model, const Trajectory& reference,
              double sample_time_s, int num_steps, const Vector6d& q0, double pinv_rel_tol);

  /// u_d(k) from the Jacobian J(q(k)) and G(k). Call once per step, k = 0, 1, 2, ….
  void Compute(int k, const Matrix36d& J, const Vector3d& G, Vector6d* u_d);
  /// Restarts at k = 0.
  void Reset();

  FeedForwardRule rule() const { return rule_; }
  /// The IK reference joint path (kReferenceJoint only; empty otherwise).
  const std::vector<Vector6d>& reference_joint_path() const { return q_ref_; }

 private:
  FeedForwardRule rule_;
  double T_;
  double pinv_rel_tol_;
  bool has_previous_ = false;
  Matrix36d J_prev_ = Matrix36d::Zero();
  std::vector<Vector6d> q_ref_;
};

/// Damped-Newton IK for the position x_target from q_start (used by kReferenceJoint and
/// tests). Returns the final position error norm [m]; *q holds the solution.
double SolvePositionIk(const ur::UrModel& model, const Vector3d& x_target, const Vector6d& q_start,
                       int max_iterations, Vector6d* q);

}  // namespace lyapac::controller
