#include "ur_sim/ur_sim.h"

#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <optional>
#include <stdexcept>

#include "ur10/kinematics.h"
#include "ur_io/dashboard/dashboard.h"
#include "ur_io/net/socket.h"
#include "ur_io/script/script.h"

namespace lyapac::ur_sim {

namespace {

using Clock = std::chrono::steady_clock;
using ur_io::rtde::DataType;
using ur_io::rtde::PackageType;
using ur_io::rtde::RobotMode;
using ur_io::rtde::RuntimeState;
using ur_io::rtde::SafetyMode;

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

// Output fields the simulator models.
enum class OutField {
  kTimestamp,
  kTargetQ,
  kTargetQd,
  kTargetQdd,
  kActualQ,
  kActualQd,
  kActualTcpPose,
  kTargetTcpPose,
  kActualTcpSpeed,
  kTargetTcpSpeed,
  kRobotMode,
  kSafetyMode,
  kSafetyStatus,
  kRuntimeState,
  kRobotStatusBits,
  kSafetyStatusBits,
  kSpeedScaling,
  kTargetSpeedFraction,
  kControlStep,
};

std::optional<OutField> ServedField(std::string_view name) {
  static const std::map<std::string_view, OutField> kServed = {
      {"timestamp", OutField::kTimestamp},
      {"target_q", OutField::kTargetQ},
      {"target_qd", OutField::kTargetQd},
      {"target_qdd", OutField::kTargetQdd},
      {"actual_q", OutField::kActualQ},
      {"actual_qd", OutField::kActualQd},
      {"actual_TCP_pose", OutField::kActualTcpPose},
      {"target_TCP_pose", OutField::kTargetTcpPose},
      {"actual_TCP_speed", OutField::kActualTcpSpeed},
      {"target_TCP_speed", OutField::kTargetTcpSpeed},
      {"robot_mode", OutField::kRobotMode},
      {"safety_mode", OutField::kSafetyMode},
      {"safety_status", OutField::kSafetyStatus},
      {"runtime_state", OutField::kRuntimeState},
      {"robot_status_bits", OutField::kRobotStatusBits},
      {"safety_status_bits", OutField::kSafetyStatusBits},
      {"speed_scaling", OutField::kSpeedScaling},
      {"target_speed_fraction", OutField::kTargetSpeedFraction},
      {"control_step", OutField::kControlStep},
  };
  auto it = kServed.find(name);
  if (it == kServed.end()) return std::nullopt;
  return it->second;
}

// Printable rendering of a received line for the log (no terminal control sequences).
std::string Escape(std::string_view s, std::size_t max_len = 300) {
  std::string out;
  for (std::size_t i = 0; i < s.size() && i < max_len; ++i) {
    unsigned char c = static_cast<unsigned char>(s[i]);
    if (c >= 0x20 && c < 0x7f && c != '\\') {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\x%02x", c);
      out += buf;
    }
  }
  if (s.size() > max_len) out += "...";
  return out;
}

// Linear ramp of the leading axis from `from` to `to` at `a` over dt; returns the end speed
// and the exact displacement (ramp, then constant speed).
void Ramp(const Vector6d& from, const Vector6d& to, double a, double dt, Vector6d* end,
          Vector6d* displacement) {
  Vector6d delta = to - from;
  double lead = delta.cwiseAbs().maxCoeff();
  double tau = lead > 0.0 ? lead / a : 0.0;
  if (tau <= dt) {
    *end = to;
    *displacement = from * tau + 0.5 * delta * tau + to * (dt - tau);
  } else {
    *end = from + delta * (dt / tau);
    *displacement = 0.5 * (from + *end) * dt;
  }
}

Vector6d ToVec(const std::array<double, 6>& a) { return Eigen::Map<const Vector6d>(a.data()); }
std::array<double, 6> ToArr(const Vector6d& v) {
  std::array<double, 6> a;
  for (int i = 0; i < 6; ++i) a[i] = v[i];
  return a;
}

struct RtdeConn {
  int id = 0;
  ur_io::net::Socket sock;
  std::string peer;
  std::vector<std::uint8_t> rx;
  std::vector<std::uint8_t> tx;
  std::uint16_t protocol = ur_io::rtde::kProtocolV1;
  std::optional<ur_io::rtde::Recipe> output;
  std::vector<OutField> output_fields;
  double output_hz = 0.0;
  double phase = 0.0;
  std::vector<ur_io::rtde::Recipe> inputs;
  std::uint8_t next_output_id = 1;
  std::uint8_t next_input_id = 1;
  bool started = false;
  bool closing = false;
  std::deque<std::vector<std::uint8_t>> held;  // delay fault backlog
};

struct LineConn {
  int id = 0;
  ur_io::net::Socket sock;
  std::string peer;
  std::string rx;
  bool discarding = false;  // inside an over-long line
  bool closing = false;
};

enum class Motion { kIdle, kSpeedj, kStopj, kServoj, kSpeedl, kStopl, kProtectiveStop };

}  // namespace

ur_io::rtde::ControllerVersion SimControllerVersion(double rate_hz) {
  if (rate_hz > 125.0) return ur_io::rtde::ControllerVersion{5, 11, 1, 108318};
  return ur_io::rtde::ControllerVersion{3, 15, 7, 106331};
}

bool UrSim::Options::IsValid(std::string* why) const {
  if (rate_hz != 125.0 && rate_hz != 500.0) {
    return Fail(why, "ur-sim rate: expected 125 or 500 Hz, got " + std::to_string(rate_hz));
  }
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(q0[i]))
      return Fail(why, "ur-sim q0[" + std::to_string(i) + "]: expected a finite angle");
  }
  ur10::Ur10Model m = ur10::MakeModel(model);
  for (int i = 0; i < 6; ++i) {
    if (q0[i] < m.q_min_rad[i] || q0[i] > m.q_max_rad[i]) {
      return Fail(why, "ur-sim q0[" + std::to_string(i) + "]: expected within the joint limits [" +
                           std::to_string(m.q_min_rad[i]) + ", " + std::to_string(m.q_max_rad[i]) +
                           "], got " + std::to_string(q0[i]));
    }
  }
  if (!(unlock_delay_s >= 0.0)) return Fail(why, "ur-sim unlock_delay_s: expected >= 0");
  if (!(protective_stop_decel_rad_s2 > 0.0)) {
    return Fail(why, "ur-sim protective_stop_decel_rad_s2: expected > 0");
  }
  if (!(speed_limit_tolerance_rad_s >= 0.0)) {
    return Fail(why, "ur-sim speed_limit_tolerance_rad_s: expected >= 0");
  }
  if (!(max_runtime_s >= 0.0)) return Fail(why, "ur-sim max_runtime_s: expected >= 0");
  if (realtime_priority < 0 || realtime_priority > 99) {
    return Fail(why, "ur-sim realtime_priority: expected 0..99");
  }
  for (const Fault& f : faults) {
    if (!(f.at_s >= 0.0)) return Fail(why, "ur-sim fault " + ToString(f) + ": time expected >= 0");
  }
  return true;
}

// ---------------------------------------------------------------------------------------

struct UrSim::Impl {
  explicit Impl(const Options& o)
      : opt(o), model(ur10::MakeModel(o.model)), data(model), dt(1.0 / o.rate_hz) {
    q = ToVec(o.q0);
    qd.setZero();
    qdd.setZero();
    fired.assign(o.faults.size(), false);
    version = SimControllerVersion(o.rate_hz);
  }

  const Options opt;
  const ur10::Ur10Model model;
  ur10::Ur10Data data;
  const double dt;
  ur_io::rtde::ControllerVersion version;

  ur_io::net::Socket rtde_listener, script_listener, dashboard_listener;
  int wake_fd = -1;
  std::atomic<bool> stop{false};

  std::vector<std::unique_ptr<RtdeConn>> rtde_conns;
  std::vector<std::unique_ptr<LineConn>> script_conns;
  std::vector<std::unique_ptr<LineConn>> dashboard_conns;
  int next_rtde_id = 1, next_script_id = 1, next_dashboard_id = 1;
  std::map<std::string, int> input_owner;
  std::map<std::string, ur_io::rtde::Value> inputs;

  // Arm.
  Vector6d q, qd, qdd;
  Motion motion = Motion::kIdle;
  Vector6d target_qd = Vector6d::Zero();
  Vector6d target_q = Vector6d::Zero();
  Vector6d target_twist = Vector6d::Zero();
  Vector6d twist = Vector6d::Zero();
  double accel = 1.0, accel_rot = 1.0;
  double remaining_t = 0.0;
  bool has_t = false;
  RobotMode robot_mode = RobotMode::kRunning;
  SafetyMode safety_mode = SafetyMode::kNormal;
  double protective_stop_time = -1e9;
  double speed_fraction = 1.0;
  std::uint64_t step = 0;
  double timestamp = 0.0;

  // Faults.
  std::vector<bool> fired;
  std::optional<Clock::time_point> stream_start;
  bool stale = false;
  double stale_until = 0.0;  // fault clock; 0 = forever
  SimState stale_state;
  std::optional<Clock::time_point> hold_until;
  int lose_remaining = 0;

  // Shared with other threads.
  mutable std::mutex mu;
  std::vector<ScriptLogEntry> log;
  SimState published;
  SimStats stats;

  Clock::time_point started_at;
  std::vector<std::uint8_t> scratch;

  // ---- logging ----
  void Log(const std::string& line) {
    if (!opt.log) return;
    char head[48];
    std::snprintf(head, sizeof(head), "t=%.6f ", timestamp);
    *opt.log << head << line << '\n' << std::flush;
  }

  // ---- RTDE output ----
  void Queue(RtdeConn* c, const std::vector<std::uint8_t>& bytes) {
    c->tx.insert(c->tx.end(), bytes.begin(), bytes.end());
    FlushTx(c);
  }

  void FlushTx(RtdeConn* c) {
    while (!c->tx.empty() && !c->closing) {
      ssize_t n = ::send(c->sock.fd(), c->tx.data(), c->tx.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
      if (n > 0) {
        c->tx.erase(c->tx.begin(), c->tx.begin() + n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) break;
      if (n < 0 && errno == EINTR) continue;
      CloseRtde(c, "send failed");
      return;
    }
    if (c->tx.size() > (1u << 20)) CloseRtde(c, "client not reading (1 MiB backlog)");
  }

  void SendText(RtdeConn* c, ur_io::rtde::MessageLevel level, const std::string& source,
                const std::string& message) {
    ur_io::rtde::TextMessage m;
    m.level = level;
    m.source = source.substr(0, 255);
    m.message = message.substr(0, 255);
    std::vector<std::uint8_t> bytes;
    ur_io::rtde::EncodeTextMessage(m, c->protocol, &bytes);
    Queue(c, bytes);
  }

  void Broadcast(ur_io::rtde::MessageLevel level, const std::string& source,
                 const std::string& message) {
    for (auto& c : rtde_conns) {
      if (!c->closing) SendText(c.get(), level, source, message);
    }
  }

  void CloseRtde(RtdeConn* c, const std::string& reason) {
    if (c->closing) return;
    c->closing = true;
    for (auto it = input_owner.begin(); it != input_owner.end();) {
      if (it->second == c->id) {
        it = input_owner.erase(it);
      } else {
        ++it;
      }
    }
    Log("rtde[" + std::to_string(c->id) + "] closed: " + reason);
    c->sock.Close();
  }

  void CloseLine(LineConn* c, const char* kind, const std::string& reason) {
    if (c->closing) return;
    c->closing = true;
    Log(std::string(kind) + "[" + std::to_string(c->id) + "] closed: " + reason);
    c->sock.Close();
  }

  // ---- RTDE requests ----
  void HandleRtdeFrame(RtdeConn* c, const ur_io::rtde::FrameView& f) {
    std::string why;
    std::vector<std::uint8_t> out;
    switch (f.type) {
      case PackageType::kRequestProtocolVersion: {
        ur_io::rtde::ProtocolVersionRequest req;
        if (!ur_io::rtde::DecodeRequest(f, &req, &why)) break;
        bool ok =
            req.version == ur_io::rtde::kProtocolV1 || req.version == ur_io::rtde::kProtocolV2;
        if (ok) c->protocol = req.version;
        ur_io::rtde::EncodeAcceptReply(PackageType::kRequestProtocolVersion, {ok}, &out);
        Log("rtde[" + std::to_string(c->id) + "] protocol v" + std::to_string(req.version) +
            (ok ? " accepted" : " refused"));
        break;
      }
      case PackageType::kGetUrcontrolVersion:
        if (!ur_io::rtde::DecodeEmptyRequest(f, PackageType::kGetUrcontrolVersion, &why)) break;
        ur_io::rtde::EncodeReply(version, &out);
        break;
      case PackageType::kSetupOutputs: {
        ur_io::rtde::SetupOutputsRequest req;
        if (!ur_io::rtde::DecodeRequest(f, c->protocol, &req, &why)) break;
        SetupOutputs(c, req, &out);
        break;
      }
      case PackageType::kSetupInputs: {
        ur_io::rtde::SetupInputsRequest req;
        if (!ur_io::rtde::DecodeRequest(f, &req, &why)) break;
        SetupInputs(c, req, &out);
        break;
      }
      case PackageType::kStart: {
        if (!ur_io::rtde::DecodeEmptyRequest(f, PackageType::kStart, &why)) break;
        bool ok = c->output.has_value();
        if (ok) {
          c->started = true;
          c->phase = 0.0;
          if (!stream_start) stream_start = Clock::now();
        }
        ur_io::rtde::EncodeAcceptReply(PackageType::kStart, {ok}, &out);
        Log("rtde[" + std::to_string(c->id) + "] start " +
            (ok ? "accepted" : "refused (no output recipe)"));
        break;
      }
      case PackageType::kPause:
        if (!ur_io::rtde::DecodeEmptyRequest(f, PackageType::kPause, &why)) break;
        c->started = false;
        c->held.clear();
        ur_io::rtde::EncodeAcceptReply(PackageType::kPause, {true}, &out);
        Log("rtde[" + std::to_string(c->id) + "] pause");
        break;
      case PackageType::kDataPackage: {
        ur_io::rtde::DataPackage pkg;
        if (!ur_io::rtde::DecodeDataPackage(f, true, c->inputs, &pkg, &why)) break;
        const ur_io::rtde::Recipe* r = nullptr;
        for (const auto& in : c->inputs) {
          if (in.id == pkg.recipe_id) r = &in;
        }
        for (std::size_t i = 0; i < r->names.size(); ++i) inputs[r->names[i]] = pkg.values[i];
        ApplyInputs();
        break;
      }
      case PackageType::kTextMessage: {
        ur_io::rtde::TextMessage m;
        if (!ur_io::rtde::DecodeTextMessage(f, c->protocol, &m, &why)) break;
        Log("rtde[" + std::to_string(c->id) + "] message " +
            std::string(ur_io::rtde::ToString(m.level)) + " " + Escape(m.source) + ": " +
            Escape(m.message));
        break;
      }
    }
    if (!why.empty()) {
      Log("rtde[" + std::to_string(c->id) + "] rejected package: " + why);
      SendText(c, ur_io::rtde::MessageLevel::kError, "RTDE", why);
    }
    if (!out.empty()) Queue(c, out);
  }

  void SetupOutputs(RtdeConn* c, const ur_io::rtde::SetupOutputsRequest& req,
                    std::vector<std::uint8_t>* out) {
    ur_io::rtde::SetupReply reply;
    std::string error;
    double hz = c->protocol >= ur_io::rtde::kProtocolV2 ? req.frequency_hz : opt.rate_hz;
    if (!(hz > 0.0) || hz > opt.rate_hz || !std::isfinite(hz)) {
      error = "output frequency: expected 0 < f <= " + std::to_string(opt.rate_hz) + " Hz, got " +
              std::to_string(hz);
    }
    if (req.names.empty()) error = "output setup: expected at least one field name";
    std::vector<OutField> fields;
    ur_io::rtde::Recipe recipe;
    for (const std::string& n : req.names) {
      std::optional<OutField> f = ServedField(n);
      std::optional<DataType> t = ur_io::rtde::OutputFieldType(n);
      if (f && t) {
        reply.types.emplace_back(ur_io::rtde::ToString(*t));
        fields.push_back(*f);
        recipe.names.push_back(n);
        recipe.types.push_back(*t);
      } else {
        reply.types.emplace_back(ur_io::rtde::kNotFound);
        if (error.empty()) error = "output setup: field '" + n + "' not found";
      }
    }
    if (error.empty() && c->next_output_id == 0) error = "output setup: recipe ids exhausted";
    if (error.empty()) {
      recipe.id = c->next_output_id++;
      reply.recipe_id = recipe.id;
      c->output = recipe;
      c->output_fields = fields;
      c->output_hz = hz;
      c->phase = 0.0;
      Log("rtde[" + std::to_string(c->id) + "] output recipe " + std::to_string(recipe.id) +
          " at " + std::to_string(hz) + " Hz: " + ur_io::rtde::JoinList(recipe.names));
    } else {
      reply.recipe_id = 0;
      Log("rtde[" + std::to_string(c->id) + "] output setup refused: " + error);
      SendText(c, ur_io::rtde::MessageLevel::kError, "RTDE", error);
    }
    ur_io::rtde::EncodeSetupReply(PackageType::kSetupOutputs, reply, c->protocol, out);
  }

  void SetupInputs(RtdeConn* c, const ur_io::rtde::SetupInputsRequest& req,
                   std::vector<std::uint8_t>* out) {
    ur_io::rtde::SetupReply reply;
    ur_io::rtde::Recipe recipe;
    std::string error;
    if (req.names.empty()) error = "input setup: expected at least one field name";
    for (const std::string& n : req.names) {
      std::optional<DataType> t = ur_io::rtde::InputFieldType(n);
      auto owner = input_owner.find(n);
      if (!t) {
        reply.types.emplace_back(ur_io::rtde::kNotFound);
        if (error.empty()) error = "input setup: field '" + n + "' not found";
      } else if (owner != input_owner.end() && owner->second != c->id) {
        reply.types.emplace_back(ur_io::rtde::kInUse);
        if (error.empty()) error = "input setup: field '" + n + "' is in use by another client";
      } else {
        reply.types.emplace_back(ur_io::rtde::ToString(*t));
        recipe.names.push_back(n);
        recipe.types.push_back(*t);
      }
    }
    if (error.empty() && c->next_input_id == 0) error = "input setup: recipe ids exhausted";
    if (error.empty()) {
      recipe.id = c->next_input_id++;
      reply.recipe_id = recipe.id;
      for (const std::string& n : recipe.names) input_owner[n] = c->id;
      c->inputs.push_back(recipe);
      Log("rtde[" + std::to_string(c->id) + "] input recipe " + std::to_string(recipe.id) + ": " +
          ur_io::rtde::JoinList(recipe.names));
    } else {
      reply.recipe_id = 0;
      Log("rtde[" + std::to_string(c->id) + "] input setup refused: " + error);
    }
    ur_io::rtde::EncodeSetupReply(PackageType::kSetupInputs, reply, c->protocol, out);
  }

  void ApplyInputs() {
    auto mask = inputs.find("speed_slider_mask");
    auto frac = inputs.find("speed_slider_fraction");
    if (mask != inputs.end() && frac != inputs.end() &&
        (std::get<std::uint32_t>(mask->second) & 1u)) {
      double f = std::get<double>(frac->second);
      if (std::isfinite(f)) speed_fraction = std::clamp(f, 0.0, 1.0);
    }
  }

  void ReadRtde(RtdeConn* c) {
    std::array<std::uint8_t, 8192> buf;
    while (!c->closing) {
      ssize_t n = ::recv(c->sock.fd(), buf.data(), buf.size(), MSG_DONTWAIT);
      if (n == 0) return CloseRtde(c, "peer closed");
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) break;
        if (errno == EINTR) continue;
        return CloseRtde(c, std::string("recv: ") + std::strerror(errno));
      }
      c->rx.insert(c->rx.end(), buf.begin(), buf.begin() + n);
      std::size_t pos = 0;
      while (!c->closing) {
        ur_io::rtde::FrameView f;
        std::size_t consumed = 0;
        std::string why;
        ur_io::rtde::FrameStatus st = ur_io::rtde::NextFrame(
            std::span<const std::uint8_t>(c->rx.data() + pos, c->rx.size() - pos), &f, &consumed,
            &why);
        if (st == ur_io::rtde::FrameStatus::kNeedMore) break;
        if (st == ur_io::rtde::FrameStatus::kMalformed) {
          Log("rtde[" + std::to_string(c->id) + "] malformed stream: " + why);
          SendText(c, ur_io::rtde::MessageLevel::kError, "RTDE", why);
          FlushTx(c);
          return CloseRtde(c, "malformed stream");
        }
        HandleRtdeFrame(c, f);
        pos += consumed;
      }
      if (!c->closing) c->rx.erase(c->rx.begin(), c->rx.begin() + pos);
    }
  }

  // ---- script port ----
  void HandleScriptLine(LineConn* c, std::string_view line, bool too_long) {
    ScriptLogEntry e;
    e.controller_time_s = timestamp;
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
    bool stop_cmd = ok && (cmd.kind == ur_io::script::CommandKind::kStopj ||
                           cmd.kind == ur_io::script::CommandKind::kStopl);
    if (ok && !stop_cmd && robot_mode != RobotMode::kRunning) {
      ok = false;
      why = "robot is not running (robot_mode " + std::string(ur_io::rtde::ToString(robot_mode)) +
            ")";
    }
    if (ok && !stop_cmd && safety_mode != SafetyMode::kNormal) {
      ok = false;
      why = "safety mode " + std::string(ur_io::rtde::ToString(safety_mode)) + ": motion refused";
    }
    if (ok) ok = Apply(cmd, &why);
    e.accepted = ok;
    e.error = why;
    Log("script[" + std::to_string(c->id) + "] " + (ok ? "ok " : "error ") + Escape(line) +
        (ok ? "" : "  -- " + why));
    if (!ok) Broadcast(ur_io::rtde::MessageLevel::kError, "URScript", why);
    std::lock_guard<std::mutex> lock(mu);
    ++stats.script_lines;
    if (!ok) ++stats.script_rejected;
    log.push_back(std::move(e));
  }

  bool Apply(const ur_io::script::Command& cmd, std::string* why) {
    switch (cmd.kind) {
      case ur_io::script::CommandKind::kSpeedj: {
        Vector6d v = ToVec(cmd.vec);
        for (int i = 0; i < 6; ++i) {
          if (std::abs(v[i]) > model.qd_max_rad_s[i] + opt.speed_limit_tolerance_rad_s) {
            ProtectiveStop("speedj qd[" + std::to_string(i) + "] = " + std::to_string(v[i]) +
                           " rad/s exceeds the joint speed limit " +
                           std::to_string(model.qd_max_rad_s[i]));
            return Fail(why, "joint speed limit violated: protective stop");
          }
        }
        motion = Motion::kSpeedj;
        target_qd = v;
        accel = cmd.a;
        has_t = cmd.has_t;
        remaining_t = cmd.t;
        return true;
      }
      case ur_io::script::CommandKind::kStopj:
        if (motion != Motion::kProtectiveStop) {
          motion = Motion::kStopj;
          accel = cmd.a;
        }
        return true;
      case ur_io::script::CommandKind::kServoj:
        motion = Motion::kServoj;
        target_q = ToVec(cmd.vec);
        remaining_t = cmd.t;
        return true;
      case ur_io::script::CommandKind::kSpeedl:
        if (motion != Motion::kSpeedl) twist = TcpTwist();
        motion = Motion::kSpeedl;
        target_twist = ToVec(cmd.vec);
        accel = cmd.a;
        accel_rot = cmd.a_rot > 0.0 ? cmd.a_rot : cmd.a;
        has_t = cmd.has_t;
        remaining_t = cmd.t;
        return true;
      case ur_io::script::CommandKind::kStopl:
        if (motion != Motion::kProtectiveStop) {
          if (motion != Motion::kSpeedl && motion != Motion::kStopl) twist = TcpTwist();
          motion = Motion::kStopl;
          target_twist.setZero();
          accel = cmd.a;
          accel_rot = cmd.a_rot > 0.0 ? cmd.a_rot : cmd.a;
        }
        return true;
    }
    return Fail(why, "unsupported command");
  }

  Vector6d TcpTwist() {
    ur10::ComputeKinematics(model, q, &data);
    return data.J_geometric * qd;
  }

  void ProtectiveStop(const std::string& reason) {
    if (safety_mode == SafetyMode::kProtectiveStop) return;
    safety_mode = SafetyMode::kProtectiveStop;
    motion = Motion::kProtectiveStop;
    protective_stop_time = timestamp;
    Log("event protective stop: " + reason);
    Broadcast(ur_io::rtde::MessageLevel::kError, "SafetySystem", "Protective stop: " + reason);
    std::lock_guard<std::mutex> lock(mu);
    ++stats.protective_stops;
  }

  void ReadLines(LineConn* c, bool dashboard) {
    std::array<char, 4096> buf;
    const char* kind = dashboard ? "dashboard" : "script";
    while (!c->closing) {
      ssize_t n = ::recv(c->sock.fd(), buf.data(), buf.size(), MSG_DONTWAIT);
      if (n == 0) {
        // Lines without a final newline still count.
        if (!c->rx.empty() && !dashboard) HandleScriptLine(c, c->rx, c->discarding);
        c->rx.clear();
        return CloseLine(c, kind, "peer closed");
      }
      if (n < 0) {
        if (errno == EAGAIN || errno == EWOULDBLOCK) break;
        if (errno == EINTR) continue;
        return CloseLine(c, kind, std::string("recv: ") + std::strerror(errno));
      }
      c->rx.append(buf.data(), static_cast<std::size_t>(n));
      std::size_t start = 0;
      while (!c->closing) {
        std::size_t nl = c->rx.find('\n', start);
        if (nl == std::string::npos) break;
        std::string_view line(c->rx.data() + start, nl - start);
        if (dashboard) {
          HandleDashboard(c, line);
        } else {
          HandleScriptLine(c, line, c->discarding);
        }
        c->discarding = false;
        start = nl + 1;
      }
      if (c->closing) return;
      c->rx.erase(0, start);
      if (c->rx.size() > ur_io::script::kMaxLineLength + 2) {
        // Keep only a prefix for the log; the line is rejected when its newline arrives.
        c->rx.resize(64);
        c->discarding = true;
      }
    }
  }

  // ---- dashboard ----
  void Reply(LineConn* c, const std::string& text) {
    std::string line = text + "\n";
    std::string why;
    if (ur_io::net::SendAll(c->sock, line, 0.05, &why) != ur_io::net::IoStatus::kOk) {
      CloseLine(c, "dashboard", why);
    }
  }

  bool ProgramRunning() const {
    return motion == Motion::kSpeedj || motion == Motion::kServoj || motion == Motion::kSpeedl;
  }

  void HandleDashboard(LineConn* c, std::string_view line) {
    std::optional<ur_io::dashboard::ParsedRequest> req = ur_io::dashboard::ParseRequest(line);
    Log("dashboard[" + std::to_string(c->id) + "] " + Escape(line));
    if (!req) return Reply(c, "Could not understand: '" + Escape(line, 200) + "'");
    using ur_io::dashboard::Request;
    switch (req->request) {
      case Request::kPowerOn:
        if (robot_mode == RobotMode::kPowerOff) robot_mode = RobotMode::kIdle;
        return Reply(c, "Powering on");
      case Request::kPowerOff:
        robot_mode = RobotMode::kPowerOff;
        motion =
            safety_mode == SafetyMode::kProtectiveStop ? Motion::kProtectiveStop : Motion::kIdle;
        qd.setZero();  // brakes engage
        qdd.setZero();
        return Reply(c, "Powering off");
      case Request::kBrakeRelease:
        if (robot_mode == RobotMode::kIdle) robot_mode = RobotMode::kRunning;
        return Reply(c, "Brake releasing");
      case Request::kUnlockProtectiveStop:
        if (safety_mode == SafetyMode::kProtectiveStop) {
          if (timestamp - protective_stop_time < opt.unlock_delay_s) {
            return Reply(c,
                         "Cannot unlock protective stop until 5s after occurrence. Always inspect "
                         "cause of protective stop before unlocking");
          }
          safety_mode = SafetyMode::kNormal;
          motion = Motion::kIdle;
          Log("event protective stop released");
        }
        return Reply(c, "Protective stop releasing");
      case Request::kCloseSafetyPopup:
        return Reply(c, "closing safety popup");
      case Request::kRestartSafety:
        safety_mode = SafetyMode::kNormal;
        robot_mode = RobotMode::kPowerOff;
        motion = Motion::kIdle;
        qd.setZero();
        qdd.setZero();
        return Reply(c, "Restarting safety");
      case Request::kPlay:
        return Reply(c, "Failed to execute: play (the simulator has no loaded program)");
      case Request::kStop:
        if (ProgramRunning()) {
          motion = Motion::kStopj;
          accel = 4.0;  // URCL's STOPJ_ACCELERATION
        }
        return Reply(c, "Stopped");
      case Request::kPause:
        if (!ProgramRunning()) return Reply(c, "Failed to execute: pause");
        motion = Motion::kStopj;
        accel = 4.0;
        return Reply(c, "Pausing program");
      case Request::kLoad:
        return Reply(c, "File not found: " + Escape(req->argument, 200));
      case Request::kRobotMode:
        return Reply(c, "Robotmode: " + std::string(ur_io::rtde::ToString(robot_mode)));
      case Request::kSafetyMode:
        return Reply(c, "Safetymode: " + std::string(ur_io::rtde::ToString(safety_mode)));
      case Request::kSafetyStatus:
        return Reply(c, "Safetystatus: " + std::string(ur_io::rtde::ToString(safety_mode)));
      case Request::kProgramState:
        return Reply(c, std::string(ProgramRunning() ? "PLAYING" : "STOPPED") + " <unnamed>");
      case Request::kRunning:
        return Reply(c, std::string("Program running: ") + (ProgramRunning() ? "true" : "false"));
      case Request::kPolyscopeVersion: {
        char buf[96];
        std::snprintf(buf, sizeof(buf), "URSoftware %u.%u.%u.%u (lyapac ur-sim)", version.major,
                      version.minor, version.bugfix, version.build);
        return Reply(c, buf);
      }
      case Request::kGetRobotModel:
        return Reply(c, opt.model == ur10::ModelType::kUr10e ? "UR10" : "UR10");
      case Request::kGetSerialNumber:
        return Reply(c, "0000000000");
      case Request::kIsInRemoteControl:
        return Reply(c, "true");
      case Request::kQuit:
        Reply(c, "Disconnected");
        return CloseLine(c, "dashboard", "quit");
      case Request::kShutdown:
        Reply(c, "Shutting down");
        Log("event shutdown requested over the dashboard");
        stop = true;
        return;
    }
  }

  // ---- physics ----
  void Integrate() {
    Vector6d end, disp;
    switch (motion) {
      case Motion::kIdle:
        end.setZero();
        disp.setZero();
        break;
      case Motion::kSpeedj:
        if (has_t && remaining_t < dt) {
          // t expires inside this tick without a new command: speedj for the rest of t,
          // then decelerate at a for the remainder of the tick (and later ticks).
          double t1 = std::max(remaining_t, 0.0);
          Vector6d mid, d1, d2;
          Ramp(qd, target_qd * speed_fraction, accel, t1, &mid, &d1);
          Ramp(mid, Vector6d::Zero(), accel, dt - t1, &end, &d2);
          disp = d1 + d2;
          remaining_t = 0.0;
          motion = end.isZero(0.0) ? Motion::kIdle : Motion::kStopj;
        } else {
          Ramp(qd, target_qd * speed_fraction, accel, dt, &end, &disp);
          remaining_t -= dt;
        }
        break;
      case Motion::kStopj:
      case Motion::kProtectiveStop: {
        double a = motion == Motion::kStopj ? accel : opt.protective_stop_decel_rad_s2;
        Ramp(qd, Vector6d::Zero(), a, dt, &end, &disp);
        if (motion == Motion::kStopj && end.isZero(0.0)) motion = Motion::kIdle;
        break;
      }
      case Motion::kServoj: {
        // Reach the target at the end of t (gain and look-ahead are not modelled).
        double span = std::max(remaining_t, dt);
        end = (target_q - q) / span;
        disp = end * dt;
        remaining_t -= dt;
        if (remaining_t <= 1e-12) motion = Motion::kIdle;
        break;
      }
      case Motion::kSpeedl:
      case Motion::kStopl: {
        if (motion == Motion::kSpeedl && has_t && remaining_t <= 1e-12) {
          motion = Motion::kStopl;
          target_twist.setZero();
        }
        // Ramp the twist: linear part at accel [m/s^2], angular part at accel_rot.
        Vector6d goal =
            motion == Motion::kSpeedl ? Vector6d(target_twist * speed_fraction) : Vector6d::Zero();
        for (int part = 0; part < 2; ++part) {
          Vector3d d = goal.segment<3>(3 * part) - twist.segment<3>(3 * part);
          double a = part == 0 ? accel : accel_rot;
          double n = d.norm();
          if (n > a * dt) d *= a * dt / n;
          twist.segment<3>(3 * part) += d;
        }
        remaining_t -= dt;
        ur10::ComputeKinematics(model, q, &data);
        Eigen::JacobiSVD<Matrix6d> svd(data.J_geometric, Eigen::ComputeFullU | Eigen::ComputeFullV);
        if (svd.singularValues()(5) < 1e-3) {
          ProtectiveStop("speedl near a singularity");
          return Integrate();
        }
        end = svd.solve(twist);
        disp = 0.5 * (qd + end) * dt;
        if (motion == Motion::kStopl && twist.isZero(0.0)) motion = Motion::kIdle;
        break;
      }
    }
    for (int i = 0; i < 6; ++i) {
      if (std::abs(end[i]) > model.qd_max_rad_s[i] + opt.speed_limit_tolerance_rad_s &&
          motion != Motion::kProtectiveStop) {
        ProtectiveStop("joint " + std::to_string(i) + " speed " + std::to_string(end[i]) +
                       " rad/s exceeds the limit " + std::to_string(model.qd_max_rad_s[i]));
        return Integrate();
      }
    }
    Vector6d q_next = q + disp;
    for (int i = 0; i < 6; ++i) {
      if (q_next[i] < model.q_min_rad[i] || q_next[i] > model.q_max_rad[i]) {
        q_next[i] = std::clamp(q_next[i], model.q_min_rad[i], model.q_max_rad[i]);
        end.setZero();
        ProtectiveStop("joint " + std::to_string(i) + " position limit reached");
      }
    }
    qdd = (end - qd) / dt;
    qd = end;
    q = q_next;
  }

  SimState Snapshot() const {
    SimState s;
    s.timestamp_s = timestamp;
    s.control_step = step;
    s.q = ToArr(q);
    s.qd = ToArr(qd);
    s.qdd = ToArr(qdd);
    s.robot_mode = robot_mode;
    s.safety_mode = safety_mode;
    s.runtime_state = ProgramRunning() ? RuntimeState::kPlaying : RuntimeState::kStopped;
    s.speed_fraction = speed_fraction;
    return s;
  }

  ur_io::rtde::Value FieldValue(OutField f, const SimState& s, const std::array<double, 6>& pose,
                                const std::array<double, 6>& tcp_speed) const {
    switch (f) {
      case OutField::kTimestamp:
        return s.timestamp_s;
      case OutField::kTargetQ:
      case OutField::kActualQ:
        return s.q;
      case OutField::kTargetQd:
      case OutField::kActualQd:
        return s.qd;
      case OutField::kTargetQdd:
        return s.qdd;
      case OutField::kActualTcpPose:
      case OutField::kTargetTcpPose:
        return pose;
      case OutField::kActualTcpSpeed:
      case OutField::kTargetTcpSpeed:
        return tcp_speed;
      case OutField::kRobotMode:
        return static_cast<std::int32_t>(s.robot_mode);
      case OutField::kSafetyMode:
      case OutField::kSafetyStatus:
        return static_cast<std::int32_t>(s.safety_mode);
      case OutField::kRuntimeState:
        return static_cast<std::uint32_t>(s.runtime_state);
      case OutField::kRobotStatusBits: {
        std::uint32_t bits = 0;
        if (s.robot_mode == RobotMode::kIdle || s.robot_mode == RobotMode::kRunning ||
            s.robot_mode == RobotMode::kPowerOn) {
          bits |= 1u << ur_io::rtde::kRobotBitPowerOn;
        }
        if (s.runtime_state == RuntimeState::kPlaying)
          bits |= 1u << ur_io::rtde::kRobotBitProgramRunning;
        return bits;
      }
      case OutField::kSafetyStatusBits: {
        std::uint32_t bits = 0;
        if (s.safety_mode == SafetyMode::kNormal) bits |= 1u << ur_io::rtde::kSafetyBitNormal;
        if (s.safety_mode == SafetyMode::kProtectiveStop) {
          bits |= (1u << ur_io::rtde::kSafetyBitProtectiveStopped) |
                  (1u << ur_io::rtde::kSafetyBitStoppedDueToSafety);
        }
        return bits;
      }
      case OutField::kSpeedScaling:
      case OutField::kTargetSpeedFraction:
        return s.speed_fraction;
      case OutField::kControlStep:
        return static_cast<std::uint64_t>(s.control_step);
    }
    return 0.0;
  }

  void Publish(const SimState& s) {
    Vector6d qv = ToVec(s.q);
    ur10::ComputeKinematics(model, qv, &data);
    Eigen::AngleAxisd aa(data.R_BE);
    Vector3d rv = aa.angle() * aa.axis();
    std::array<double, 6> pose = {data.p_BE[0], data.p_BE[1], data.p_BE[2], rv[0], rv[1], rv[2]};
    Vector6d tw = data.J_geometric * ToVec(s.qd);
    std::array<double, 6> tcp_speed = ToArr(tw);
    bool lose = lose_remaining > 0;
    if (lose) --lose_remaining;
    bool hold = hold_until && Clock::now() < *hold_until;
    std::vector<ur_io::rtde::Value> values;
    for (auto& c : rtde_conns) {
      if (c->closing || !c->started || !c->output) continue;
      c->phase += c->output_hz / opt.rate_hz;
      if (c->phase < 1.0 - 1e-9) continue;
      c->phase -= 1.0;
      if (lose) {
        std::lock_guard<std::mutex> lock(mu);
        ++stats.packages_lost;
        continue;
      }
      values.clear();
      for (OutField f : c->output_fields) values.push_back(FieldValue(f, s, pose, tcp_speed));
      scratch.clear();
      ur_io::rtde::EncodeDataPackage(*c->output, values, c->protocol >= ur_io::rtde::kProtocolV2,
                                     &scratch);
      if (hold) {
        c->held.push_back(scratch);
        continue;
      }
      Queue(c.get(), scratch);
      std::lock_guard<std::mutex> lock(mu);
      ++stats.packages_sent;
    }
  }

  void ReleaseHeld() {
    for (auto& c : rtde_conns) {
      if (c->held.empty() || c->closing) continue;
      std::size_t n = c->held.size();
      for (auto& p : c->held) c->tx.insert(c->tx.end(), p.begin(), p.end());
      c->held.clear();
      FlushTx(c.get());
      std::lock_guard<std::mutex> lock(mu);
      stats.packages_sent += n;
    }
  }

  double FaultClock() const {
    if (!stream_start) return -1.0;
    return std::chrono::duration<double>(Clock::now() - *stream_start).count();
  }

  void FireFaults() {
    double t = FaultClock();
    if (t < 0.0) return;
    if (stale && stale_until > 0.0 && t >= stale_until) {
      stale = false;
      Log("event stale data ends");
    }
    if (hold_until && Clock::now() >= *hold_until) {
      hold_until.reset();
      ReleaseHeld();
      Log("event delayed packages released");
    }
    for (std::size_t i = 0; i < opt.faults.size(); ++i) {
      if (fired[i] || t < opt.faults[i].at_s) continue;
      fired[i] = true;
      const Fault& f = opt.faults[i];
      Log("event fault " + ToString(f));
      {
        std::lock_guard<std::mutex> lock(mu);
        stats.faults_fired.push_back(ToString(f));
      }
      switch (f.kind) {
        case FaultKind::kDisconnect:
          for (auto& c : rtde_conns) CloseRtde(c.get(), "fault injection: disconnect");
          for (auto& c : script_conns) CloseLine(c.get(), "script", "fault injection: disconnect");
          for (auto& c : dashboard_conns) {
            CloseLine(c.get(), "dashboard", "fault injection: disconnect");
          }
          break;
        case FaultKind::kStale:
          stale = true;
          stale_state = published;
          stale_until = f.duration_s > 0.0 ? f.at_s + f.duration_s : 0.0;
          break;
        case FaultKind::kDelay:
          hold_until =
              Clock::now() + std::chrono::microseconds(static_cast<long long>(f.duration_s * 1e6));
          break;
        case FaultKind::kLose:
          lose_remaining += f.count;
          break;
        case FaultKind::kProtectiveStop:
          ProtectiveStop("fault injection");
          break;
      }
    }
  }

  void Tick(bool publish) {
    Integrate();
    ++step;
    timestamp = static_cast<double>(step) * dt;
    SimState s = Snapshot();
    {
      std::lock_guard<std::mutex> lock(mu);
      published = s;
      ++stats.ticks;
    }
    FireFaults();
    if (publish) Publish(stale ? stale_state : s);
  }

  // ---- event loop ----
  void Accept() {
    ur_io::net::Socket s;
    std::string peer;
    while (ur_io::net::Accept(rtde_listener, &s, &peer)) {
      auto c = std::make_unique<RtdeConn>();
      c->id = next_rtde_id++;
      c->sock = std::move(s);
      c->peer = peer;
      c->rx.reserve(2 * ur_io::rtde::kMaxPackageSize);
      Log("rtde[" + std::to_string(c->id) + "] connected from " + peer);
      rtde_conns.push_back(std::move(c));
      std::lock_guard<std::mutex> lock(mu);
      ++stats.rtde_connections;
    }
    while (ur_io::net::Accept(script_listener, &s, &peer)) {
      auto c = std::make_unique<LineConn>();
      c->id = next_script_id++;
      c->sock = std::move(s);
      c->peer = peer;
      Log("script[" + std::to_string(c->id) + "] connected from " + peer);
      script_conns.push_back(std::move(c));
    }
    while (ur_io::net::Accept(dashboard_listener, &s, &peer)) {
      auto c = std::make_unique<LineConn>();
      c->id = next_dashboard_id++;
      c->sock = std::move(s);
      c->peer = peer;
      Log("dashboard[" + std::to_string(c->id) + "] connected from " + peer);
      dashboard_conns.push_back(std::move(c));
      Reply(dashboard_conns.back().get(), std::string(ur_io::dashboard::kBanner));
    }
  }

  template <typename T>
  static void Reap(std::vector<std::unique_ptr<T>>* v) {
    v->erase(std::remove_if(v->begin(), v->end(), [](const auto& c) { return c->closing; }),
             v->end());
  }

  void Run() {
    if (opt.realtime_priority > 0) {
      sched_param sp{};
      sp.sched_priority = std::min(opt.realtime_priority, ::sched_get_priority_max(SCHED_FIFO));
      int rc = ::pthread_setschedparam(::pthread_self(), SCHED_FIFO, &sp);
      Log(rc == 0 ? "event SCHED_FIFO priority " + std::to_string(sp.sched_priority)
                  : "event warning: SCHED_FIFO refused (" + std::string(std::strerror(rc)) +
                        "); ticks run on the default scheduler");
    }
    started_at = Clock::now();
    const auto period =
        std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(dt));
    Clock::time_point next_tick = started_at + period;
    {
      std::lock_guard<std::mutex> lock(mu);
      published = Snapshot();
    }
    std::vector<pollfd> fds;
    while (!stop) {
      Clock::time_point now = Clock::now();
      if (opt.max_runtime_s > 0.0 &&
          std::chrono::duration<double>(now - started_at).count() > opt.max_runtime_s) {
        Log("event max runtime reached");
        break;
      }
      if (now >= next_tick) {
        // Integrate every tick that is due; after a late wake-up only the newest state is
        // published, as a controller short of time does (ur-interface.md §1.5).
        long long due = 1 + (now - next_tick) / period;
        for (long long k = 0; k < due; ++k) Tick(k + 1 == due);
        next_tick += due * period;
        if (due > 1) {
          std::lock_guard<std::mutex> lock(mu);
          stats.overrun_ticks += static_cast<std::uint64_t>(due - 1);
          stats.packages_skipped += static_cast<std::uint64_t>(due - 1);
        }
        continue;
      }
      fds.clear();
      fds.push_back({wake_fd, POLLIN, 0});
      fds.push_back({rtde_listener.fd(), POLLIN, 0});
      fds.push_back({script_listener.fd(), POLLIN, 0});
      fds.push_back({dashboard_listener.fd(), POLLIN, 0});
      for (auto& c : rtde_conns) {
        short ev = POLLIN;
        if (!c->tx.empty()) ev |= POLLOUT;
        fds.push_back({c->sock.fd(), ev, 0});
      }
      for (auto& c : script_conns) fds.push_back({c->sock.fd(), POLLIN, 0});
      for (auto& c : dashboard_conns) fds.push_back({c->sock.fd(), POLLIN, 0});
      Clock::time_point wake = next_tick;
      if (hold_until && *hold_until < wake) wake = *hold_until;
      auto left = std::chrono::duration_cast<std::chrono::nanoseconds>(wake - now);
      timespec ts{static_cast<time_t>(left.count() / 1000000000),
                  static_cast<long>(left.count() % 1000000000)};
      int r = ::ppoll(fds.data(), fds.size(), &ts, nullptr);
      if (r <= 0) {
        if (hold_until && Clock::now() >= *hold_until) FireFaults();
        continue;
      }
      if (fds[0].revents) {
        std::uint64_t v;
        [[maybe_unused]] ssize_t n = ::read(wake_fd, &v, sizeof(v));
      }
      if (fds[1].revents || fds[2].revents || fds[3].revents) Accept();
      std::size_t k = 4;
      std::size_t nr = rtde_conns.size(), ns = script_conns.size(), nd = dashboard_conns.size();
      for (std::size_t i = 0; i < nr && k < fds.size(); ++i, ++k) {
        RtdeConn* c = rtde_conns[i].get();
        if (fds[k].revents & POLLOUT) FlushTx(c);
        if (fds[k].revents & (POLLIN | POLLHUP | POLLERR)) ReadRtde(c);
      }
      for (std::size_t i = 0; i < ns && k < fds.size(); ++i, ++k) {
        if (fds[k].revents) ReadLines(script_conns[i].get(), false);
      }
      for (std::size_t i = 0; i < nd && k < fds.size(); ++i, ++k) {
        if (fds[k].revents) ReadLines(dashboard_conns[i].get(), true);
      }
      Reap(&rtde_conns);
      Reap(&script_conns);
      Reap(&dashboard_conns);
    }
    for (auto& c : rtde_conns) CloseRtde(c.get(), "simulator stopped");
    for (auto& c : script_conns) CloseLine(c.get(), "script", "simulator stopped");
    for (auto& c : dashboard_conns) CloseLine(c.get(), "dashboard", "simulator stopped");
    rtde_conns.clear();
    script_conns.clear();
    dashboard_conns.clear();
  }
};

// ---------------------------------------------------------------------------------------

UrSim::UrSim(Options options) : options_(std::move(options)) {
  std::string why;
  if (!options_.IsValid(&why)) throw std::invalid_argument(why);
}

UrSim::~UrSim() { Stop(); }

bool UrSim::Start(std::string* why) {
  if (thread_.joinable()) return Fail(why, "ur-sim: already started");
  impl_ = std::make_unique<Impl>(options_);
  if (!ur_io::net::ListenTcp(options_.bind_address, options_.rtde_port, &impl_->rtde_listener,
                             &rtde_port_, why) ||
      !ur_io::net::ListenTcp(options_.bind_address, options_.script_port, &impl_->script_listener,
                             &script_port_, why) ||
      !ur_io::net::ListenTcp(options_.bind_address, options_.dashboard_port,
                             &impl_->dashboard_listener, &dashboard_port_, why)) {
    impl_.reset();
    return false;
  }
  impl_->wake_fd = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (impl_->wake_fd < 0) {
    impl_.reset();
    return Fail(why, std::string("ur-sim: eventfd: ") + std::strerror(errno));
  }
  impl_->Log("event ur-sim listening on " + options_.bind_address + ": rtde " +
             std::to_string(rtde_port_) + ", script " + std::to_string(script_port_) +
             ", dashboard " + std::to_string(dashboard_port_) + ", model " +
             std::string(ToString(options_.model)) + ", " + std::to_string(options_.rate_hz) +
             " Hz");
  running_ = true;
  thread_ = std::thread([this] {
    impl_->Run();
    running_ = false;
  });
  return true;
}

void UrSim::Stop() {
  if (impl_) {
    impl_->stop = true;
    std::uint64_t one = 1;
    [[maybe_unused]] ssize_t n = ::write(impl_->wake_fd, &one, sizeof(one));
  }
  Wait();
}

void UrSim::Wait() {
  if (thread_.joinable()) thread_.join();
  if (impl_ && impl_->wake_fd >= 0) {
    ::close(impl_->wake_fd);
    impl_->wake_fd = -1;
  }
}

std::vector<ScriptLogEntry> UrSim::script_log() const {
  if (!impl_) return {};
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->log;
}

SimState UrSim::state() const {
  if (!impl_) return {};
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->published;
}

SimStats UrSim::stats() const {
  if (!impl_) return {};
  std::lock_guard<std::mutex> lock(impl_->mu);
  return impl_->stats;
}

}  // namespace lyapac::ur_sim
