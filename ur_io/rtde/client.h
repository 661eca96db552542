#pragma once
/// RTDE client: the handshake (protocol version with v1 fallback, controller version, output
/// and input recipe setup, start/pause) and the streaming receive that hands back the newest
/// data package. Receiving does not allocate once the recipe is set up.

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "ur_io/net/socket.h"
#include "ur_io/rtde/codec.h"

namespace lyapac::ur_io::rtde {

/// An RTDE connection to a UR controller (or the loopback simulator).
class RtdeClient {
 public:
  struct Options {
    double connect_timeout_s = 2.0;  ///< TCP connect [s]
    double reply_timeout_s = 2.0;    ///< each handshake reply [s]
    double send_timeout_s = 0.1;     ///< each outgoing package [s]
    bool allow_v1 = true;            ///< fall back to protocol v1 when v2 is refused (URCL)
    bool IsValid(std::string* why) const;
  };

  /// Outcome of a streaming receive.
  enum class Receive { kData, kTimeout, kClosed, kMalformed, kError };

  RtdeClient() = default;
  explicit RtdeClient(Options options) : options_(options) {}

  /// TCP connect; false with *why.
  bool Connect(const std::string& host, std::uint16_t port, std::string* why);
  /// V(2), and V(1) on refusal when allowed. false with *why when none is accepted.
  bool NegotiateProtocol(std::string* why);
  /// 'v' request.
  bool GetControllerVersion(ControllerVersion* version, std::string* why);
  /// 'O' request; fails naming every NOT_FOUND field. On success *recipe is the output recipe.
  bool SetupOutputs(const std::vector<std::string>& names, double frequency_hz, Recipe* recipe,
                    std::string* why);
  /// 'I' request; fails naming NOT_FOUND / IN_USE fields.
  bool SetupInputs(const std::vector<std::string>& names, Recipe* recipe, std::string* why);
  /// 'S' request; data packages follow.
  bool Start(std::string* why);
  /// 'P' request; waits for the accept reply, discarding data packages in flight.
  bool Pause(std::string* why);
  /// Waits up to timeout_s for at least one data package, then also consumes every complete
  /// data package already buffered and leaves the newest in *out; *skipped counts the older
  /// ones. Text messages met on the way are queued (text_messages()).
  Receive ReceiveLatest(double timeout_s, DataPackage* out, int* skipped, std::string* why);
  /// Sends an input data package.
  bool SendInputs(const Recipe& recipe, std::span<const Value> values, std::string* why);
  /// Sends a text message to the controller log.
  bool SendText(const TextMessage& message, std::string* why);
  /// Messages received so far (the caller may clear it).
  std::deque<TextMessage>& text_messages() { return text_; }
  /// Closes the connection.
  void Close();

  bool connected() const { return socket_.valid(); }
  std::uint16_t protocol() const { return protocol_; }
  const Recipe& output_recipe() const { return output_; }

 private:
  // Sends tx_ and waits for the START/PAUSE answer of `type`; false with the reason otherwise.
  bool AwaitAccepted(PackageType type, const char* name, std::string* why);
  // Reads until a reply of `type` is complete; queues text messages, drops data packages.
  bool AwaitReply(PackageType type, FrameView* frame, std::string* why);
  // Returns the next complete frame in the buffer (kOk), or reads more within the deadline.
  net::IoStatus FillBuffer(double timeout_s, std::string* why);
  bool SendBuffer(std::string* why);
  void Consume(std::size_t n);

  Options options_;
  net::Socket socket_;
  std::uint16_t protocol_ = kProtocolV1;
  Recipe output_;
  std::vector<Recipe> inputs_;
  std::vector<std::uint8_t> rx_ = std::vector<std::uint8_t>(1 << 16);
  std::size_t rx_begin_ = 0;
  std::size_t rx_end_ = 0;
  std::vector<std::uint8_t> tx_;
  std::deque<TextMessage> text_;
};

}  // namespace lyapac::ur_io::rtde
