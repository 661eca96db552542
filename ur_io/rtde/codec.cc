#include "ur_io/rtde/codec.h"

#include <bit>
#include <cstring>
#include <stdexcept>

namespace lyapac::ur_io::rtde {

namespace {

// Big-endian primitive writes (§1.1: every field is network order).
void PutU8(std::uint8_t v, std::vector<std::uint8_t>* out) { out->push_back(v); }
void PutU16(std::uint16_t v, std::vector<std::uint8_t>* out) {
  out->push_back(static_cast<std::uint8_t>(v >> 8));
  out->push_back(static_cast<std::uint8_t>(v));
}
void PutU32(std::uint32_t v, std::vector<std::uint8_t>* out) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<std::uint8_t>(v >> s));
}
void PutU64(std::uint64_t v, std::vector<std::uint8_t>* out) {
  for (int s = 56; s >= 0; s -= 8) out->push_back(static_cast<std::uint8_t>(v >> s));
}
void PutDouble(double v, std::vector<std::uint8_t>* out) {
  PutU64(std::bit_cast<std::uint64_t>(v), out);
}
void PutBytes(std::string_view s, std::vector<std::uint8_t>* out) {
  out->insert(out->end(), s.begin(), s.end());
}

// Bounds-checked big-endian reader over a span: every Get fails instead of reading past the
// end, and the failure is sticky.
class Reader {
 public:
  explicit Reader(std::span<const std::uint8_t> data) : data_(data) {}
  bool ok() const { return ok_; }
  std::size_t remaining() const { return ok_ ? data_.size() - pos_ : 0; }
  std::uint8_t U8() {
    if (!Need(1)) return 0;
    return data_[pos_++];
  }
  std::uint16_t U16() {
    if (!Need(2)) return 0;
    std::uint16_t v = static_cast<std::uint16_t>((data_[pos_] << 8) | data_[pos_ + 1]);
    pos_ += 2;
    return v;
  }
  std::uint32_t U32() {
    if (!Need(4)) return 0;
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v = (v << 8) | data_[pos_ + i];
    pos_ += 4;
    return v;
  }
  std::uint64_t U64() {
    if (!Need(8)) return 0;
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v = (v << 8) | data_[pos_ + i];
    pos_ += 8;
    return v;
  }
  double Double() { return std::bit_cast<double>(U64()); }
  std::string Bytes(std::size_t n) {
    if (!Need(n)) return {};
    std::string s(reinterpret_cast<const char*>(data_.data() + pos_), n);
    pos_ += n;
    return s;
  }
  std::string Rest() { return Bytes(remaining()); }

 private:
  bool Need(std::size_t n) {
    if (!ok_ || data_.size() - pos_ < n) {
      ok_ = false;
      return false;
    }
    return true;
  }
  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
  bool ok_ = true;
};

bool Fail(std::string* why, std::string msg) {
  if (why) *why = std::move(msg);
  return false;
}

// Starts a package: reserves the header, to be patched by Finish.
std::size_t Begin(PackageType type, std::vector<std::uint8_t>* out) {
  std::size_t start = out->size();
  PutU16(0, out);
  PutU8(static_cast<std::uint8_t>(type), out);
  return start;
}

void Finish(std::size_t start, std::vector<std::uint8_t>* out) {
  std::size_t size = out->size() - start;
  if (size > kMaxPackageSize) {
    out->resize(start);
    throw std::invalid_argument("rtde: package of " + std::to_string(size) +
                                " bytes exceeds the limit of " + std::to_string(kMaxPackageSize));
  }
  (*out)[start] = static_cast<std::uint8_t>(size >> 8);
  (*out)[start + 1] = static_cast<std::uint8_t>(size);
}

std::string Name(PackageType t) { return std::string(ToString(t)); }

bool CheckType(const FrameView& frame, PackageType expected, std::string* why) {
  if (frame.type != expected) {
    return Fail(why, "rtde: expected a " + Name(expected) + " package, got " + Name(frame.type));
  }
  return true;
}

bool CheckExact(const FrameView& frame, std::size_t expected, std::string* why) {
  if (frame.payload.size() != expected) {
    return Fail(why, "rtde: " + Name(frame.type) + " payload: expected " +
                         std::to_string(expected) + " bytes, got " +
                         std::to_string(frame.payload.size()));
  }
  return true;
}

void PutValue(const Value& v, std::vector<std::uint8_t>* out) {
  std::visit(
      [out](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>) {
          PutU8(x ? 1 : 0, out);
        } else if constexpr (std::is_same_v<T, std::uint8_t>) {
          PutU8(x, out);
        } else if constexpr (std::is_same_v<T, std::uint32_t>) {
          PutU32(x, out);
        } else if constexpr (std::is_same_v<T, std::uint64_t>) {
          PutU64(x, out);
        } else if constexpr (std::is_same_v<T, std::int32_t>) {
          PutU32(static_cast<std::uint32_t>(x), out);
        } else if constexpr (std::is_same_v<T, double>) {
          PutDouble(x, out);
        } else if constexpr (std::is_same_v<T, std::array<double, 3>> ||
                             std::is_same_v<T, std::array<double, 6>>) {
          for (double d : x) PutDouble(d, out);
        } else if constexpr (std::is_same_v<T, std::array<std::int32_t, 6>>) {
          for (std::int32_t d : x) PutU32(static_cast<std::uint32_t>(d), out);
        } else {
          for (std::uint32_t d : x) PutU32(d, out);
        }
      },
      v);
}

// Reads a value of `type` into *v, reusing its alternative when it already has the type.
void GetValue(DataType type, Reader* r, Value* v) {
  switch (type) {
    case DataType::kBool:
      *v = r->U8() != 0;
      return;
    case DataType::kUint8:
      *v = r->U8();
      return;
    case DataType::kUint32:
      *v = r->U32();
      return;
    case DataType::kUint64:
      *v = r->U64();
      return;
    case DataType::kInt32:
      *v = static_cast<std::int32_t>(r->U32());
      return;
    case DataType::kDouble:
      *v = r->Double();
      return;
    case DataType::kVector3d: {
      std::array<double, 3> a;
      for (double& d : a) d = r->Double();
      *v = a;
      return;
    }
    case DataType::kVector6d: {
      std::array<double, 6> a;
      for (double& d : a) d = r->Double();
      *v = a;
      return;
    }
    case DataType::kVector6Int32: {
      std::array<std::int32_t, 6> a;
      for (std::int32_t& d : a) d = static_cast<std::int32_t>(r->U32());
      *v = a;
      return;
    }
    case DataType::kVector6Uint32: {
      std::array<std::uint32_t, 6> a;
      for (std::uint32_t& d : a) d = r->U32();
      *v = a;
      return;
    }
  }
}

constexpr std::array<std::string_view, 10> kTypeNames = {
    "BOOL",   "UINT8",    "UINT32",   "UINT64",       "INT32",
    "DOUBLE", "VECTOR3D", "VECTOR6D", "VECTOR6INT32", "VECTOR6UINT32"};

}  // namespace

std::string_view ToString(PackageType type) {
  switch (type) {
    case PackageType::kRequestProtocolVersion:
      return "REQUEST_PROTOCOL_VERSION";
    case PackageType::kGetUrcontrolVersion:
      return "GET_URCONTROL_VERSION";
    case PackageType::kTextMessage:
      return "TEXT_MESSAGE";
    case PackageType::kDataPackage:
      return "DATA_PACKAGE";
    case PackageType::kSetupOutputs:
      return "CONTROL_PACKAGE_SETUP_OUTPUTS";
    case PackageType::kSetupInputs:
      return "CONTROL_PACKAGE_SETUP_INPUTS";
    case PackageType::kStart:
      return "CONTROL_PACKAGE_START";
    case PackageType::kPause:
      return "CONTROL_PACKAGE_PAUSE";
  }
  return "UNKNOWN";
}

std::optional<PackageType> PackageTypeFromByte(std::uint8_t byte) {
  switch (byte) {
    case 86:
    case 118:
    case 77:
    case 85:
    case 79:
    case 73:
    case 83:
    case 80:
      return static_cast<PackageType>(byte);
    default:
      return std::nullopt;
  }
}

PackageType PackageTypeFromString(std::string_view name) {
  for (std::uint8_t b : {86, 118, 77, 85, 79, 73, 83, 80}) {
    PackageType t = static_cast<PackageType>(b);
    if (ToString(t) == name) return t;
  }
  throw std::invalid_argument("rtde package type: expected a name such as DATA_PACKAGE, got '" +
                              std::string(name) + "'");
}

std::string_view ToString(DataType type) { return kTypeNames[static_cast<std::size_t>(type)]; }

std::optional<DataType> DataTypeFromString(std::string_view name) {
  for (std::size_t i = 0; i < kTypeNames.size(); ++i) {
    if (kTypeNames[i] == name) return static_cast<DataType>(i);
  }
  return std::nullopt;
}

std::size_t WireSize(DataType type) {
  switch (type) {
    case DataType::kBool:
    case DataType::kUint8:
      return 1;
    case DataType::kUint32:
    case DataType::kInt32:
      return 4;
    case DataType::kUint64:
    case DataType::kDouble:
      return 8;
    case DataType::kVector3d:
      return 24;
    case DataType::kVector6d:
      return 48;
    case DataType::kVector6Int32:
    case DataType::kVector6Uint32:
      return 24;
  }
  return 0;
}

DataType TypeOf(const Value& value) { return static_cast<DataType>(value.index()); }

Value ZeroValue(DataType type) {
  switch (type) {
    case DataType::kBool:
      return false;
    case DataType::kUint8:
      return std::uint8_t{0};
    case DataType::kUint32:
      return std::uint32_t{0};
    case DataType::kUint64:
      return std::uint64_t{0};
    case DataType::kInt32:
      return std::int32_t{0};
    case DataType::kDouble:
      return 0.0;
    case DataType::kVector3d:
      return std::array<double, 3>{};
    case DataType::kVector6d:
      return std::array<double, 6>{};
    case DataType::kVector6Int32:
      return std::array<std::int32_t, 6>{};
    case DataType::kVector6Uint32:
      return std::array<std::uint32_t, 6>{};
  }
  return false;
}

std::string_view ToString(MessageLevel level) {
  switch (level) {
    case MessageLevel::kException:
      return "EXCEPTION";
    case MessageLevel::kError:
      return "ERROR";
    case MessageLevel::kWarning:
      return "WARNING";
    case MessageLevel::kInfo:
      return "INFO";
  }
  return "UNKNOWN";
}

std::size_t Recipe::FieldBytes() const {
  std::size_t n = 0;
  for (DataType t : types) n += WireSize(t);
  return n;
}

int Recipe::IndexOf(std::string_view name) const {
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == name) return static_cast<int>(i);
  }
  return -1;
}

FrameStatus NextFrame(std::span<const std::uint8_t> stream, FrameView* frame, std::size_t* consumed,
                      std::string* why) {
  if (stream.size() < kHeaderSize) return FrameStatus::kNeedMore;
  std::size_t size = (static_cast<std::size_t>(stream[0]) << 8) | stream[1];
  if (size < kHeaderSize) {
    Fail(why, "rtde: package size " + std::to_string(size) + " is below the 3-byte header");
    return FrameStatus::kMalformed;
  }
  if (size > kMaxPackageSize) {
    Fail(why, "rtde: package size " + std::to_string(size) + " exceeds the limit of " +
                  std::to_string(kMaxPackageSize));
    return FrameStatus::kMalformed;
  }
  std::optional<PackageType> type = PackageTypeFromByte(stream[2]);
  if (!type) {
    Fail(why, "rtde: unknown package type byte " + std::to_string(stream[2]));
    return FrameStatus::kMalformed;
  }
  if (stream.size() < size) return FrameStatus::kNeedMore;
  frame->type = *type;
  frame->payload = stream.subspan(kHeaderSize, size - kHeaderSize);
  *consumed = size;
  return FrameStatus::kOk;
}

bool ParseSingleFrame(std::span<const std::uint8_t> buffer, FrameView* frame, std::string* why) {
  std::size_t consumed = 0;
  switch (NextFrame(buffer, frame, &consumed, why)) {
    case FrameStatus::kMalformed:
      return false;
    case FrameStatus::kNeedMore: {
      if (buffer.size() < kHeaderSize) {
        return Fail(why,
                    "rtde: truncated header: " + std::to_string(buffer.size()) + " of 3 bytes");
      }
      std::size_t size = (static_cast<std::size_t>(buffer[0]) << 8) | buffer[1];
      return Fail(why, "rtde: truncated package: header says " + std::to_string(size) +
                           " bytes, buffer holds " + std::to_string(buffer.size()));
    }
    case FrameStatus::kOk:
      break;
  }
  if (consumed != buffer.size()) {
    return Fail(why, "rtde: " + std::to_string(buffer.size() - consumed) +
                         " trailing bytes after a " + Name(frame->type) + " package");
  }
  return true;
}

// ---------------------------------------------------------------------------------------
// Encoding.

void EncodeRequest(const ProtocolVersionRequest& msg, std::vector<std::uint8_t>* out) {
  std::size_t s = Begin(PackageType::kRequestProtocolVersion, out);
  PutU16(msg.version, out);
  Finish(s, out);
}

void EncodeRequestControllerVersion(std::vector<std::uint8_t>* out) {
  Finish(Begin(PackageType::kGetUrcontrolVersion, out), out);
}

void EncodeRequest(const SetupOutputsRequest& msg, std::uint16_t protocol,
                   std::vector<std::uint8_t>* out) {
  std::size_t s = Begin(PackageType::kSetupOutputs, out);
  if (protocol >= kProtocolV2) PutDouble(msg.frequency_hz, out);
  PutBytes(JoinList(msg.names), out);
  Finish(s, out);
}

void EncodeRequest(const SetupInputsRequest& msg, std::vector<std::uint8_t>* out) {
  std::size_t s = Begin(PackageType::kSetupInputs, out);
  PutBytes(JoinList(msg.names), out);
  Finish(s, out);
}

void EncodeRequestStart(std::vector<std::uint8_t>* out) {
  Finish(Begin(PackageType::kStart, out), out);
}

void EncodeRequestPause(std::vector<std::uint8_t>* out) {
  Finish(Begin(PackageType::kPause, out), out);
}

void EncodeAcceptReply(PackageType type, const AcceptReply& msg, std::vector<std::uint8_t>* out) {
  if (type != PackageType::kRequestProtocolVersion && type != PackageType::kStart &&
      type != PackageType::kPause) {
    throw std::invalid_argument("rtde: accept reply: expected type V, S or P, got " + Name(type));
  }
  std::size_t s = Begin(type, out);
  PutU8(msg.accepted ? 1 : 0, out);
  Finish(s, out);
}

void EncodeReply(const ControllerVersion& msg, std::vector<std::uint8_t>* out) {
  std::size_t s = Begin(PackageType::kGetUrcontrolVersion, out);
  PutU32(msg.major, out);
  PutU32(msg.minor, out);
  PutU32(msg.bugfix, out);
  PutU32(msg.build, out);
  Finish(s, out);
}

void EncodeSetupReply(PackageType type, const SetupReply& msg, std::uint16_t protocol,
                      std::vector<std::uint8_t>* out) {
  if (type != PackageType::kSetupOutputs && type != PackageType::kSetupInputs) {
    throw std::invalid_argument("rtde: setup reply: expected type O or I, got " + Name(type));
  }
  std::size_t s = Begin(type, out);
  if (type == PackageType::kSetupInputs || protocol >= kProtocolV2) PutU8(msg.recipe_id, out);
  PutBytes(JoinList(msg.types), out);
  Finish(s, out);
}

void EncodeTextMessage(const TextMessage& msg, std::uint16_t protocol,
                       std::vector<std::uint8_t>* out) {
  std::size_t s = Begin(PackageType::kTextMessage, out);
  if (protocol >= kProtocolV2) {
    if (msg.message.size() > 255 || msg.source.size() > 255) {
      out->resize(s);
      throw std::invalid_argument(
          "rtde: text message: message and source must be at most 255 "
          "bytes each, got " +
          std::to_string(msg.message.size()) + " and " + std::to_string(msg.source.size()));
    }
    PutU8(static_cast<std::uint8_t>(msg.message.size()), out);
    PutBytes(msg.message, out);
    PutU8(static_cast<std::uint8_t>(msg.source.size()), out);
    PutBytes(msg.source, out);
    PutU8(static_cast<std::uint8_t>(msg.level), out);
  } else {
    PutU8(static_cast<std::uint8_t>(msg.level), out);
    PutBytes(msg.message, out);
  }
  Finish(s, out);
}

void EncodeDataPackage(const Recipe& recipe, std::span<const Value> values, bool with_recipe_id,
                       std::vector<std::uint8_t>* out) {
  if (values.size() != recipe.types.size()) {
    throw std::invalid_argument("rtde: data package for recipe " + std::to_string(recipe.id) +
                                ": expected " + std::to_string(recipe.types.size()) +
                                " values, got " + std::to_string(values.size()));
  }
  std::size_t s = Begin(PackageType::kDataPackage, out);
  if (with_recipe_id) PutU8(recipe.id, out);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (TypeOf(values[i]) != recipe.types[i]) {
      out->resize(s);
      throw std::invalid_argument("rtde: data package field '" + recipe.names[i] + "': expected " +
                                  std::string(ToString(recipe.types[i])) + ", got " +
                                  std::string(ToString(TypeOf(values[i]))));
    }
    PutValue(values[i], out);
  }
  Finish(s, out);
}

// ---------------------------------------------------------------------------------------
// Decoding.

bool DecodeRequest(const FrameView& frame, ProtocolVersionRequest* msg, std::string* why) {
  if (!CheckType(frame, PackageType::kRequestProtocolVersion, why) || !CheckExact(frame, 2, why)) {
    return false;
  }
  Reader r(frame.payload);
  msg->version = r.U16();
  return true;
}

bool DecodeRequest(const FrameView& frame, std::uint16_t protocol, SetupOutputsRequest* msg,
                   std::string* why) {
  if (!CheckType(frame, PackageType::kSetupOutputs, why)) return false;
  Reader r(frame.payload);
  if (protocol >= kProtocolV2) {
    if (frame.payload.size() < 8) {
      return Fail(why, "rtde: " + Name(frame.type) +
                           " payload: expected an 8-byte frequency, got " +
                           std::to_string(frame.payload.size()) + " bytes");
    }
    msg->frequency_hz = r.Double();
  } else {
    msg->frequency_hz = 0.0;
  }
  msg->names = SplitList(r.Rest());
  return true;
}

bool DecodeRequest(const FrameView& frame, SetupInputsRequest* msg, std::string* why) {
  if (!CheckType(frame, PackageType::kSetupInputs, why)) return false;
  Reader r(frame.payload);
  msg->names = SplitList(r.Rest());
  return true;
}

bool DecodeEmptyRequest(const FrameView& frame, PackageType expected, std::string* why) {
  return CheckType(frame, expected, why) && CheckExact(frame, 0, why);
}

bool DecodeAcceptReply(const FrameView& frame, PackageType expected, AcceptReply* msg,
                       std::string* why) {
  if (!CheckType(frame, expected, why) || !CheckExact(frame, 1, why)) return false;
  msg->accepted = frame.payload[0] != 0;
  return true;
}

bool DecodeReply(const FrameView& frame, ControllerVersion* msg, std::string* why) {
  if (!CheckType(frame, PackageType::kGetUrcontrolVersion, why) || !CheckExact(frame, 16, why)) {
    return false;
  }
  Reader r(frame.payload);
  msg->major = r.U32();
  msg->minor = r.U32();
  msg->bugfix = r.U32();
  msg->build = r.U32();
  return true;
}

bool DecodeSetupReply(const FrameView& frame, PackageType expected, std::uint16_t protocol,
                      SetupReply* msg, std::string* why) {
  if (!CheckType(frame, expected, why)) return false;
  Reader r(frame.payload);
  bool with_id = expected == PackageType::kSetupInputs || protocol >= kProtocolV2;
  if (with_id) {
    if (frame.payload.empty()) {
      return Fail(why, "rtde: " + Name(frame.type) + " reply: missing the recipe id byte");
    }
    msg->recipe_id = r.U8();
  } else {
    msg->recipe_id = 1;
  }
  msg->types = SplitList(r.Rest());
  return true;
}

bool DecodeTextMessage(const FrameView& frame, std::uint16_t protocol, TextMessage* msg,
                       std::string* why) {
  if (!CheckType(frame, PackageType::kTextMessage, why)) return false;
  Reader r(frame.payload);
  std::uint8_t level = 0;
  if (protocol >= kProtocolV2) {
    std::size_t n = r.U8();
    msg->message = r.Bytes(n);
    std::size_t m = r.U8();
    msg->source = r.Bytes(m);
    level = r.U8();
    if (!r.ok()) {
      return Fail(why, "rtde: TEXT_MESSAGE: lengths exceed the " +
                           std::to_string(frame.payload.size()) + "-byte payload");
    }
    if (r.remaining() != 0) {
      return Fail(why, "rtde: TEXT_MESSAGE: " + std::to_string(r.remaining()) + " trailing bytes");
    }
  } else {
    level = r.U8();
    if (!r.ok()) return Fail(why, "rtde: TEXT_MESSAGE: empty payload, expected a level byte");
    msg->source.clear();
    msg->message = r.Rest();
  }
  if (level > 3) {
    return Fail(why, "rtde: TEXT_MESSAGE: level expected 0..3, got " + std::to_string(level));
  }
  msg->level = static_cast<MessageLevel>(level);
  return true;
}

bool DecodeDataPackage(const FrameView& frame, bool with_recipe_id, std::span<const Recipe> recipes,
                       DataPackage* msg, std::string* why) {
  if (!CheckType(frame, PackageType::kDataPackage, why)) return false;
  Reader r(frame.payload);
  const Recipe* recipe = nullptr;
  if (with_recipe_id) {
    if (frame.payload.empty()) return Fail(why, "rtde: DATA_PACKAGE: missing the recipe id byte");
    std::uint8_t id = r.U8();
    for (const Recipe& c : recipes) {
      if (c.id == id) recipe = &c;
    }
    if (!recipe) {
      return Fail(why, "rtde: DATA_PACKAGE: unknown recipe id " + std::to_string(id));
    }
  } else {
    if (recipes.size() != 1) {
      return Fail(why, "rtde: DATA_PACKAGE without recipe id: expected exactly one recipe, have " +
                           std::to_string(recipes.size()));
    }
    recipe = &recipes[0];
  }
  std::size_t expected = recipe->FieldBytes();
  if (r.remaining() != expected) {
    return Fail(why, "rtde: DATA_PACKAGE for recipe " + std::to_string(recipe->id) + ": expected " +
                         std::to_string(expected) + " field bytes, got " +
                         std::to_string(r.remaining()));
  }
  msg->recipe_id = recipe->id;
  msg->values.resize(recipe->types.size());
  for (std::size_t i = 0; i < recipe->types.size(); ++i) {
    GetValue(recipe->types[i], &r, &msg->values[i]);
  }
  return r.ok();
}

std::vector<std::string> SplitList(std::string_view list) {
  std::vector<std::string> out;
  if (list.empty()) return out;
  std::size_t start = 0;
  while (true) {
    std::size_t comma = list.find(',', start);
    if (comma == std::string_view::npos) {
      if (start < list.size()) out.emplace_back(list.substr(start));
      break;
    }
    out.emplace_back(list.substr(start, comma - start));
    start = comma + 1;
    if (start == list.size()) break;  // trailing comma (SDU ur_rtde)
  }
  return out;
}

std::string JoinList(std::span<const std::string> names) {
  std::string s;
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (i) s += ',';
    s += names[i];
  }
  return s;
}

}  // namespace lyapac::ur_io::rtde
