#pragma once
/// What a UR controller does between a joint-speed command written and the joints measured one
/// period later: the actuator model that ur-sim simulates, offline `simulate` runs through, the
/// verified controller's filter and certificate bound (docs/design.md "The verified controller
/// on an arm"), and the robot loop's monitor checks. One model, four users.
///
/// Per period [t_k, t_k + T_k] a command u_sent (the URScript line's numbers, command_quantum
/// apart) acts as follows:
///   1. latency: the command active in period k is the one written latency_periods earlier;
///   2. speed scaling: the target is speed_scaling · u (the speed slider, reduced mode);
///   3. speedj's ramp: the commanded speed c moves toward the target at accel_rad_s2 (all joints
///      reach it together, scaled to the largest change, as UR's speedj; 0: at once);
///   4. tracking: the actual speed v follows c with the time constant time_constant_s
///      (v̇ = (c − v)/τ; 0: v = c);
///   5. the joints move by ∫v over the period, plus a bounded position noise (uniform in
///      ±noise_rad per joint), over a period of length T (1 + jitter_fraction · U[−1, 1]).
/// The presets are `exact` (nothing of it: q(k+1) = q(k) + T u(k), the paper's plant), `ideal`
/// (a perfect arm behind the URScript wire: the sent decimals, speedj's ramp), `ur-cb3` and
/// `ur-e-series` (README "Actuator presets" gives each value's source, or says it is assumed).

#include <cstdint>
#include <random>
#include <span>
#include <string>
#include <string_view>

#include "ur/types.h"

namespace lyapac::ur {

/// The actuator's parameters (SI units).
struct ActuatorModel {
  std::string name = "exact";
  /// Grid of the speeds the robot receives [rad/s]: URScript lines carry 6 decimals, so 1e-6;
  /// 0: the command is executed as computed.
  double command_quantum_rad_s = 0.0;
  /// speedj's acceleration a [rad/s²] (the loop's --speedj-accel); 0: the speed changes at once.
  double accel_rad_s2 = 0.0;
  int latency_periods = 0;       ///< d ≥ 0: the command written at k acts in period k + d
  double time_constant_s = 0.0;  ///< τ ≥ 0 of the actual speed's first-order tracking
  double noise_rad = 0.0;        ///< bound of the per-joint position noise per period [rad]
  double jitter_fraction = 0.0;  ///< j ∈ [0, 0.5): period lengths T (1 ± j)
  double speed_scaling = 1.0;    ///< s ∈ (0, 1]: the fraction every speed is scaled by
  /// Checks the ranges above; *why names the field (plant.actuator.<field>).
  bool IsValid(std::string* why) const;
};

/// The names of the presets, in listing order: exact, ideal, ur-cb3, ur-e-series.
std::span<const std::string_view> ActuatorPresetNames();
/// The preset `name` (latency in periods of the robot's rate, the ramp at the loop's default
/// speedj acceleration). Throws std::invalid_argument "plant.actuator: expected 'exact',
/// 'ideal', 'ur-cb3' or 'ur-e-series', got '…'".
ActuatorModel ActuatorPreset(std::string_view name);

/// The speed the robot executes for u: the nearest multiple of the quantum, moved toward zero
/// when that would exceed |limit| (so the executed speed never exceeds the limit). quantum = 0:
/// u itself. Allocation-free.
double QuantizeSpeed(double u, double quantum, double limit);

/// speedj's ramp over one period T from the commanded speed u_prev toward u at a (all joints
/// together, scaled to the largest change m = ‖u − u_prev‖∞, reaching u after τ = m/a): the
/// average joint speed over the period, u − (u − u_prev) τ/(2T) when τ ≤ T. Requires m ≤ aT
/// (the ramp finishes in the period); a = 0: u. Allocation-free.
Vector6d AverageSpeedOfRamp(const Vector6d& u_prev, const Vector6d& u, double a, double T);

/// The inverse: the command u whose ramp from u_prev averages v over the period. With η = v −
/// u_prev, n = ‖η‖∞ ≤ aT/2, the largest change is m = aT (1 − √(1 − 2n/(aT))) ≤ aT and
/// u = u_prev + η / (1 − m/(2aT)). False (and *u untouched) when n > aT/2. Allocation-free.
bool CommandForAverageSpeed(const Vector6d& u_prev, const Vector6d& v, double a, double T,
                            Vector6d* u);

/// How far the command u can lie beyond the average speed v it realises, per joint, when v
/// moves at most rho from u_prev (ρ ≤ aT/2): |u_j − v_j| ≤ ρ f(ρ), f = (m/(2aT))/(1 − m/(2aT)),
/// m = aT (1 − √(1 − 2ρ/(aT))). A filter that keeps |v_j| ≤ q̇_max,j − ρ f(ρ) sends commands
/// within the limits.
double RampSpeedMargin(double rho, double a, double T);

/// The actuator as a simulation: the arm's joint positions and speeds, one period at a time.
/// Deterministic for its seed (the noise and the jitter draw from it). Allocation-free.
class ActuatorSim {
 public:
  /// T > 0 is the nominal period; q0 the start. The model must be valid (throws otherwise).
  ActuatorSim(const ActuatorModel& model, double sample_time_s, const Vector6d& q0,
              std::uint64_t seed);

  /// Writes the command of period k (as sent: already quantised by the caller, or by
  /// QuantizeSpeed) and integrates one period. Returns q(k + 1).
  const Vector6d& Step(const Vector6d& u_sent);

  const Vector6d& q() const { return q_; }
  /// The actual joint speeds at the end of the last period (RTDE actual_qd).
  const Vector6d& actual_speed() const { return v_; }
  /// The commanded (ramped) speeds at the end of the last period (RTDE target_qd).
  const Vector6d& target_speed() const { return c_; }
  /// The length of the last period [s].
  double last_period_s() const { return last_period_s_; }
  const ActuatorModel& model() const { return model_; }

  /// Changes the speed scaling mid-run (the slider moved, reduced mode entered).
  void set_speed_scaling(double s) { model_.speed_scaling = s; }

 private:
  static constexpr int kMaxLatency = 16;
  void Integrate(const Vector6d& target, double h, Vector6d* displacement);

  ActuatorModel model_;
  double T_;
  Vector6d q_, v_, c_;
  Vector6d pending_[kMaxLatency];  // ring of the commands in flight
  int head_ = 0;
  double last_period_s_ = 0.0;
  std::mt19937_64 rng_;
};

/// Per-joint displacement of one period under the ramp and the tracking from (c0, v0) toward the
/// target over h seconds; *c1, *v1 receive the end speeds. Exact piecewise integration (linear
/// ramp, then constant target; first-order response to each piece).
void IntegrateActuatorPeriod(double accel_rad_s2, double time_constant_s, const Vector6d& c0,
                             const Vector6d& v0, const Vector6d& target, double h, Vector6d* c1,
                             Vector6d* v1, Vector6d* displacement);

}  // namespace lyapac::ur
