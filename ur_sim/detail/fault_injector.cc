#include "ur_sim/detail/fault_injector.h"

#include <chrono>
#include <string>

namespace lyapac::ur_sim::detail {

FaultInjector::FaultInjector(SimClock* clock, Plant* plant, RtdeServer* rtde,
                             std::span<Server* const> servers)
    : clock_(clock),
      plant_(plant),
      rtde_(rtde),
      servers_(servers.begin(), servers.end()),
      fired_(clock->options().faults.size(), false) {}

bool FaultInjector::TakeLoss() {
  bool lose = lose_remaining_ > 0;
  if (lose) --lose_remaining_;
  return lose;
}

bool FaultInjector::Holding() const { return hold_until_ && SteadyClock::now() < *hold_until_; }

bool FaultInjector::HoldExpired() const {
  return hold_until_ && SteadyClock::now() >= *hold_until_;
}

bool FaultInjector::Fire() {
  double t = clock_->FaultTime();
  if (t < 0.0) return false;
  bool state_changed = false;
  EndExpiredWindows(t);
  const std::vector<Fault>& faults = clock_->options().faults;
  for (std::size_t i = 0; i < faults.size(); ++i) {
    if (fired_[i] || t < faults[i].at_s) continue;
    fired_[i] = true;
    const Fault& f = faults[i];
    clock_->Log("event fault " + ToString(f));
    clock_->Locked([&f](Record& r) { r.stats.faults_fired.push_back(ToString(f)); });
    Apply(f);
    state_changed |= f.kind == FaultKind::kProgramStop || f.kind == FaultKind::kSlider ||
                     f.kind == FaultKind::kReduced;
  }
  return state_changed;
}

void FaultInjector::EndExpiredWindows(double t) {
  if (stale_ && stale_until_ > 0.0 && t >= stale_until_) {
    stale_ = false;
    clock_->Log("event stale data ends");
  }
  if (HoldExpired()) {
    hold_until_.reset();
    rtde_->ReleaseHeld();
    clock_->Log("event delayed packages released");
  }
}

void FaultInjector::Apply(const Fault& f) {
  switch (f.kind) {
    case FaultKind::kDisconnect:
      for (Server* s : servers_) s->CloseConnections("fault injection: disconnect");
      break;
    case FaultKind::kStale:
      stale_ = true;
      stale_state_ = clock_->Locked([](const Record& r) { return r.published; });
      stale_until_ = f.duration_s > 0.0 ? f.at_s + f.duration_s : 0.0;
      break;
    case FaultKind::kDelay:
      hold_until_ = SteadyClock::now() +
                    std::chrono::microseconds(static_cast<long long>(f.duration_s * 1e6));
      break;
    case FaultKind::kLose:
      lose_remaining_ += f.count;
      break;
    case FaultKind::kProtectiveStop:
      plant_->ProtectiveStop("fault injection");
      break;
    case FaultKind::kProgramStop:
      plant_->StopProgram();
      clock_->Log("event program stopped (fault injection: the operator pressed stop)");
      break;
    case FaultKind::kSlider:
      plant_->set_speed_fraction(f.fraction);
      clock_->Log("event speed slider at " + std::to_string(f.fraction));
      break;
    case FaultKind::kReduced:
      plant_->EnterReducedMode(f.fraction);
      clock_->Log("event safety mode REDUCED (fault injection), speeds scaled by " +
                  std::to_string(f.fraction));
      break;
  }
}

}  // namespace lyapac::ur_sim::detail
