#pragma once
/// Runtime monitor of the verified controller on the robot. The verification layer's full
/// Lyapunov check (L_c, ΔL_c of eq. 16/18 with the true critic update, bound 21, radii 22) is
/// not available online; what is computable each cycle from measurements is checked here:
///   - the one-step Lyapunov difference of the tracking error, ΔV(k) = V(e(k+1)) − V(e(k)) with
///     V(e) = ½ eᵀQe, measured on consecutive robot states: outside the UUB ball ‖e‖ > r it
///     must be negative; N consecutive non-negative differences outside the ball trip;
///   - a bound on ‖e‖: above growth · max(‖e(0)‖, r) trips (the error never grows past where it
///     started, up to a margin);
///   - the plant-model residual ‖e(k+1) − ê(k+1)‖, ê from eq. 3 (e + G − T J u): counted and
///     reported, and tripping only when enabled (acceleration ramps make it large for a few
///     cycles at start-up on a real arm).
/// Update() is allocation-free.

#include <cstdint>
#include <string>
#include <string_view>

#include "ur10/types.h"

namespace lyapac::ur10::loop {

/// What the loop does when the monitor trips.
enum class MonitorAction {
  kOff,       ///< checks are computed and logged, never acted on
  kFallback,  ///< switch to the fallback controller (CLIK); a second trip stops
  kStop,      ///< stop the arm and end the run
};
std::string_view ToString(MonitorAction a);
/// "off", "fallback", "stop"; throws std::invalid_argument naming the value otherwise.
MonitorAction MonitorActionFromString(std::string_view name);

/// Bits of RuntimeMonitor::Update's result.
enum MonitorFlag : std::uint32_t {
  kMonitorLyapunovIncrease = 1u << 0,  ///< ΔV ≥ 0 outside the UUB ball this cycle
  kMonitorLyapunovTrip = 1u << 1,      ///< ... for max_increase_steps consecutive cycles
  kMonitorErrorBoundTrip = 1u << 2,    ///< ‖e‖ above the bound
  kMonitorResidual = 1u << 3,          ///< plant residual above max_residual_m this cycle
  kMonitorResidualTrip = 1u << 4,      ///< ... for max_residual_steps cycles (when enabled)
};
/// Any trip bit.
inline constexpr std::uint32_t kMonitorTripMask =
    kMonitorLyapunovTrip | kMonitorErrorBoundTrip | kMonitorResidualTrip;

/// The monitor. Create per run; Reset() when the active controller changes.
class RuntimeMonitor {
 public:
  struct Options {
    MonitorAction action = MonitorAction::kFallback;
    Matrix3d Q = Matrix3d::Identity();  ///< V(e) = ½ eᵀQe; the scenario's Q
    /// UUB radius r [m]: inside ‖e‖ <= r the difference may be positive (eq. 22 radius; the
    /// online monitor uses this configured value).
    double uub_radius_m = 0.02;
    /// Consecutive cycles with ΔV ≥ 0 outside the ball before a trip; > 1 tolerates one
    /// late or coalesced package.
    int max_increase_steps = 5;
    /// ‖e‖ may not exceed growth · max(‖e(0)‖, r).
    double error_growth = 1.25;
    /// Plant residual threshold [m] and consecutive cycles before a trip (0: never trips).
    double max_residual_m = 0.005;
    int max_residual_steps = 0;
    bool IsValid(std::string* why) const;
  };

  explicit RuntimeMonitor(const Options& options) : options_(options) {}

  /// Feeds the measured error e(k) and the eq. 3 prediction ê(k+1) made this cycle. Returns
  /// MonitorFlag bits for cycle k (the difference ΔV(k−1) becomes known now).
  std::uint32_t Update(const Vector3d& e, const Vector3d& e_predicted_next);
  /// Forgets the history (after a controller switch); the error bound restarts from ‖e‖ next.
  /// For `grace_steps` updates nothing trips (the flags are still computed): the arm needs
  /// time to brake the previous controller's motion before the new one can reduce V.
  void Reset(int grace_steps = 0);

  double last_delta_v() const { return last_delta_v_; }
  double last_residual_m() const { return last_residual_m_; }
  double error_bound_m() const { return bound_m_; }
  /// Why the last trip happened (a static string).
  const char* trip_reason() const { return trip_reason_; }
  const Options& options() const { return options_; }

 private:
  double V(const Vector3d& e) const { return 0.5 * e.dot(options_.Q * e); }

  Options options_;
  bool has_previous_ = false;
  Vector3d e_prev_ = Vector3d::Zero();
  Vector3d e_pred_prev_ = Vector3d::Zero();
  int increase_run_ = 0;
  int residual_run_ = 0;
  int grace_left_ = 0;
  double bound_m_ = 0.0;
  double last_delta_v_ = 0.0;
  double last_residual_m_ = 0.0;
  const char* trip_reason_ = "";
};

}  // namespace lyapac::ur10::loop
