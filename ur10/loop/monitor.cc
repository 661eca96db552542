#include "ur10/loop/monitor.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace lyapac::ur10::loop {

std::string_view ToString(MonitorAction a) {
  switch (a) {
    case MonitorAction::kOff:
      return "off";
    case MonitorAction::kFallback:
      return "fallback";
    case MonitorAction::kStop:
      return "stop";
  }
  return "unknown";
}

MonitorAction MonitorActionFromString(std::string_view name) {
  for (MonitorAction a : {MonitorAction::kOff, MonitorAction::kFallback, MonitorAction::kStop}) {
    if (ToString(a) == name) return a;
  }
  throw std::invalid_argument("--monitor: expected off, fallback or stop, got '" +
                              std::string(name) + "'");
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
  return true;
}

void RuntimeMonitor::Reset(int grace_steps) {
  grace_left_ = std::max(grace_steps, 0);
  has_previous_ = false;
  increase_run_ = 0;
  residual_run_ = 0;
  bound_m_ = 0.0;
  last_delta_v_ = 0.0;
  last_residual_m_ = 0.0;
}

std::uint32_t RuntimeMonitor::Update(const Vector3d& e, const Vector3d& e_predicted_next) {
  std::uint32_t flags = 0;
  const double norm = e.norm();
  if (!has_previous_) {
    bound_m_ = options_.error_growth * std::max(norm, options_.uub_radius_m);
  } else {
    last_delta_v_ = V(e) - V(e_prev_);
    last_residual_m_ = (e - e_pred_prev_).norm();
    if (e_prev_.norm() > options_.uub_radius_m && last_delta_v_ >= 0.0) {
      flags |= kMonitorLyapunovIncrease;
      if (++increase_run_ >= options_.max_increase_steps) {
        flags |= kMonitorLyapunovTrip;
        trip_reason_ = "Lyapunov difference of the tracking error >= 0 outside the UUB radius";
      }
    } else {
      increase_run_ = 0;
    }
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
  if (norm > bound_m_) {
    flags |= kMonitorErrorBoundTrip;
    trip_reason_ = "tracking error above growth * max(|e(0)|, UUB radius)";
  }
  if (grace_left_ > 0) {
    // Grace after a switch: report, do not trip, and restart the history when it ends.
    flags &= ~kMonitorTripMask;
    if (--grace_left_ == 0) {
      has_previous_ = false;
      increase_run_ = 0;
      residual_run_ = 0;
      return flags;
    }
  }
  has_previous_ = true;
  e_prev_ = e;
  e_pred_prev_ = e_predicted_next;
  return flags;
}

}  // namespace lyapac::ur10::loop
