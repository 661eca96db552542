#pragma once
/// Runtime monitor of the verified controller on the robot. Each cycle it checks
///   - the verification layer's exact Lyapunov check, when design constants are given and the
///     active controller is the actor-critic: ΔL_c(k) of (eq. 16, eq. 18) on the measured
///     states, bound (eq. 21) at state k and the UUB set of (eq. 22), by lyapunov::OnlineLyapunov
///     (the definitions of verify::LyapunovEvaluator). Trips (a) when ΔL_c ≥ 0 outside the UUB set,
///     or (b) when ΔL_c exceeds (eq. 21), for max_increase_steps consecutive evaluated cycles;
///   - the one-step Lyapunov difference of the tracking error, ΔV(k) = V(e(k+1)) − V(e(k)) with
///     V(e) = ½ eᵀQe, measured on consecutive robot states: outside the UUB ball ‖e‖ > r it
///     must be negative; N consecutive non-negative differences outside the ball trip. This and
///     the two below need no critic, so they are what watches CLIK after a switch;
///   - a bound on ‖e‖: above growth · max(‖e(0)‖, r) trips (the error never grows past where it
///     started, up to a margin);
///   - the plant-model residual ‖e(k+1) − ê(k+1)‖, ê = e + G − T J u from (eq. 3): counted and
///     reported, and tripping only when enabled (acceleration ramps make it large for a few
///     cycles at start-up on a real arm).
/// Which checks trip is configurable (Options::trip_*); all are computed and flagged.
///
/// A controller with a one-step Lyapunov filter (ac-certified, controller/lyapunov_filter.h)
/// claims something else: V(e(k+1)) ≤ max((1 − α) V(e(k)), ½ b_f²) for the true plant, i.e.
/// ΔV < 0 outside the ball ‖e‖ ≥ r, on a certified region. While it is active (Update with
/// `filtered`) the ΔV check uses r = Options::filter_radius_m (the certificate's radius, or the
/// filter's ball radius) instead of the UUB radius, and with a certificate's region the state
/// (q, ‖e‖, ‖G‖) must stay inside it (lyapunov::CertifiedRegion): a cycle outside trips at once
/// (the claim is void there) and names the condition that failed. The paper's ΔL_c check is
/// still computed when it applies, and trips only when asked (DefaultMonitorTrips leaves it out
/// for a filtered controller).
/// Update() is allocation-free.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>

#include "common/enum_names.h"
#include "controller/controller.h"
#include "lyapunov/certificate.h"
#include "lyapunov/constants.h"
#include "lyapunov/online_lyapunov.h"
#include "ur/types.h"

namespace lyapac::robot {

/// What the loop does when the monitor trips.
enum class MonitorAction {
  kOff,       ///< checks are computed and logged, never acted on
  kFallback,  ///< switch to the fallback controller (CLIK); a second trip stops
  kStop,      ///< stop the arm and end the run
};
/// The names of MonitorAction values (common/enum_names.h).
inline constexpr common::EnumName<MonitorAction> kMonitorActionNames[] = {
    {MonitorAction::kOff, "off"},
    {MonitorAction::kFallback, "fallback"},
    {MonitorAction::kStop, "stop"},
};
std::string_view ToString(MonitorAction a);
/// "off", "fallback", "stop"; throws std::invalid_argument naming the value otherwise.
MonitorAction MonitorActionFromString(std::string_view name);

/// Bits of RuntimeMonitor::Update's result.
enum MonitorFlag : std::uint32_t {
  kMonitorLyapunovIncrease = 1u << 0,      ///< ΔV ≥ 0 outside the UUB ball this cycle
  kMonitorLyapunovTrip = 1u << 1,          ///< ... for max_increase_steps consecutive cycles
  kMonitorErrorBoundTrip = 1u << 2,        ///< ‖e‖ above the bound
  kMonitorResidual = 1u << 3,              ///< plant residual above max_residual_m this cycle
  kMonitorResidualTrip = 1u << 4,          ///< ... for max_residual_steps cycles (when enabled)
  kMonitorLcIncreaseOutsideUub = 1u << 5,  ///< exact ΔL_c ≥ 0 outside the UUB set (eq. 22)
  kMonitorLcUubTrip = 1u << 6,             ///< ... for max_increase_steps cycles (check a)
  kMonitorLcAboveBound21 = 1u << 7,        ///< exact ΔL_c above bound (eq. 21)
  kMonitorLcBound21Trip = 1u << 8,         ///< ... for max_increase_steps cycles (check b)
  kMonitorOutsideRegion = 1u << 9,         ///< the state is outside the certified region
  kMonitorRegionTrip = 1u << 10,           ///< ... and the region check trips
  kMonitorActuatorOutside = 1u << 11,      ///< the residual left W (or the speed was scaled)
  kMonitorActuatorTrip = 1u << 12,         ///< ... and the actuator check trips
};
/// Any trip bit.
inline constexpr std::uint32_t kMonitorTripMask =
    kMonitorLyapunovTrip | kMonitorErrorBoundTrip | kMonitorResidualTrip | kMonitorLcUubTrip |
    kMonitorLcBound21Trip | kMonitorRegionTrip | kMonitorActuatorTrip;
/// "lc_uub_trip,dv_trip,..." for the set bits (for logs; allocates).
std::string MonitorFlagNames(std::uint32_t flags);

/// The monitor. Create per run; Reset() when the active controller changes.
class RuntimeMonitor {
 public:
  struct Options {
    MonitorAction action = MonitorAction::kFallback;
    Matrix3d Q = Matrix3d::Identity();  ///< V(e) = ½ eᵀQe; the scenario's Q
    /// UUB radius r [m]: inside ‖e‖ <= r the difference may be positive (eq. 22 radius; the
    /// online monitor uses this configured value).
    double uub_radius_m = 0.02;
    /// Consecutive cycles with ΔV ≥ 0 outside the ball (and, for the exact check, evaluated
    /// cycles failing (a) or (b)) before a trip; > 1 tolerates one late or coalesced package.
    int max_increase_steps = 5;
    /// ‖e‖ may not exceed growth · max(‖e(0)‖, r).
    double error_growth = 1.25;
    /// Plant residual threshold [m] and consecutive cycles before a trip (0: never trips).
    double max_residual_m = 0.005;
    int max_residual_steps = 0;

    // ---- the exact Lyapunov check (off unless `constants` is set) ----
    /// Design constants of the verification layer (eq. 21, eq. 22) for the actor-critic at the
    /// robot period; their T, Ξ, ‖Q‖, ‖R‖ must be the controller's.
    std::optional<lyapunov::DesignConstants> constants;
    /// The controller's R (eq. 5), for D(k) = T² J(k) R⁻¹ of (eq. 21).
    Matrix6d R = Matrix6d::Identity();
    lyapunov::OnlineLyapunovOptions lyapunov;  ///< ΔJ estimate (default: the critic's)

    // ---- which checks trip (every check is computed and flagged either way) ----
    /// (a) exact ΔL_c ≥ 0 outside the UUB set: what (eq. 22) says cannot happen. Default on.
    bool trip_lc_uub = true;
    /// (b) exact ΔL_c above (eq. 21). Default off: as printed, (eq. 21)'s −2Γ‖R‖‖u_e‖² is twice
    /// what 2Γψ supplies (verify/lyapunov.h Bound21), and along the paper's own scenarios (eq. 21)
    /// fails at every state (trajectory check), so tripping on it would always switch the AC off.
    bool trip_lc_bound21 = false;
    bool trip_delta_v = true;       ///< ΔV ≥ 0 outside the ball. Default on.
    bool trip_error_growth = true;  ///< ‖e‖ above the growth bound. Default on.

    // ---- a controller with a Lyapunov filter (Update with `filtered`) ----
    /// r [m] of the ΔV check while a filtered controller is active: the certificate's radius_m
    /// when one is loaded, else the filter's ball radius. ≤ 0: uub_radius_m is used.
    double filter_radius_m = 0.0;
    /// The certified region of a loaded certificate (null: no region check).
    std::shared_ptr<const lyapunov::CertifiedRegion> region;
    bool trip_region = true;  ///< leaving the certified region. Default on.
    /// The assumption the filter's decrease rests on (lyapunov_filter.h "The actuator"): the
    /// joints move by T u(k) + w, |w_j| ≤ residual_bound_rad, for the command u(k) sent at k;
    /// a cycle with a larger measured residual q(k+1) − q(k) − T u(k) (consecutive robot steps,
    /// the filtered controller active at both) is outside the proof; the comparison allows only
    /// the floating-point rounding of the difference itself (4 ε (|q(k+1)| + |q(k)| + T |u(k)|)).
    double residual_bound_rad = 0.0;
    double sample_time_s = 0.0;  ///< T of the residual (the controller's); ≤ 0: not checked
    bool trip_actuator = true;   ///< a residual outside W, or a scaled speed. Default on.
    /// Consecutive filtered cycles whose one-step checks the loop marked off the robot's
    /// schedule (MarkOffSchedule: a command that may have missed its period, a restart from
    /// rest) before the actuator check trips: a loop that cannot keep the robot's period is
    /// outside the proof however its steps look. 0: never trips. 50 is 0.1 s at 500 Hz, 0.4 s
    /// at 125 Hz, several times the window one late command or one restart marks.
    int max_off_schedule_steps = 50;
    bool IsValid(std::string* why) const;
  };

  /// Counters of the filtered controller's checks over a run (Reset keeps them).
  struct FilterCounts {
    long cycles = 0;                    ///< Updates with `filtered`
    long dv_evaluated = 0;              ///< ΔV measured (the previous cycle also filtered)
    long dv_outside_radius = 0;         ///< ... with ‖e(k)‖ > r
    long dv_nonnegative_outside = 0;    ///< ... and ΔV ≥ 0
    double max_dv_outside = -1e300;     ///< largest ΔV with ‖e(k)‖ > r
    long region_checked = 0;            ///< cycles checked against the region
    long outside_region = 0;            ///< ... outside it, any reason
    long outside_joint_box = 0;         ///< ... a branched joint outside the joint box
    long unproved_leaf = 0;             ///< ... in a leaf not proved (or below the barrier)
    long error_above_max = 0;           ///< ... ‖e‖ > E
    long reference_step_above_max = 0;  ///< ... ‖G‖ > G_max
    int first_outside_step = -1;        ///< the first cycle outside (−1: none)
    lyapunov::RegionStatus first_outside = lyapunov::RegionStatus::kInside;
    // The actuator assumption (residual within W, unscaled speeds).
    long residual_checked = 0;      ///< measured steps differenced against T u
    long residual_outside = 0;      ///< ... with a residual outside W
    double max_residual_rad = 0.0;  ///< the largest measured |residual_j|
    long speed_scaled = 0;          ///< cycles with the robot's speed scaling ≠ 1
    /// Cycles after proof_start_step with no decreasing command (those off the schedule, see
    /// MarkOffSchedule, are counted and do not trip).
    long infeasible = 0;
    long infeasible_before_start = 0;  ///< ... before it or a restart's first (from rest; no trip)
    int proof_start_step = -1;  ///< the first filtered cycle with a decreasing command (−1: none)
    int first_actuator_step = -1;  ///< the first cycle outside the assumption (−1: none)
    // The timing the proof assumes (one command per robot period, acting in its period).
    long off_schedule = 0;  ///< filtered cycles whose residual and ΔV were not evaluated
    long restarts = 0;      ///< restarts from rest (RestartFromRest)
    int first_off_schedule_step = -1;  ///< the first such cycle (−1: none)
  };

  /// Throws std::invalid_argument (naming the field) on options that IsValid rejects.
  explicit RuntimeMonitor(const Options& options);

  /// Feeds the measured error e(k) and the prediction ê(k+1) of (eq. 3) made this cycle: the
  /// measured checks only. Returns MonitorFlag bits for cycle k (ΔV(k−1) becomes known now).
  std::uint32_t Update(const Vector3d& e, const Vector3d& e_predicted_next);
  /// Feeds cycle `step` of the active controller: the measured q(k) and its output. With
  /// `exact` (the active controller is the actor-critic the constants belong to) and constants
  /// given, ΔL_c(k−1) is also evaluated (last_lyapunov()). Returns MonitorFlag bits.
  std::uint32_t Update(int step, const Eigen::Ref<const Vector6d>& q,
                       const controller::StepOutput& out, bool exact);
  /// As above; with `filtered` (the active controller has a Lyapunov filter) the ΔV check uses
  /// filter_radius_m and the region check runs (with a region).
  std::uint32_t Update(int step, const Eigen::Ref<const Vector6d>& q,
                       const controller::StepOutput& out, bool exact, bool filtered);
  /// Forgets the history (after a controller switch); the error bound restarts from ‖e‖ next.
  /// For `grace_steps` updates nothing trips (the flags are still computed): the arm needs
  /// time to brake the previous controller's motion before the new one can reduce V.
  void Reset(int grace_steps = 0);

  double last_delta_v() const { return last_delta_v_; }
  double last_residual_m() const { return last_residual_m_; }
  double error_bound_m() const { return bound_m_; }
  /// The exact check's sample of the last Update (flags 0 when nothing was evaluated).
  const lyapunov::OnlineLyapunovSample& last_lyapunov() const;
  /// The exact check's counters; nullptr when no constants were given.
  const lyapunov::OnlineLyapunovCounts* lyapunov_counts() const {
    return lyapunov_ ? &lyapunov_->counts() : nullptr;
  }
  /// Why the last trip happened (a static string). When several checks trip in one cycle the
  /// exact check's reason is kept (it is the verification layer's own claim).
  const char* trip_reason() const { return trip_reason_; }
  /// Updates whose robot step was not the previous one's + 1 (a coalesced or lost package): the
  /// one-step checks (ΔV, the plant residual) are not evaluated across the gap, which the
  /// previous speedj bridged for more than one period; they neither count nor reset.
  long gap_cycles() const { return gap_cycles_; }
  /// The filtered controller's counters (zero when none was active).
  const FilterCounts& filter_counts() const { return filter_counts_; }
  /// The robot scaled every speed by `scaling` (RTDE speed_scaling; the filter's proof assumes 1):
  /// flags kMonitorActuatorOutside and, with trip_actuator, trips. Returns the flags.
  std::uint32_t UpdateSpeedScaling(int step, double scaling);
  /// The loop's timing evidence: a command it wrote may have reached the robot after the tick
  /// that should have started it (its package arrived late, the host stalled), or the loop
  /// braked the arm to restart from rest. Filtered cycles with step ≤ through_step are off
  /// the schedule the proof assumes: their one-step checks (the residual against W, ΔV) are
  /// not evaluated, neither counted nor reset, and counted in FilterCounts::off_schedule; the
  /// region and the error bound are still checked. More than max_off_schedule_steps such
  /// cycles in a row trip the actuator check. Allocation-free.
  void MarkOffSchedule(int through_step);
  /// The loop brought the arm to rest after its last command ran out in a gap, and the filtered
  /// controller continues from rest (KinematicController::ForgetMotion) at `step`: the residual
  /// of the command before the brake is void, and the claim restarts at the next step with a
  /// decreasing command (infeasible steps before it count as before the start, as from rest at
  /// the start of the run). Allocation-free.
  void RestartFromRest(int step);
  /// Where the last filtered, region-checked Update's state was (kInside otherwise).
  lyapunov::RegionStatus last_region() const { return last_region_; }
  const Options& options() const { return options_; }

 private:
  double V(const Vector3d& e) const { return 0.5 * e.dot(options_.Q * e); }
  /// The exact check's history: its run counters and the evaluator's previous cycle.
  void ForgetExact();
  std::uint32_t UpdateExact(int step, const Eigen::Ref<const Vector6d>& q,
                            const controller::StepOutput& out, const char** reason);
  std::uint32_t UpdateRegion(int step, const controller::StepOutput& out, const char** reason);
  std::uint32_t UpdateActuator(int step, const Eigen::Ref<const Vector6d>& q,
                               const controller::StepOutput& out, bool filtered, bool consecutive);
  std::uint32_t UpdateSchedule(int step);
  // Flags a cycle outside the actuator assumption; true when it trips (the caller says why).
  bool ActuatorOutside(int step, std::uint32_t* flags);
  // claimed: the ΔV of the period now starting is the filter's claim (a filtered command acts).
  std::uint32_t UpdateMeasured(const Vector3d& e, const Vector3d& e_predicted_next,
                               std::uint32_t exact_flags, bool filtered, bool consecutive,
                               bool claimed);
  std::uint32_t CheckDeltaV(const Vector3d& e);
  double DeltaVRadius(bool filtered) const;

  Options options_;
  std::optional<lyapunov::OnlineLyapunov> lyapunov_;
  lyapunov::OnlineLyapunovSample none_;
  bool lc_fed_ = false;  // the last Update evaluated the exact check
  bool has_previous_ = false;
  Vector3d e_prev_ = Vector3d::Zero();
  Vector3d e_pred_prev_ = Vector3d::Zero();
  int increase_run_ = 0;
  int residual_run_ = 0;
  int lc_uub_run_ = 0;
  int lc_bound_run_ = 0;
  int grace_left_ = 0;
  double bound_m_ = 0.0;
  double last_delta_v_ = 0.0;
  double last_residual_m_ = 0.0;
  const char* trip_reason_ = "";
  bool prev_filtered_ = false;  // the previous cycle's controller was a filtered one
  int prev_step_ = -1;          // the previous Update's robot step (-1: none, or step-less)
  long gap_cycles_ = 0;         // Updates after a gap in the robot's steps (not differenced)
  FilterCounts filter_counts_;
  lyapunov::RegionStatus last_region_ = lyapunov::RegionStatus::kInside;
  // The actuator check: the previous cycle's q and command, and what it found.
  bool actuator_prev_ = false;  // the previous cycle was filtered and its command is known
  Vector6d q_prev_ = Vector6d::Zero(), u_prev_ = Vector6d::Zero();
  char actuator_reason_[192] = {};  // formatted in place (allocation-free)
  // The timing: cycles through this step are off the schedule (MarkOffSchedule).
  int off_schedule_through_ = -1;
  int off_schedule_run_ = 0;
  bool off_schedule_now_ = false;  // this Update's cycle is off the schedule
  bool proof_started_ = false;     // a decreasing command since the start or the last restart
};

/// Parses a --monitor-trips list, e.g. "lc-uub,dv,growth" (names: lc-uub, lc-bound21, dv,
/// growth, region; "none" for no trips), into o->trip_*. Throws std::invalid_argument naming the
/// unknown entry.
void SetMonitorTrips(std::string_view list, RuntimeMonitor::Options* o);
/// The names of the checks that trip, comma-separated (the inverse of SetMonitorTrips).
std::string MonitorTripsToString(const RuntimeMonitor::Options& o);
/// The default --monitor-trips for a primary controller: "dv,region,growth" when it has a
/// Lyapunov filter (its claim is ΔV, on the certified region; the paper's ΔL_c is logged only),
/// else "lc-uub,dv,growth".
std::string_view DefaultMonitorTrips(const controller::KinematicController& primary);

}  // namespace lyapac::robot
