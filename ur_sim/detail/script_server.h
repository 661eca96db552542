#pragma once
// Internal to ur_sim (not public API): the URScript port.

#include <string_view>

#include "ur_sim/detail/clock.h"
#include "ur_sim/detail/line_server.h"
#include "ur_sim/detail/plant.h"
#include "ur_sim/detail/rtde_server.h"

namespace lyapac::ur_sim::detail {

// The script port: one command per line (ur_io/script/script.h), applied to the plant when
// the robot and safety modes allow it; a rejected line is answered with an ERROR text message
// on every RTDE connection. Every line goes to the script log.
// Threads: event-loop thread only; the script log and its counters are in SimClock's record
// (under its mutex, through SimClock::Locked).
class ScriptServer final : public LineServer {
 public:
  ScriptServer(SimClock* clock, Plant* plant, RtdeServer* rtde);

 private:
  void OnLine(LineConnection* c, std::string_view line, bool too_long) override;
  void OnUnterminatedLine(LineConnection* c, std::string_view line, bool too_long) override {
    OnLine(c, line, too_long);
  }

  Plant* const plant_;
  RtdeServer* const rtde_;
};

}  // namespace lyapac::ur_sim::detail
