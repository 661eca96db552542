#include "robot/monitor.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <utility>

#include "controller/lyapunov_filter.h"

namespace lyapac::robot {

std::string_view ToString(MonitorAction v) {
  return common::NameOf<MonitorAction>(kMonitorActionNames, v);
}

MonitorAction MonitorActionFromString(std::string_view name) {
  return common::ValueOf<MonitorAction>(kMonitorActionNames, name, "--monitor");
}

bool RuntimeMonitor::Options::IsValid(std::string* why) const {
  auto fail = [why](const std::string& m) {
    if (why) *why = m;
    return false;
  };
  if (!Q.allFinite() || !Q.isApprox(Q.transpose())) return fail("monitor.Q: expected symmetric");
  if (!(uub_radius_m >= 0.0)) return fail("monitor.uub_radius_m: expected >= 0");
  if (max_increase_steps < 1) return fail("monitor.max_increase_steps: expected >= 1");
  if (!(error_growth >= 1.0)) return fail("monitor.error_growth: expected >= 1");
  if (!(max_residual_m > 0.0)) return fail("monitor.max_residual_m: expected > 0");
  if (max_residual_steps < 0) return fail("monitor.max_residual_steps: expected >= 0");
  if (!std::isfinite(filter_radius_m)) return fail("monitor.filter_radius_m: expected finite");
  if (!(residual_bound_rad >= 0.0) || !std::isfinite(residual_bound_rad)) {
    return fail("monitor.residual_bound_rad: expected a finite value >= 0");
  }
  if (!std::isfinite(sample_time_s)) return fail("monitor.sample_time_s: expected finite");
  if (constants) {
    std::string w;
    if (!lyapunov::OnlineLyapunov::Check(*constants, Q, R, lyapunov, &w)) {
      return fail("monitor: " + w);
    }
  }
  return true;
}

RuntimeMonitor::RuntimeMonitor(const Options& options) : options_(options) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
  if (options_.constants) {
    lyapunov_.emplace(*options_.constants, options_.Q, options_.R, options_.lyapunov);
  }
}

const lyapunov::OnlineLyapunovSample& RuntimeMonitor::last_lyapunov() const {
  return lc_fed_ && lyapunov_ ? lyapunov_->last() : none_;
}

void RuntimeMonitor::Reset(int grace_steps) {
  grace_left_ = std::max(grace_steps, 0);
  has_previous_ = false;
  prev_filtered_ = false;
  increase_run_ = 0;
  residual_run_ = 0;
  ForgetExact();
  bound_m_ = 0.0;
  last_delta_v_ = 0.0;
  last_residual_m_ = 0.0;
  actuator_prev_ = false;
  off_schedule_run_ = 0;
}

std::uint32_t RuntimeMonitor::Update(const Vector3d& e, const Vector3d& e_predicted_next) {
  lc_fed_ = false;
  off_schedule_now_ = false;
  ForgetExact();
  return UpdateMeasured(e, e_predicted_next, 0, /*filtered=*/false, /*consecutive=*/true,
                        /*claimed=*/false);
}

std::uint32_t RuntimeMonitor::Update(int step, const Eigen::Ref<const Vector6d>& q,
                                     const controller::StepOutput& out, bool exact) {
  return Update(step, q, out, exact, /*filtered=*/false);
}

std::uint32_t RuntimeMonitor::Update(int step, const Eigen::Ref<const Vector6d>& q,
                                     const controller::StepOutput& out, bool exact, bool filtered) {
  lc_fed_ = false;
  std::uint32_t lc = 0;
  const char* lc_reason = nullptr;
  if (lyapunov_ && exact) {
    lc = UpdateExact(step, q, out, &lc_reason);
  } else {
    // Not the actor-critic (or no constants): the exact check does not apply this cycle.
    ForgetExact();
  }
  const char* region_reason = nullptr;
  const std::uint32_t region = filtered ? UpdateRegion(step, out, &region_reason) : 0;
  // Off the robot's schedule (the loop's timing evidence): like a gap, not differenced.
  off_schedule_now_ = filtered && step <= off_schedule_through_;
  const bool consecutive = (prev_step_ < 0 || step == prev_step_ + 1) && !off_schedule_now_;
  const std::uint32_t timing = filtered ? UpdateSchedule(step) : 0;
  const std::uint32_t actuator = timing | UpdateActuator(step, q, out, filtered, consecutive);
  prev_step_ = step;
  // Behind a latency the first d periods run no filtered command (the arm at rest): their ΔV is
  // no claim of the filter's, and it is checked against the UUB radius, as for a plain one.
  // ... nor does a period whose acting command had no decreasing one (the filter said so).
  const std::uint32_t flags =
      UpdateMeasured(out.e, out.e_next, lc | region | actuator, filtered, consecutive,
                     filtered && !out.no_command_acting && !out.acting_infeasible);
  // Several trips in one cycle: the exact check's reason first, then the region's, then the
  // actuator's.
  if (actuator & kMonitorActuatorTrip) trip_reason_ = actuator_reason_;
  if (region_reason && (flags & kMonitorRegionTrip)) trip_reason_ = region_reason;
  if (lc_reason && (flags & (kMonitorLcUubTrip | kMonitorLcBound21Trip))) trip_reason_ = lc_reason;
  return flags;
}

// The exact ΔL_c check (eq. 16, eq. 18) of cycle k−1, completed with the state of cycle k.
std::uint32_t RuntimeMonitor::UpdateExact(int step, const Eigen::Ref<const Vector6d>& q,
                                          const controller::StepOutput& out, const char** reason) {
  std::uint32_t lc = 0;
  lc_fed_ = true;
  const lyapunov::OnlineLyapunovSample& s = lyapunov_->Update(step, q, out);
  // Cycles without a difference (the first, a coalesced package) neither count nor reset.
  if (!(s.flags & lyapunov::kLcEvaluated)) return 0;
  if ((s.flags & lyapunov::kLcNotDecreasing) && (s.flags & lyapunov::kLcOutsideUub)) {
    lc |= kMonitorLcIncreaseOutsideUub;
    if (++lc_uub_run_ >= options_.max_increase_steps && options_.trip_lc_uub) {
      lc |= kMonitorLcUubTrip;
      *reason =
          "exact Lyapunov difference dL_c (eq. 16/18) >= 0 outside the UUB set (eq. 22) for "
          "max_increase_steps consecutive cycles";
    }
  } else {
    lc_uub_run_ = 0;
  }
  if (s.flags & lyapunov::kLcBound21Violated) {
    lc |= kMonitorLcAboveBound21;
    if (++lc_bound_run_ >= options_.max_increase_steps && options_.trip_lc_bound21) {
      lc |= kMonitorLcBound21Trip;
      if (!*reason) {
        *reason =
            "exact Lyapunov difference dL_c (eq. 18) above bound (eq. 21) for "
            "max_increase_steps consecutive cycles";
      }
    }
  } else {
    lc_bound_run_ = 0;
  }
  return lc;
}

namespace {

// Why the region check tripped, per condition (static strings).
const char* RegionReason(lyapunov::RegionStatus s) {
  switch (s) {
    case lyapunov::RegionStatus::kJointBox:
      return "state left the certified region: a joint outside the certificate's joint box";
    case lyapunov::RegionStatus::kUnprovedLeaf:
      return "state left the certified region: q in a leaf where sigma_min(J_pos) >= s is not "
             "proved";
    case lyapunov::RegionStatus::kBelowBarrier:
      return "state left the certified region: q in a leaf where h < h_min is proved (below the "
             "filter's singularity barrier)";
    case lyapunov::RegionStatus::kErrorMax:
      return "state left the certified region: |e| above the certificate's E";
    case lyapunov::RegionStatus::kReferenceStep:
      return "state left the certified region: |G| above the certificate's G_max";
    case lyapunov::RegionStatus::kInside:
      break;
  }
  return "";
}

}  // namespace

// The assumption of the filter's proof, on the measured step from k−1 to k: the residual
// q(k) − q(k−1) − T u_acting(k−1) within W (the command acting in that period; u_plant(k−1−d)
// behind a latency of d periods). Across a gap (a lost or coalesced package, bridged by the
// previous speedj) nothing is differenced.
std::uint32_t RuntimeMonitor::UpdateActuator(int step, const Eigen::Ref<const Vector6d>& q,
                                             const controller::StepOutput& out, bool filtered,
                                             bool consecutive) {
  std::uint32_t flags = 0;
  const double T = options_.sample_time_s;
  if (filtered && actuator_prev_ && consecutive && T > 0.0) {
    FilterCounts& n = filter_counts_;
    const Vector6d r = q - q_prev_ - T * u_prev_;
    // The residual as computed: q − q_prev − T u in doubles is off the true one by at most
    // 4 ε (|q| + |q_prev| + T |u|) per joint (three operations, each within ε of its result), so
    // a joint is outside W only when it exceeds W by more than that.
    constexpr double kEps = std::numeric_limits<double>::epsilon();
    const Vector6d rounding =
        4.0 * kEps * (q.cwiseAbs() + q_prev_.cwiseAbs() + T * u_prev_.cwiseAbs());
    const Vector6d excess = r.cwiseAbs() - rounding;
    ++n.residual_checked;
    n.max_residual_rad = std::max(n.max_residual_rad, r.cwiseAbs().maxCoeff());
    int joint = 0;
    if (excess.maxCoeff(&joint) > options_.residual_bound_rad) {
      ++n.residual_outside;
      if (ActuatorOutside(step, &flags)) {
        std::snprintf(actuator_reason_, sizeof actuator_reason_,
                      "actuator: joint %d moved %.3g rad off T u over the last period, outside "
                      "the certificate's residual bound W = %.3g rad",
                      joint + 1, r[joint], options_.residual_bound_rad);
      }
    }
  }
  // The rate box the residual bound rests on left no command that meets the decrease (the
  // certificate proves one within the speed limits, not within u(k−1) ± a_c T). From rest a
  // moving reference can outrun what a_c allows: the claim starts at the first feasible step
  // (reported); an infeasible step after it is outside the proof.
  FilterCounts& n = filter_counts_;
  const bool infeasible = filtered && (out.filter_flags & controller::kFilterInfeasible);
  if (filtered && !infeasible && !proof_started_) {
    proof_started_ = true;
    if (n.proof_start_step < 0) n.proof_start_step = step;
  }
  if (infeasible && !proof_started_) {
    ++n.infeasible_before_start;
  } else if (infeasible) {
    ++n.infeasible;
    // Off the schedule the period's claim is void anyway (the loop said so): counted only.
    if (!off_schedule_now_ && ActuatorOutside(step, &flags)) {
      std::snprintf(actuator_reason_, sizeof actuator_reason_,
                    "actuator: no command within the speed limits and the rate box u(k-1) +- "
                    "a_c T meets the filter's decrease at step %d",
                    step);
    }
  }
  actuator_prev_ = filtered;
  q_prev_ = q;
  // What the joints average over the period now starting: the command acting in it (the one
  // written d periods ago behind a latency), its ramp's average if the ramp is modelled.
  u_prev_ = out.u_acting;
  return flags;
}

void RuntimeMonitor::MarkOffSchedule(int through_step) {
  off_schedule_through_ = std::max(off_schedule_through_, through_step);
}

void RuntimeMonitor::RestartFromRest(int step) {
  FilterCounts& n = filter_counts_;
  ++n.restarts;
  MarkOffSchedule(step);
  actuator_prev_ = false;  // the command before the brake did not act as written
  proof_started_ = false;
}

// A filtered cycle off the robot's schedule: counted; too many in a row trip the actuator check.
std::uint32_t RuntimeMonitor::UpdateSchedule(int step) {
  if (!off_schedule_now_) {
    off_schedule_run_ = 0;
    return 0;
  }
  FilterCounts& n = filter_counts_;
  ++n.off_schedule;
  if (n.first_off_schedule_step < 0) n.first_off_schedule_step = step;
  std::uint32_t flags = 0;
  const int limit = options_.max_off_schedule_steps;
  if (++off_schedule_run_ > limit && limit > 0 && ActuatorOutside(step, &flags)) {
    std::snprintf(actuator_reason_, sizeof actuator_reason_,
                  "actuator: %d consecutive cycles off the robot's schedule (late commands, "
                  "stalls or restarts) up to step %d: the loop does not keep the period the "
                  "proof assumes",
                  off_schedule_run_, step);
  }
  return flags;
}

bool RuntimeMonitor::ActuatorOutside(int step, std::uint32_t* flags) {
  *flags |= kMonitorActuatorOutside;
  if (filter_counts_.first_actuator_step < 0) filter_counts_.first_actuator_step = step;
  if (!options_.trip_actuator) return false;
  *flags |= kMonitorActuatorTrip;
  return true;
}

std::uint32_t RuntimeMonitor::UpdateSpeedScaling(int step, double scaling) {
  if (scaling == 1.0) return 0;
  ++filter_counts_.speed_scaled;
  std::uint32_t flags = 0;
  if (ActuatorOutside(step, &flags)) {
    std::snprintf(actuator_reason_, sizeof actuator_reason_,
                  "actuator: the robot scales every speed by %.3g (speed slider, reduced or "
                  "safeguard mode); the certificate assumes 1",
                  scaling);
    trip_reason_ = actuator_reason_;
  }
  return flags;
}

// The certified region: the filter's claim holds only for states inside it, so a cycle outside
// trips at once (no consecutive-cycle tolerance).
std::uint32_t RuntimeMonitor::UpdateRegion(int step, const controller::StepOutput& out,
                                           const char** reason) {
  ++filter_counts_.cycles;
  last_region_ = lyapunov::RegionStatus::kInside;
  if (!options_.region) return 0;
  FilterCounts& n = filter_counts_;
  ++n.region_checked;
  // The state the filter acted on: behind a latency, the one it predicted (StepOutput::q_pred).
  const Vector6d qv = out.q_pred;
  last_region_ = options_.region->Check(qv, out.e_pred.norm(), out.G_pred.norm());
  if (last_region_ == lyapunov::RegionStatus::kInside) return 0;
  ++n.outside_region;
  switch (last_region_) {
    case lyapunov::RegionStatus::kJointBox:
      ++n.outside_joint_box;
      break;
    case lyapunov::RegionStatus::kUnprovedLeaf:
    case lyapunov::RegionStatus::kBelowBarrier:  // not a 'p' leaf either
      ++n.unproved_leaf;
      break;
    case lyapunov::RegionStatus::kErrorMax:
      ++n.error_above_max;
      break;
    case lyapunov::RegionStatus::kReferenceStep:
      ++n.reference_step_above_max;
      break;
    case lyapunov::RegionStatus::kInside:
      break;
  }
  if (n.first_outside_step < 0) {
    n.first_outside_step = step;
    n.first_outside = last_region_;
  }
  if (!options_.trip_region) return kMonitorOutsideRegion;
  *reason = RegionReason(last_region_);
  return kMonitorOutsideRegion | kMonitorRegionTrip;
}

void RuntimeMonitor::ForgetExact() {
  lc_uub_run_ = 0;
  lc_bound_run_ = 0;
  if (lyapunov_) lyapunov_->Reset();
}

double RuntimeMonitor::DeltaVRadius(bool filtered) const {
  return filtered && options_.filter_radius_m > 0.0 ? options_.filter_radius_m
                                                    : options_.uub_radius_m;
}

// ΔV(k−1) against the radius of the controller that was active at k−1 (the filter's radius for
// a filtered one), with the filtered controller's counters.
std::uint32_t RuntimeMonitor::CheckDeltaV(const Vector3d& e) {
  std::uint32_t flags = 0;
  last_delta_v_ = V(e) - V(e_prev_);
  const bool outside = e_prev_.norm() > DeltaVRadius(prev_filtered_);
  if (prev_filtered_) {
    ++filter_counts_.dv_evaluated;
    if (outside) {
      ++filter_counts_.dv_outside_radius;
      filter_counts_.max_dv_outside = std::max(filter_counts_.max_dv_outside, last_delta_v_);
      if (last_delta_v_ >= 0.0) ++filter_counts_.dv_nonnegative_outside;
    }
  }
  if (outside && last_delta_v_ >= 0.0) {
    flags |= kMonitorLyapunovIncrease;
    if (++increase_run_ >= options_.max_increase_steps && options_.trip_delta_v) {
      flags |= kMonitorLyapunovTrip;
      trip_reason_ =
          prev_filtered_
              ? "Lyapunov difference of the tracking error >= 0 outside the filter's radius r "
                "(the Lyapunov filter's claim)"
              : "Lyapunov difference of the tracking error >= 0 outside the UUB radius";
    }
  } else {
    increase_run_ = 0;
  }
  return flags;
}

std::uint32_t RuntimeMonitor::UpdateMeasured(const Vector3d& e, const Vector3d& e_predicted_next,
                                             std::uint32_t exact_flags, bool filtered,
                                             bool consecutive, bool claimed) {
  std::uint32_t flags = exact_flags;
  const double norm = e.norm();
  if (!has_previous_) {
    bound_m_ = options_.error_growth * std::max(norm, DeltaVRadius(filtered));
  } else if (!consecutive) {
    // A gap (coalesced or lost packages): the last command ran for more than one period, which
    // no one-step claim covers; or a cycle off the schedule (counted by UpdateSchedule). Not
    // differenced; the error bound below still applies.
    if (!off_schedule_now_) ++gap_cycles_;
  } else {
    flags |= CheckDeltaV(e);
    last_residual_m_ = (e - e_pred_prev_).norm();
    if (last_residual_m_ > options_.max_residual_m) {
      flags |= kMonitorResidual;
      ++residual_run_;
      if (options_.max_residual_steps > 0 && residual_run_ >= options_.max_residual_steps) {
        flags |= kMonitorResidualTrip;
        trip_reason_ = "plant residual |e(k+1) - predicted e(k+1)| above its bound";
      }
    } else {
      residual_run_ = 0;
    }
  }
  if (norm > bound_m_ && options_.trip_error_growth) {
    flags |= kMonitorErrorBoundTrip;
    trip_reason_ = "tracking error above growth * max(|e(0)|, radius)";
  }
  if (grace_left_ > 0) {
    // Grace after a switch: report, do not trip, and restart the history when it ends.
    flags &= ~kMonitorTripMask;
    if (--grace_left_ == 0) {
      has_previous_ = false;
      increase_run_ = 0;
      residual_run_ = 0;
      ForgetExact();
      return flags;
    }
  }
  has_previous_ = true;
  prev_filtered_ = claimed;
  e_prev_ = e;
  e_pred_prev_ = e_predicted_next;
  return flags;
}

namespace {
struct TripName {
  const char* name;
  bool RuntimeMonitor::Options::*field;
};
constexpr TripName kTrips[] = {{"lc-uub", &RuntimeMonitor::Options::trip_lc_uub},
                               {"lc-bound21", &RuntimeMonitor::Options::trip_lc_bound21},
                               {"dv", &RuntimeMonitor::Options::trip_delta_v},
                               {"growth", &RuntimeMonitor::Options::trip_error_growth},
                               {"region", &RuntimeMonitor::Options::trip_region},
                               {"actuator", &RuntimeMonitor::Options::trip_actuator}};
}  // namespace

void SetMonitorTrips(std::string_view list, RuntimeMonitor::Options* o) {
  for (const TripName& t : kTrips) o->*t.field = false;
  if (list == "none") return;
  std::size_t pos = 0;
  while (pos <= list.size()) {
    const std::size_t comma = std::min(list.find(',', pos), list.size());
    const std::string_view item = list.substr(pos, comma - pos);
    bool known = false;
    for (const TripName& t : kTrips) {
      if (item == t.name) {
        o->*t.field = true;
        known = true;
      }
    }
    if (!known) {
      throw std::invalid_argument(
          "--monitor-trips: expected a comma-separated list of lc-uub, lc-bound21, dv, growth, "
          "region, actuator (or none), got '" +
          std::string(item) + "' in '" + std::string(list) + "'");
    }
    pos = comma + 1;
  }
}

std::string MonitorTripsToString(const RuntimeMonitor::Options& o) {
  std::string s;
  for (const TripName& t : kTrips) {
    if (o.*t.field) s += (s.empty() ? "" : ",") + std::string(t.name);
  }
  return s.empty() ? "none" : s;
}

std::string_view DefaultMonitorTrips(const controller::KinematicController& primary) {
  return primary.lyapunov_filter() ? "dv,region,actuator,growth" : "lc-uub,dv,growth";
}

std::string MonitorFlagNames(std::uint32_t flags) {
  static constexpr std::pair<std::uint32_t, const char*> kNames[] = {
      {kMonitorLyapunovIncrease, "dv_increase"},
      {kMonitorLyapunovTrip, "dv_trip"},
      {kMonitorErrorBoundTrip, "growth_trip"},
      {kMonitorResidual, "residual"},
      {kMonitorResidualTrip, "residual_trip"},
      {kMonitorLcIncreaseOutsideUub, "lc_increase_outside_uub"},
      {kMonitorLcUubTrip, "lc_uub_trip"},
      {kMonitorLcAboveBound21, "lc_above_bound21"},
      {kMonitorLcBound21Trip, "lc_bound21_trip"},
      {kMonitorOutsideRegion, "outside_region"},
      {kMonitorRegionTrip, "region_trip"},
      {kMonitorActuatorOutside, "actuator_outside"},
      {kMonitorActuatorTrip, "actuator_trip"}};
  std::string s;
  for (const auto& [bit, name] : kNames) {
    if (flags & bit) s += (s.empty() ? "" : ",") + std::string(name);
  }
  return s;
}

}  // namespace lyapac::robot
