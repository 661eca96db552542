#pragma once
// Internal to ur_sim (not public API): fires the fault plan of UrSim::Options::faults.

#include <optional>
#include <span>
#include <vector>

#include "ur_sim/detail/clock.h"
#include "ur_sim/detail/plant.h"
#include "ur_sim/detail/rtde_server.h"
#include "ur_sim/detail/server.h"
#include "ur_sim/fault.h"

namespace lyapac::ur_sim::detail {

// Fires each fault of the plan (fault.h) once its time on the fault clock (seconds after the
// first START) has come, and keeps the state of the running ones: the stale window, the delay
// hold and the packages left to lose.
// Threads: event-loop thread only; it records fired faults in SimClock's record (under its
// mutex, through SimClock::Locked).
class FaultInjector {
 public:
  // servers: every port, for disconnect; rtde: releases the delay backlog; plant: for
  // protective-stop.
  FaultInjector(SimClock* clock, Plant* plant, RtdeServer* rtde, std::span<Server* const> servers);

  // Ends expired stale and delay windows and fires every fault that is due; true when a fault
  // changed the state a package reports (program-stop, slider).
  bool Fire();

  // True while a stale fault repeats stale_state().
  bool stale() const { return stale_; }
  const SimState& stale_state() const { return stale_state_; }
  // Whether the next due data packages are lost (lose fault); counts one loss.
  bool TakeLoss();
  // Whether data packages are held now (delay fault).
  bool Holding() const;
  // Whether a delay hold has run out (Fire then releases the backlog).
  bool HoldExpired() const;
  // When the current delay hold ends, if one runs.
  const std::optional<SteadyClock::time_point>& hold_until() const { return hold_until_; }

 private:
  void EndExpiredWindows(double t);
  void Apply(const Fault& f);

  SimClock* const clock_;
  Plant* const plant_;
  RtdeServer* const rtde_;
  const std::vector<Server*> servers_;

  std::vector<bool> fired_;
  bool stale_ = false;
  double stale_until_ = 0.0;  // fault clock; 0 = forever
  SimState stale_state_;
  std::optional<SteadyClock::time_point> hold_until_;
  int lose_remaining_ = 0;
};

}  // namespace lyapac::ur_sim::detail
