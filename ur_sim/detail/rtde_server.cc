#include "ur_sim/detail/rtde_server.h"

#include <sys/socket.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>

#include "ur_io/rtde/fields.h"

namespace lyapac::ur_sim::detail {

namespace {
using ur_io::rtde::DataType;
using ur_io::rtde::PackageType;
}  // namespace

RtdeServer::RtdeServer(SimClock* clock, Plant* plant)
    : PortServer<RtdeConnection>(clock, "rtde"),
      plant_(plant),
      field_context_(&io_, SimModel(clock->options()), clock->options().rate_hz) {}

// ---- connections ----

void RtdeServer::OnAccepted(RtdeConnection* c) {
  c->rx.reserve(2 * ur_io::rtde::kMaxPackageSize);
  clock_->Locked([](Record& r) { ++r.stats.rtde_connections; });
}

void RtdeServer::OnClosing(RtdeConnection* c) {
  for (auto it = input_owner_.begin(); it != input_owner_.end();) {
    if (it->second == c->id) {
      it = input_owner_.erase(it);
    } else {
      ++it;
    }
  }
}

void RtdeServer::ServeConnection(RtdeConnection* c, short revents) {
  if (revents & (POLLIN | POLLHUP | POLLERR)) Read(c);
}

std::vector<std::uint8_t> RtdeServer::RefusalBytes(int limit) const {
  ur_io::rtde::TextMessage m;
  m.level = ur_io::rtde::MessageLevel::kError;
  m.source = "RTDE";
  m.message = "connection refused: " + std::to_string(limit) +
              " RTDE clients already connected (ur-sim max_clients_per_port)";
  std::vector<std::uint8_t> bytes;
  ur_io::rtde::EncodeTextMessage(m, ur_io::rtde::kProtocolV1, &bytes);
  return bytes;
}

// ---- output ----

void RtdeServer::SendText(RtdeConnection* c, ur_io::rtde::MessageLevel level,
                          const std::string& source, const std::string& message) {
  ur_io::rtde::TextMessage m;
  m.level = level;
  m.source = source.substr(0, 255);
  m.message = message.substr(0, 255);
  std::vector<std::uint8_t> bytes;
  ur_io::rtde::EncodeTextMessage(m, c->protocol, &bytes);
  Send(c, bytes);
}

void RtdeServer::Broadcast(ur_io::rtde::MessageLevel level, const std::string& source,
                           const std::string& message) {
  for (auto& c : conns_) {
    if (!c->closing) SendText(c.get(), level, source, message);
  }
}

void RtdeServer::Publish(const SimState& s, const std::array<double, 6>& pose,
                         const std::array<double, 6>& tcp_speed, bool lose, bool hold) {
  const double rate_hz = clock_->options().rate_hz;
  std::vector<ur_io::rtde::Value> values;
  for (auto& c : conns_) {
    if (c->closing || !c->started || !c->output) continue;
    c->phase += c->output_hz / rate_hz;
    if (c->phase < 1.0 - 1e-9) continue;
    c->phase -= 1.0;
    if (lose) {
      clock_->Locked([](Record& r) { ++r.stats.packages_lost; });
      continue;
    }
    values.clear();
    for (OutField f : c->output_fields) values.push_back(FieldValue(f, s, pose, tcp_speed));
    scratch_.clear();
    ur_io::rtde::EncodeDataPackage(*c->output, values, c->protocol >= ur_io::rtde::kProtocolV2,
                                   &scratch_);
    // Behind a backlog not yet released (the hold ended between this tick's fault check and
    // now), a new package queues too: packages leave in order, never a fresh one before the
    // older ones it would overtake (a client would count those as stale).
    if (hold || !c->held.empty()) {
      c->held.push_back(scratch_);
      continue;
    }
    Send(c.get(), scratch_);
    clock_->Locked([](Record& r) { ++r.stats.packages_sent; });
  }
}

void RtdeServer::ReleaseHeld() {
  for (auto& c : conns_) {
    if (c->held.empty() || c->closing) continue;
    std::size_t n = c->held.size();
    for (auto& p : c->held) c->out.bytes.insert(c->out.bytes.end(), p.begin(), p.end());
    c->held.clear();
    Flush(c.get());
    clock_->Locked([n](Record& r) { r.stats.packages_sent += n; });
  }
}

// ---- input ----

void RtdeServer::Read(RtdeConnection* c) {
  std::array<std::uint8_t, 8192> buf;
  while (!c->closing) {
    ssize_t n = ::recv(c->sock.fd(), buf.data(), buf.size(), MSG_DONTWAIT);
    if (n == 0) return Close(c, "peer closed");
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) break;
      if (errno == EINTR) continue;
      return Close(c, std::string("recv: ") + std::strerror(errno));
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
        SendText(c, ur_io::rtde::MessageLevel::kError, "RTDE", why);
        return Close(c, "malformed stream (garbage dropped): " + why);
      }
      HandleFrame(c, f);
      pos += consumed;
    }
    if (!c->closing) c->rx.erase(c->rx.begin(), c->rx.begin() + pos);
  }
}

void RtdeServer::HandleFrame(RtdeConnection* c, const ur_io::rtde::FrameView& f) {
  std::string why;
  std::vector<std::uint8_t> out;
  switch (f.type) {
    case PackageType::kRequestProtocolVersion:
      OnProtocolVersion(c, f, &why, &out);
      break;
    case PackageType::kGetUrcontrolVersion:
      if (!ur_io::rtde::DecodeEmptyRequest(f, PackageType::kGetUrcontrolVersion, &why)) break;
      ur_io::rtde::EncodeReply(clock_->version(), &out);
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
    case PackageType::kStart:
      OnStart(c, f, &why, &out);
      break;
    case PackageType::kPause:
      OnPause(c, f, &why, &out);
      break;
    case PackageType::kDataPackage:
      OnDataPackage(c, f, &why);
      break;
    case PackageType::kTextMessage:
      OnTextMessage(c, f, &why);
      break;
  }
  if (!why.empty()) {
    Log(*c, "rejected package: " + why);
    SendText(c, ur_io::rtde::MessageLevel::kError, "RTDE", why);
  }
  if (!out.empty()) Send(c, out);
}

void RtdeServer::OnProtocolVersion(RtdeConnection* c, const ur_io::rtde::FrameView& f,
                                   std::string* why, std::vector<std::uint8_t>* out) {
  ur_io::rtde::ProtocolVersionRequest req;
  if (!ur_io::rtde::DecodeRequest(f, &req, why)) return;
  bool ok = req.version == ur_io::rtde::kProtocolV1 || req.version == ur_io::rtde::kProtocolV2;
  if (ok) c->protocol = req.version;
  ur_io::rtde::EncodeAcceptReply(PackageType::kRequestProtocolVersion, {ok}, out);
  Log(*c, "protocol v" + std::to_string(req.version) + (ok ? " accepted" : " refused"));
}

void RtdeServer::OnStart(RtdeConnection* c, const ur_io::rtde::FrameView& f, std::string* why,
                         std::vector<std::uint8_t>* out) {
  if (!ur_io::rtde::DecodeEmptyRequest(f, PackageType::kStart, why)) return;
  bool ok = c->output.has_value();
  if (ok) {
    c->started = true;
    c->phase = 0.0;
    clock_->MarkStreamStart();
  }
  ur_io::rtde::EncodeAcceptReply(PackageType::kStart, {ok}, out);
  Log(*c, std::string("start ") + (ok ? "accepted" : "refused (no output recipe)"));
}

void RtdeServer::OnPause(RtdeConnection* c, const ur_io::rtde::FrameView& f, std::string* why,
                         std::vector<std::uint8_t>* out) {
  if (!ur_io::rtde::DecodeEmptyRequest(f, PackageType::kPause, why)) return;
  c->started = false;
  c->held.clear();
  ur_io::rtde::EncodeAcceptReply(PackageType::kPause, {true}, out);
  Log(*c, "pause");
}

void RtdeServer::OnDataPackage(RtdeConnection* c, const ur_io::rtde::FrameView& f,
                               std::string* why) {
  ur_io::rtde::DataPackage pkg;
  if (!ur_io::rtde::DecodeDataPackage(f, true, c->inputs, &pkg, why)) return;
  const ur_io::rtde::Recipe* r = nullptr;
  for (const auto& in : c->inputs) {
    if (in.id == pkg.recipe_id) r = &in;
  }
  for (std::size_t i = 0; i < r->names.size(); ++i) io_.StoreInput(r->names[i], pkg.values[i]);
  ApplyInputs();
}

void RtdeServer::OnTextMessage(RtdeConnection* c, const ur_io::rtde::FrameView& f,
                               std::string* why) {
  ur_io::rtde::TextMessage m;
  if (!ur_io::rtde::DecodeTextMessage(f, c->protocol, &m, why)) return;
  Log(*c, "message " + std::string(ur_io::rtde::ToString(m.level)) + " " + Escape(m.source) + ": " +
              Escape(m.message));
}

void RtdeServer::SetupOutputs(RtdeConnection* c, const ur_io::rtde::SetupOutputsRequest& req,
                              std::vector<std::uint8_t>* out) {
  const double rate_hz = clock_->options().rate_hz;
  ur_io::rtde::SetupReply reply;
  std::string error;
  double hz = c->protocol >= ur_io::rtde::kProtocolV2 ? req.frequency_hz : rate_hz;
  if (!(hz > 0.0) || hz > rate_hz || !std::isfinite(hz)) {
    error = "output frequency: expected 0 < f <= " + std::to_string(rate_hz) + " Hz, got " +
            std::to_string(hz);
  }
  if (req.names.empty()) error = "output setup: expected at least one field name";
  std::vector<OutField> fields;
  ur_io::rtde::Recipe recipe;
  for (const std::string& n : req.names) {
    std::optional<OutField> f = ServedField(n, clock_->version(), &field_context_);
    std::optional<DataType> t = ur_io::rtde::OutputFieldType(n, clock_->version());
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
    Log(*c, "output recipe " + std::to_string(recipe.id) + " at " + std::to_string(hz) +
                " Hz: " + ur_io::rtde::JoinList(recipe.names));
  } else {
    reply.recipe_id = 0;
    Log(*c, "output setup refused: " + error);
    SendText(c, ur_io::rtde::MessageLevel::kError, "RTDE", error);
  }
  ur_io::rtde::EncodeSetupReply(PackageType::kSetupOutputs, reply, c->protocol, out);
}

void RtdeServer::SetupInputs(RtdeConnection* c, const ur_io::rtde::SetupInputsRequest& req,
                             std::vector<std::uint8_t>* out) {
  ur_io::rtde::SetupReply reply;
  ur_io::rtde::Recipe recipe;
  std::string error;
  if (req.names.empty()) error = "input setup: expected at least one field name";
  for (const std::string& n : req.names) {
    std::optional<DataType> t = ur_io::rtde::InputFieldType(n, clock_->version());
    auto owner = input_owner_.find(n);
    if (!t) {
      reply.types.emplace_back(ur_io::rtde::kNotFound);
      if (error.empty()) error = "input setup: field '" + n + "' not found";
    } else if (owner != input_owner_.end() && owner->second != c->id) {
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
    for (const std::string& n : recipe.names) input_owner_[n] = c->id;
    c->inputs.push_back(recipe);
    Log(*c,
        "input recipe " + std::to_string(recipe.id) + ": " + ur_io::rtde::JoinList(recipe.names));
  } else {
    reply.recipe_id = 0;
    Log(*c, "input setup refused: " + error);
  }
  ur_io::rtde::EncodeSetupReply(PackageType::kSetupInputs, reply, c->protocol, out);
}

void RtdeServer::ApplyInputs() {
  double slider = io_.ApplyMaskedOutputs();
  if (slider >= 0.0) plant_->set_speed_fraction(slider);
}

}  // namespace lyapac::ur_sim::detail
