#pragma once
/// Building the ground-truth tracking problem for a scenario's pieces (model, T, Q, R, reference,
/// feed-forward rule, q(0), horizon) and scoring closed-loop runs with the same cost.
///
/// Feed-forward decision (see also tracking_problem.h). u_d(0..N−1) is a fixed sequence: the
/// scenario's rule evaluated once along the *IK reference joint path* q_r(k) — the joint path
/// that puts the tool exactly on x_d(k), found by damped-Newton IK from q(0) and continued
/// sample to sample (controller::FeedForward with kReferenceJoint). For the rules:
///   jacobian_pinv:     u_d(k) = J(q_r(k))⁺ G(k)/T
///   previous_jacobian: u_d(k) = J(q_r(k−1))⁺ G(k)/T  (J(q_r(0)) at k = 0)
///   reference_joint:   u_d(k) = (q_r(k+1) − q_r(k))/T
///   zero:              u_d(k) = 0
/// q_r is independent of every controller, it is the path a perfect tracker would follow, and
/// every controller is scored with this same ψ (ScoreRun), so the comparison is apples to
/// apples. A controller's own accumulated cost (ψ with the u_d it computed along its own
/// states) is a different number and is reported beside it, never mixed in.

#include <vector>

#include "controller/controller.h"
#include "controller/feedforward.h"
#include "controller/simulation.h"
#include "controller/spec.h"
#include "controller/trajectory.h"
#include "solvers/tracking_problem.h"
#include "ur/model.h"

namespace lyapac::solvers {

/// What the ground truth is built from.
struct GroundTruthSetup {
  ur::UrModel model;
  controller::CommonOptions common;  ///< T, Q, R, speed-limit mode, pinv tolerance
  controller::FeedForwardRule feedforward = controller::FeedForwardRule::kJacobianPinv;
  Vector6d q0 = Vector6d::Zero();
  /// N ≥ 1 steps.
  int horizon_steps = 1;
  /// Enforce the model's joint speed limits (the controllers clamp to them unless the
  /// scenario's speed_limit_mode is none).
  bool enforce_speed_limits = true;
  /// Enforce the model's joint position limits.
  bool enforce_position_limits = true;
  /// Terminal weight Q_f (zero: the cost is Σ_{k<N} ψ(k), what a simulation accumulates).
  Matrix3d Q_terminal = Matrix3d::Zero();
  /// Error deadline (TrackingProblemSpec::deadline_step, deadline_radius_m; 0: none).
  int deadline_step = 0;
  double deadline_radius_m = 0.0;
};

/// The ground truth of a run over N steps: its plant, feed-forward rule and q(0), the speed
/// limits enforced unless its speed_limit_mode is none, the position limits enforced, no
/// terminal weight. Callers change what their problem differs in (the start, the limits).
GroundTruthSetup MakeGroundTruthSetup(const controller::RunSpec& run, int horizon_steps);

/// The problem spec for a setup and reference; *reference_path (may be null) receives q_r(0..N).
/// Throws std::invalid_argument when the reference is unreachable (IK) or the spec is invalid.
TrackingProblemSpec MakeGroundTruthSpec(const GroundTruthSetup& setup,
                                        const controller::Trajectory& reference,
                                        std::vector<Vector6d>* reference_path = nullptr);

/// A closed-loop run's first N steps as a Trajectory (q(0..N), u(0..N−1)); q(N) = q(N−1) +
/// T u(N−1). Throws std::invalid_argument when the run has fewer than N steps.
Trajectory TrajectoryFromRun(const std::vector<controller::StepRecord>& steps, int N,
                             double sample_time_s);

}  // namespace lyapac::solvers
