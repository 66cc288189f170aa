#pragma once
/// \file
/// RTDE client: negotiates the protocol (v2, falling back to v1), reads the controller version,
/// sets up an output recipe, starts the stream and receives every data package on a background
/// thread (a UR controller drops clients that stop reading), keeping the latest sample and
/// counters. Connection loss (socket closed, or no data package for `data_timeout` while
/// streaming) is reported within that timeout; `reconnect()` builds a fresh connection and redoes
/// the whole setup, so data flows again afterwards.

#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "aecal/ur/rtde_protocol.hpp"
#include "aecal/ur/rtde_variables.hpp"

namespace aecal::ur {

/// The outputs UrRobot needs; the default recipe.
std::vector<std::string> defaultRtdeOutputs();

struct RtdeSample;

/// How to reach and configure the RTDE interface.
struct RtdeClientOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = rtde::kDefaultPort;
  /// Output frequency [Hz]; 0 = the controller's maximum (125 Hz CB3, 500 Hz e-Series).
  /// Protocol v1 has no frequency field: the controller then streams at 125 Hz.
  double frequency_hz = 0.0;
  /// Variables to receive, names as in the UR RTDE guide.
  std::vector<std::string> outputs = defaultRtdeOutputs();
  /// Highest protocol version to ask for (2 or 1); lower versions are tried after a refusal.
  std::uint16_t max_protocol_version = 2;
  /// Deadline of the TCP connect and of each request/reply exchange.
  std::chrono::milliseconds request_timeout{1000};
  /// While streaming, this long without a data package means the connection is lost.
  /// 0.5 s is 62 periods at 125 Hz: no healthy controller is that late.
  std::chrono::milliseconds data_timeout{500};
  /// Called on the client's io thread with every data package, after latest() has it and
  /// before waitForNext() callers are woken (UrRobot keeps its pose history with it). Must
  /// be quick and must not call this client's blocking functions; what it throws is ignored.
  std::function<void(const RtdeSample&)> on_sample;
};

/// One data package, decoded. UR units: metres, radians, rotation vectors.
struct RtdeSample {
  /// 1-based count of data packages received by this client, monotonic across reconnects.
  std::uint64_t sequence = 0;
  /// Local receipt time.
  std::chrono::steady_clock::time_point received_at{};
  /// The values in recipe order (see RtdeClient::recipe()).
  std::vector<rtde::FieldValue> values;

  // Convenience copies of the default outputs (nullopt when not in the recipe).
  std::optional<double> timestamp_s;                      ///< controller time since boot [s]
  std::optional<std::array<double, 6>> actual_tcp_pose;   ///< [m, m, m, rotation vector rad]
  std::optional<std::array<double, 6>> actual_tcp_speed;  ///< [m/s, rad/s]
  std::optional<std::array<double, 6>> actual_q;          ///< joint positions [rad]
  std::optional<std::int32_t> robot_mode;                 ///< rtde::robot_mode
  std::optional<std::int32_t> safety_mode;                ///< rtde::safety_mode
  std::optional<std::uint32_t> safety_status_bits;        ///< rtde::safety_bit
  std::optional<std::uint32_t> runtime_state;             ///< rtde::runtime_state
};

/// Counters of the current connection (reset by connect/reconnect).
struct RtdeStats {
  std::uint64_t data_packages = 0;   ///< data packages received
  std::uint64_t other_packages = 0;  ///< replies, text messages, unknown types
  std::uint64_t text_messages = 0;   ///< RTDE_TEXT_MESSAGE packages
  std::uint64_t bytes_received = 0;
  std::uint64_t non_increasing_timestamps = 0;  ///< packages whose timestamp did not advance
  double min_timestamp_step_s = 0;              ///< smallest timestamp difference seen [s]
  double max_timestamp_step_s = 0;              ///< largest timestamp difference seen (a gap) [s]
  std::optional<rtde::TextMessage> last_text_message;
};

/// See file comment. Thread-safe: any thread may call latest()/waitForNext()/stats(); connect,
/// pause, start, reconnect and disconnect are meant for one controlling thread.
class RtdeClient {
 public:
  explicit RtdeClient(RtdeClientOptions options);
  RtdeClient(const RtdeClient&) = delete;
  RtdeClient& operator=(const RtdeClient&) = delete;
  ~RtdeClient();

  /// Connect, negotiate, set up the recipe and start streaming. Throws ConnectionError (refused,
  /// lost), TimeoutError (no reply within request_timeout), RtdeSetupError (NOT_FOUND / IN_USE,
  /// naming the field), ProtocolError (malformed reply), InvalidArgument (bad options, or a
  /// frequency above the controller's maximum).
  void connect();
  /// Close the connection and stop the background thread. Never throws.
  void disconnect() noexcept;
  /// disconnect() then connect(): a brand-new socket and the full setup.
  void reconnect();
  /// RTDE_CONTROL_PACKAGE_PAUSE: the controller stops sending data packages.
  void pause();
  /// RTDE_CONTROL_PACKAGE_START again after pause().
  void start();

  /// True while the connection is up (it may be paused).
  bool connected() const;
  /// Why the connection ended, if it did ("connection closed by the controller", ...).
  std::optional<std::string> lastError() const;
  /// The newest sample, if any arrived on this client.
  std::optional<RtdeSample> latest() const;
  /// Block until a sample with sequence > after_sequence arrives. Throws ConnectionError (or
  /// ProtocolError) if the connection is or gets lost, TimeoutError after `timeout`.
  RtdeSample waitForNext(std::uint64_t after_sequence, std::chrono::milliseconds timeout) const;

  RtdeStats stats() const;
  /// Negotiated protocol version (1 or 2); 0 before connect.
  int protocolVersion() const;
  rtde::ControllerVersion controllerVersion() const;
  /// The frequency requested from the controller [Hz].
  double frequencyHz() const;
  /// The recipe the controller confirmed.
  rtde::Recipe recipe() const;
  /// "RTDE at 127.0.0.1:30004", used in messages.
  std::string name() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace aecal::ur
