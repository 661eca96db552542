#include "ur_sim/detail/script_server.h"

#include <string>
#include <utility>

#include "ur_io/script/script.h"

namespace lyapac::ur_sim::detail {

ScriptServer::ScriptServer(SimClock* clock, Plant* plant, RtdeServer* rtde)
    : LineServer(clock, "script"), plant_(plant), rtde_(rtde) {}

void ScriptServer::OnLine(LineConnection* c, std::string_view line, bool too_long) {
  ScriptLogEntry e;
  e.controller_time_s = clock_->timestamp_s();
  e.connection = c->id;
  e.line = std::string(line.substr(0, 2048));
  ur_io::script::Command cmd;
  std::string why;
  bool ok = false;
  if (too_long) {
    why = "urscript: line exceeds " + std::to_string(ur_io::script::kMaxLineLength) + " bytes";
  } else {
    ok = ur_io::script::ParseLine(line, &cmd, &why);
  }
  if (ok) ok = plant_->Execute(cmd, &why);
  e.accepted = ok;
  e.error = why;
  Log(*c, (ok ? "ok " : "error ") + Escape(line) + (ok ? "" : "  -- " + why));
  if (!ok) rtde_->Broadcast(ur_io::rtde::MessageLevel::kError, "URScript", why);
  clock_->Locked([&](Record& r) {
    ++r.stats.script_lines;
    if (!ok) ++r.stats.script_rejected;
    r.script_log.push_back(std::move(e));
  });
}

}  // namespace lyapac::ur_sim::detail
