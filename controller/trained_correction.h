#pragma once
/// The trained correction of `ac-certified` (issue 29, docs/design.md "Learning toward the
/// optimum"): a joint-speed term c(e, q, t) = g(‖e‖) A φ(e, q, t) added to the actor's input,
/// fitted by `lyapac train` (verify/train.h) to the ground truth's optimal command (eq. 12) with
/// the optimum's co-state as the critic.
///
/// Departure from the paper (eq. 10, eq. 11): the paper's actor and critic see e only; the
/// optimal co-state and command also depend on the joint configuration q (the arm's null space
/// and IK branch) and on the reference's phase ωt + φ, so φ has them as inputs:
///   φ = (1, e, ‖e‖ e, s, e ⊗ s) ∈ R⁵⁵,  s = (sin q₁..q₅, cos q₁..q₅, sin(ωt + φ), cos(ωt + φ))
/// (q₆ does not move the tool point). The gate g = clip((‖e‖ − e_lo)/(e_hi − e_lo), 0, 1) switches
/// the correction off near the reference (‖e‖ ≤ e_lo), where the prior alone tracks: the
/// correction acts in the transient, where the optimum's cost is, and cannot push a converged run
/// around the filter's ball. Whatever c is, the command the arm gets is the Lyapunov filter's
/// (controller/lyapunov_filter.h), so the certificate does not depend on A.

#include <Eigen/Core>
#include <cstdint>
#include <string>

#include "controller/trajectory.h"
#include "ur/types.h"

namespace lyapac::controller {

inline constexpr int kCorrectionFeatures = 55;
using CorrectionFeatureVector = Eigen::Matrix<double, kCorrectionFeatures, 1>;
using CorrectionWeights = Eigen::Matrix<double, 6, kCorrectionFeatures>;

/// What the weights were trained on and how (weights.json's "provenance"); recorded, and the
/// plant and reference fields checked against the run that loads them.
struct CorrectionProvenance {
  std::string model;               ///< robot model the weights were trained for
  double sample_time_s = 0.0;      ///< T of the training scenario
  std::string scenario_name;       ///< the training scenario's name
  std::string scenario_hash;       ///< FNV-1a 64 of its resolved YAML (weights key cleared)
  std::uint64_t seed = 0;          ///< seed of the perturbed states and the multi-start
  std::string git_revision;        ///< the lyapac that trained them
  double optimum_cost = 0.0;       ///< the best-known optimum the labels came from
  double optimum_horizon_s = 0.0;  ///< its horizon H
  std::string settings;            ///< the training options, as JSON text
  /// The prior the correction was fitted on top of (ac_certified.feedback_gain_1_s,
  /// nullspace_sigma_gain, prior_speed_fraction): the correction is target − prior, so a run with
  /// another prior would add it to the wrong base.
  double prior_feedback_gain_1_s = 0.0;
  double prior_nullspace_sigma_gain = 0.0;
  double prior_speed_fraction = 0.0;
  /// The problem the labels came from: the cost weights (eq. 5), the feed-forward rule (the
  /// prior's u_d) and the reference (TrainingReference). A run with another is refused.
  Matrix3d Q = Matrix3d::Zero();
  Matrix6d R = Matrix6d::Zero();
  std::string feedforward;
  std::string reference;
};

struct TrainedCorrection {
  /// g's ramp [m]: 0 ≤ e_lo < e_hi.
  double gate_low_m = 0.002;
  double gate_high_m = 0.01;
  /// The reference's phase ωt + φ in s: ω [rad/s] and φ [rad] of the training scenario.
  double phase_rate_rad_s = 0.0;
  double phase_offset_rad = 0.0;
  CorrectionWeights A = CorrectionWeights::Zero();
  CorrectionProvenance provenance;
  /// The file it was read from (empty when built in memory).
  std::string source;

  /// False with *why = "weights.<field>: expected …" on a non-finite entry or a bad gate.
  bool IsValid(std::string* why) const;
};

/// The reference's fields of its type, as text ("ellipse center=[…] …", numbers with 17 digits):
/// what weights.json records and a loading run must match.
std::string TrainingReference(const TrajectoryOptions& reference);

/// φ(e, q, t) of the file comment (ungated), for the phase ωt + φ of `c`. Allocation-free.
void CorrectionFeatures(const TrainedCorrection& c, const Vector3d& e, const Vector6d& q,
                        double t_s, CorrectionFeatureVector* phi);
/// g(‖e‖) of the file comment.
double CorrectionGate(const TrainedCorrection& c, double error_norm_m);
/// c(e, q, t) = g(‖e‖) A φ(e, q, t) [rad/s]: zero (without evaluating φ) where the gate is 0.
Vector6d EvaluateCorrection(const TrainedCorrection& c, const Vector3d& e, const Vector6d& q,
                            double t_s);

}  // namespace lyapac::controller
