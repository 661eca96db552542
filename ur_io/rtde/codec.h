#pragma once
/// RTDE (Real-Time Data Exchange) wire codec, client and server side: package framing,
/// big-endian (de)serialisation of every RTDE data type, recipes, and one typed message per
/// package kind and direction (ur-interface.md §1). The parser never reads past the buffer it
/// is given and rejects malformed packages with a reason instead of throwing.

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace lyapac::ur_io::rtde {

/// Package type byte (§1.2); the same code is used for a request and its reply.
enum class PackageType : std::uint8_t {
  kRequestProtocolVersion = 86,  // 'V'
  kGetUrcontrolVersion = 118,    // 'v'
  kTextMessage = 77,             // 'M'
  kDataPackage = 85,             // 'U'
  kSetupOutputs = 79,            // 'O'
  kSetupInputs = 73,             // 'I'
  kStart = 83,                   // 'S'
  kPause = 80,                   // 'P'
};
/// "REQUEST_PROTOCOL_VERSION", ... (the RTDE guide's names without the RTDE_ prefix).
std::string_view ToString(PackageType type);
/// The package type for a wire byte, or nullopt for an unknown byte.
std::optional<PackageType> PackageTypeFromByte(std::uint8_t byte);
/// Parses a name produced by ToString; throws std::invalid_argument naming the value.
PackageType PackageTypeFromString(std::string_view name);

/// Bytes of the package header: uint16 size (counting the header) + uint8 type (§1.1).
inline constexpr std::size_t kHeaderSize = 3;
/// Largest package this codec accepts or produces [bytes]. The recipe name list is limited
/// to 2048 bytes (§1.5); the largest data package of the supported fields is below 4 KiB.
inline constexpr std::size_t kMaxPackageSize = 4096;
/// Protocol versions this codec speaks.
inline constexpr std::uint16_t kProtocolV1 = 1;
inline constexpr std::uint16_t kProtocolV2 = 2;

/// RTDE data types (§1.3), in the order of the Value alternatives; kString only appears in
/// text messages and name/type lists, never in a recipe.
enum class DataType {
  kBool,
  kUint8,
  kUint32,
  kUint64,
  kInt32,
  kDouble,
  kVector3d,
  kVector6d,
  kVector6Int32,
  kVector6Uint32,
};
/// "BOOL", "UINT8", ..., "VECTOR6UINT32" (the wire names used in setup replies).
std::string_view ToString(DataType type);
/// Wire name to type; nullopt for an unknown name (including NOT_FOUND / IN_USE).
std::optional<DataType> DataTypeFromString(std::string_view name);
/// Serialised size of one value [bytes].
std::size_t WireSize(DataType type);

/// Special entries of a setup reply's type list (§1.3).
inline constexpr std::string_view kNotFound = "NOT_FOUND";
inline constexpr std::string_view kInUse = "IN_USE";

/// One RTDE value; the alternative index equals static_cast<int>(DataType).
using Value = std::variant<bool, std::uint8_t, std::uint32_t, std::uint64_t, std::int32_t, double,
                           std::array<double, 3>, std::array<double, 6>,
                           std::array<std::int32_t, 6>, std::array<std::uint32_t, 6>>;
/// The type of a value.
DataType TypeOf(const Value& value);
/// A zero value of a type.
Value ZeroValue(DataType type);

/// Text message severity (§1.2).
enum class MessageLevel : std::uint8_t { kException = 0, kError = 1, kWarning = 2, kInfo = 3 };
/// "EXCEPTION", "ERROR", "WARNING", "INFO".
std::string_view ToString(MessageLevel level);

/// A recipe: an id (1..255; the id byte of its data packages) and its fields in order.
struct Recipe {
  std::uint8_t id = 0;
  std::vector<std::string> names;
  std::vector<DataType> types;  ///< same length as names
  /// Bytes of one data package payload without the recipe id byte.
  std::size_t FieldBytes() const;
  /// Index of a field by name, or -1.
  int IndexOf(std::string_view name) const;
};

// ---------------------------------------------------------------------------------------
// Typed messages. "Request": client -> controller; "Reply": controller -> client.

/// 'V' request: the protocol version the client asks for.
struct ProtocolVersionRequest {
  std::uint16_t version = kProtocolV2;
};
/// 'V', 'S', 'P' reply: one accepted byte.
struct AcceptReply {
  bool accepted = false;
};
/// 'v' reply: the controller (URControl) version.
struct ControllerVersion {
  std::uint32_t major = 0;
  std::uint32_t minor = 0;
  std::uint32_t bugfix = 0;
  std::uint32_t build = 0;
};
/// 'M' in either direction. v1 carries only level and message.
struct TextMessage {
  std::string message;
  std::string source;
  MessageLevel level = MessageLevel::kInfo;
};
/// 'O' request. v1 has no frequency field.
struct SetupOutputsRequest {
  double frequency_hz = 125.0;  ///< output rate; 0 < f <= the controller's rate
  std::vector<std::string> names;
};
/// 'I' request.
struct SetupInputsRequest {
  std::vector<std::string> names;
};
/// 'O' / 'I' reply: recipe id (absent on the wire for v1 'O') and one type name per
/// requested field (a DataType name, NOT_FOUND or IN_USE).
struct SetupReply {
  std::uint8_t recipe_id = 0;
  std::vector<std::string> types;
};
/// 'U' in either direction: a recipe id and the recipe's values in order.
struct DataPackage {
  std::uint8_t recipe_id = 0;
  std::vector<Value> values;
};

// ---------------------------------------------------------------------------------------
// Framing.

/// A complete package found in a buffer; payload points into that buffer.
struct FrameView {
  PackageType type = PackageType::kTextMessage;
  std::span<const std::uint8_t> payload;
};

/// Result of looking for a package at the start of a byte stream.
enum class FrameStatus {
  kOk,         ///< a complete package; *consumed bytes belong to it
  kNeedMore,   ///< the buffer holds an incomplete package (or nothing)
  kMalformed,  ///< the stream is corrupt (size < 3, size > kMaxPackageSize, unknown type)
};

/// Looks for one package at the start of `stream`. On kOk, *frame views the payload and
/// *consumed is the package size. On kMalformed, *why says what is wrong.
FrameStatus NextFrame(std::span<const std::uint8_t> stream, FrameView* frame, std::size_t* consumed,
                      std::string* why);

/// Parses a buffer that must hold exactly one package (no more, no less); false with *why
/// for a truncated, oversize or trailing-byte buffer or an unknown type.
bool ParseSingleFrame(std::span<const std::uint8_t> buffer, FrameView* frame, std::string* why);

// ---------------------------------------------------------------------------------------
// Encoding: each call appends one complete framed package to *out. Throws
// std::invalid_argument when the message cannot be represented (a string over 255 bytes in a
// v2 text message, a package over kMaxPackageSize, a value that does not match its recipe).

void EncodeRequest(const ProtocolVersionRequest& msg, std::vector<std::uint8_t>* out);
void EncodeRequestControllerVersion(std::vector<std::uint8_t>* out);
void EncodeRequest(const SetupOutputsRequest& msg, std::uint16_t protocol,
                   std::vector<std::uint8_t>* out);
void EncodeRequest(const SetupInputsRequest& msg, std::vector<std::uint8_t>* out);
void EncodeRequestStart(std::vector<std::uint8_t>* out);
void EncodeRequestPause(std::vector<std::uint8_t>* out);

/// 'V', 'S' or 'P' reply.
void EncodeAcceptReply(PackageType type, const AcceptReply& msg, std::vector<std::uint8_t>* out);
void EncodeReply(const ControllerVersion& msg, std::vector<std::uint8_t>* out);
/// 'O' (v1: without the id byte) or 'I' reply.
void EncodeSetupReply(PackageType type, const SetupReply& msg, std::uint16_t protocol,
                      std::vector<std::uint8_t>* out);

void EncodeTextMessage(const TextMessage& msg, std::uint16_t protocol,
                       std::vector<std::uint8_t>* out);
/// Data package for `recipe`; with_recipe_id is false only for v1 output packages.
void EncodeDataPackage(const Recipe& recipe, std::span<const Value> values, bool with_recipe_id,
                       std::vector<std::uint8_t>* out);

// ---------------------------------------------------------------------------------------
// Decoding: each call checks the frame's type and the exact payload size, fills *msg and
// returns true, or returns false with *why naming the package and the problem.

bool DecodeRequest(const FrameView& frame, ProtocolVersionRequest* msg, std::string* why);
bool DecodeRequest(const FrameView& frame, std::uint16_t protocol, SetupOutputsRequest* msg,
                   std::string* why);
bool DecodeRequest(const FrameView& frame, SetupInputsRequest* msg, std::string* why);
/// 'v', 'S', 'P' requests: an empty payload of the expected type.
bool DecodeEmptyRequest(const FrameView& frame, PackageType expected, std::string* why);

bool DecodeAcceptReply(const FrameView& frame, PackageType expected, AcceptReply* msg,
                       std::string* why);
bool DecodeReply(const FrameView& frame, ControllerVersion* msg, std::string* why);
bool DecodeSetupReply(const FrameView& frame, PackageType expected, std::uint16_t protocol,
                      SetupReply* msg, std::string* why);

bool DecodeTextMessage(const FrameView& frame, std::uint16_t protocol, TextMessage* msg,
                       std::string* why);

/// Decodes a data package. With a recipe id on the wire, the id selects one of `recipes`
/// (unknown id -> false); without one (v1 outputs), `recipes` must hold exactly one recipe.
/// Reuses msg->values' storage: decoding the same recipe again does not allocate.
bool DecodeDataPackage(const FrameView& frame, bool with_recipe_id, std::span<const Recipe> recipes,
                       DataPackage* msg, std::string* why);

/// Splits a comma-separated name or type list; a trailing comma (as SDU ur_rtde sends) adds
/// no empty entry. Empty entries elsewhere are kept so that the caller can reject them.
std::vector<std::string> SplitList(std::string_view list);
/// Joins names with commas.
std::string JoinList(std::span<const std::string> names);

}  // namespace lyapac::ur_io::rtde
