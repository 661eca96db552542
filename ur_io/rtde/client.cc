#include "ur_io/rtde/client.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>

namespace lyapac::ur_io::rtde {

namespace {

using Clock = std::chrono::steady_clock;

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

double SecondsLeft(Clock::time_point deadline) {
  return std::chrono::duration<double>(deadline - Clock::now()).count();
}

}  // namespace

bool RtdeClient::Options::IsValid(std::string* why) const {
  if (!(connect_timeout_s > 0.0)) return Fail(why, "rtde.connect_timeout_s: expected > 0");
  if (!(reply_timeout_s > 0.0)) return Fail(why, "rtde.reply_timeout_s: expected > 0");
  if (!(send_timeout_s > 0.0)) return Fail(why, "rtde.send_timeout_s: expected > 0");
  return true;
}

bool RtdeClient::Connect(const std::string& host, std::uint16_t port, std::string* why) {
  Close();
  if (!options_.IsValid(why)) return false;
  if (!net::ConnectTcp(host, port, options_.connect_timeout_s, &socket_, why)) return false;
  protocol_ = kProtocolV1;
  tx_.reserve(kMaxPackageSize);
  return true;
}

void RtdeClient::Close() {
  socket_.Close();
  rx_begin_ = rx_end_ = 0;
  inputs_.clear();
  output_ = Recipe{};
}

bool RtdeClient::SendBuffer(std::string* why) {
  net::IoStatus st = net::SendAll(socket_, tx_, options_.send_timeout_s, why);
  tx_.clear();
  if (st != net::IoStatus::kOk) {
    if (why) *why = "rtde: " + *why;
    return false;
  }
  return true;
}

void RtdeClient::Consume(std::size_t n) {
  rx_begin_ += n;
  if (rx_begin_ == rx_end_) rx_begin_ = rx_end_ = 0;
}

net::IoStatus RtdeClient::FillBuffer(double timeout_s, std::string* why) {
  if (rx_end_ == rx_.size()) {
    // Compact: move the incomplete tail to the front (never more than one package).
    std::memmove(rx_.data(), rx_.data() + rx_begin_, rx_end_ - rx_begin_);
    rx_end_ -= rx_begin_;
    rx_begin_ = 0;
  }
  std::size_t got = 0;
  net::IoStatus st =
      net::RecvSome(socket_, std::span<std::uint8_t>(rx_.data() + rx_end_, rx_.size() - rx_end_),
                    std::max(timeout_s, 0.0), &got, why);
  rx_end_ += got;
  return st;
}

bool RtdeClient::AwaitReply(PackageType type, FrameView* frame, std::string* why) {
  Clock::time_point deadline =
      Clock::now() +
      std::chrono::microseconds(static_cast<long long>(options_.reply_timeout_s * 1e6));
  while (true) {
    std::size_t consumed = 0;
    std::string reason;
    FrameStatus fs =
        NextFrame(std::span<const std::uint8_t>(rx_.data() + rx_begin_, rx_end_ - rx_begin_), frame,
                  &consumed, &reason);
    if (fs == FrameStatus::kMalformed) return Fail(why, reason);
    if (fs == FrameStatus::kOk) {
      // The frame's payload stays valid until the next FillBuffer: consume lazily.
      Consume(consumed);
      if (frame->type == type) return true;
      if (frame->type == PackageType::kTextMessage) {
        TextMessage m;
        if (DecodeTextMessage(*frame, protocol_, &m, &reason)) text_.push_back(std::move(m));
        continue;
      }
      if (frame->type == PackageType::kDataPackage) continue;  // stream in flight
      return Fail(why, "rtde: waiting for " + std::string(ToString(type)) + ", got " +
                           std::string(ToString(frame->type)));
    }
    double left = SecondsLeft(deadline);
    if (left <= 0.0) {
      return Fail(why, "rtde: no " + std::string(ToString(type)) + " reply within " +
                           std::to_string(options_.reply_timeout_s) + " s");
    }
    net::IoStatus st = FillBuffer(left, &reason);
    if (st == net::IoStatus::kTimeout) continue;
    if (st != net::IoStatus::kOk) {
      return Fail(why, "rtde: waiting for " + std::string(ToString(type)) + ": " + reason);
    }
  }
}

bool RtdeClient::NegotiateProtocol(std::string* why) {
  for (std::uint16_t v : {kProtocolV2, kProtocolV1}) {
    if (v == kProtocolV1 && !options_.allow_v1) break;
    EncodeRequest(ProtocolVersionRequest{v}, &tx_);
    if (!SendBuffer(why)) return false;
    FrameView f;
    if (!AwaitReply(PackageType::kRequestProtocolVersion, &f, why)) return false;
    AcceptReply reply;
    if (!DecodeAcceptReply(f, PackageType::kRequestProtocolVersion, &reply, why)) return false;
    if (reply.accepted) {
      protocol_ = v;
      return true;
    }
  }
  return Fail(why, options_.allow_v1 ? "rtde: controller refused protocol versions 2 and 1"
                                     : "rtde: controller refused protocol version 2");
}

bool RtdeClient::GetControllerVersion(ControllerVersion* version, std::string* why) {
  EncodeRequestControllerVersion(&tx_);
  if (!SendBuffer(why)) return false;
  FrameView f;
  return AwaitReply(PackageType::kGetUrcontrolVersion, &f, why) && DecodeReply(f, version, why);
}

namespace {
// The recipe a setup reply describes; fails naming every field whose type the controller
// rejected (NOT_FOUND, IN_USE, …).
bool RecipeFromReply(const std::vector<std::string>& names, const SetupReply& reply,
                     const std::string& what, Recipe* r, std::string* why) {
  r->id = reply.recipe_id;
  std::string bad;
  for (std::size_t i = 0; i < names.size(); ++i) {
    std::optional<DataType> t = DataTypeFromString(reply.types[i]);
    if (!t) {
      bad += (bad.empty() ? "" : ", ") + names[i] + " (" + reply.types[i] + ")";
      continue;
    }
    r->names.push_back(names[i]);
    r->types.push_back(*t);
  }
  if (!bad.empty()) return Fail(why, what + ": controller rejected " + bad);
  return true;
}
}  // namespace

bool RtdeClient::SetupOutputs(const std::vector<std::string>& names, double frequency_hz,
                              Recipe* recipe, std::string* why) {
  if (names.empty()) return Fail(why, "rtde outputs: expected at least one field name");
  EncodeRequest(SetupOutputsRequest{frequency_hz, names}, protocol_, &tx_);
  if (!SendBuffer(why)) return false;
  FrameView f;
  SetupReply reply;
  if (!AwaitReply(PackageType::kSetupOutputs, &f, why) ||
      !DecodeSetupReply(f, PackageType::kSetupOutputs, protocol_, &reply, why)) {
    return false;
  }
  if (reply.types.size() != names.size()) {
    return Fail(why, "rtde outputs: asked for " + std::to_string(names.size()) +
                         " fields, the reply lists " + std::to_string(reply.types.size()) +
                         " types");
  }
  Recipe r;
  if (!RecipeFromReply(names, reply, "rtde outputs", &r, why)) return false;
  if (protocol_ >= kProtocolV2 && r.id == 0) {
    return Fail(why, "rtde outputs: controller answered recipe id 0 (setup refused)");
  }
  output_ = r;
  *recipe = r;
  return true;
}

bool RtdeClient::SetupInputs(const std::vector<std::string>& names, Recipe* recipe,
                             std::string* why) {
  if (names.empty()) return Fail(why, "rtde inputs: expected at least one field name");
  EncodeRequest(SetupInputsRequest{names}, &tx_);
  if (!SendBuffer(why)) return false;
  FrameView f;
  SetupReply reply;
  if (!AwaitReply(PackageType::kSetupInputs, &f, why) ||
      !DecodeSetupReply(f, PackageType::kSetupInputs, protocol_, &reply, why)) {
    return false;
  }
  if (reply.types.size() != names.size()) {
    return Fail(why, "rtde inputs: asked for " + std::to_string(names.size()) +
                         " fields, the reply lists " + std::to_string(reply.types.size()));
  }
  Recipe r;
  if (!RecipeFromReply(names, reply, "rtde inputs", &r, why)) return false;
  if (r.id == 0) return Fail(why, "rtde inputs: controller answered recipe id 0");
  inputs_.push_back(r);
  *recipe = r;
  return true;
}

bool RtdeClient::AwaitAccepted(PackageType type, const char* name, std::string* why) {
  if (!SendBuffer(why)) return false;
  FrameView f;
  AcceptReply reply;
  if (!AwaitReply(type, &f, why) || !DecodeAcceptReply(f, type, &reply, why)) return false;
  if (!reply.accepted) return Fail(why, std::string("rtde: controller refused ") + name);
  return true;
}

bool RtdeClient::Start(std::string* why) {
  EncodeRequestStart(&tx_);
  return AwaitAccepted(PackageType::kStart, "START", why);
}

bool RtdeClient::Pause(std::string* why) {
  EncodeRequestPause(&tx_);
  return AwaitAccepted(PackageType::kPause, "PAUSE", why);
}

RtdeClient::Receive RtdeClient::ReceiveLatest(double timeout_s, DataPackage* out, int* skipped,
                                              std::string* why) {
  *skipped = 0;
  int got = 0;
  Clock::time_point deadline =
      Clock::now() +
      std::chrono::microseconds(static_cast<long long>(std::max(timeout_s, 0.0) * 1e6));
  std::span<const Recipe> recipes(&output_, 1);
  while (true) {
    // Consume every complete package already buffered.
    while (true) {
      FrameView f;
      std::size_t consumed = 0;
      FrameStatus fs =
          NextFrame(std::span<const std::uint8_t>(rx_.data() + rx_begin_, rx_end_ - rx_begin_), &f,
                    &consumed, why);
      if (fs == FrameStatus::kMalformed) return Receive::kMalformed;
      if (fs == FrameStatus::kNeedMore) break;
      if (f.type == PackageType::kDataPackage) {
        if (!DecodeDataPackage(f, protocol_ >= kProtocolV2, recipes, out, why)) {
          return Receive::kMalformed;
        }
        if (got) ++*skipped;
        ++got;
      } else if (f.type == PackageType::kTextMessage) {
        TextMessage m;
        std::string reason;
        if (DecodeTextMessage(f, protocol_, &m, &reason)) text_.push_back(std::move(m));
      }
      Consume(consumed);
    }
    if (got) return Receive::kData;
    // Even with the deadline passed, look at the socket once (without waiting): data that
    // arrived while this thread was not scheduled is not a timeout.
    double left = SecondsLeft(deadline);
    net::IoStatus st = FillBuffer(std::max(left, 0.0), why);
    if (st == net::IoStatus::kTimeout) {
      if (left > 0.0) continue;
      if (why) *why = "rtde: no data package within " + std::to_string(timeout_s) + " s";
      return Receive::kTimeout;
    }
    if (st == net::IoStatus::kClosed) return Receive::kClosed;
    if (st != net::IoStatus::kOk) return Receive::kError;
  }
}

bool RtdeClient::SendInputs(const Recipe& recipe, std::span<const Value> values, std::string* why) {
  EncodeDataPackage(recipe, values, /*with_recipe_id=*/true, &tx_);
  return SendBuffer(why);
}

bool RtdeClient::SendText(const TextMessage& message, std::string* why) {
  EncodeTextMessage(message, protocol_, &tx_);
  return SendBuffer(why);
}

}  // namespace lyapac::ur_io::rtde
