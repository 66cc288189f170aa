#pragma once
/// \file
/// Dashboard server client (TCP 29999): one command line out, one reply line back. The server
/// greets with "Connected: Universal Robots Dashboard Server". The reply parsers are pure and
/// fuzzed; DashboardClient adds the socket with a deadline on every exchange.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

namespace aecal::ur {

namespace dashboard {
inline constexpr std::uint16_t kDefaultPort = 29999;
/// Longest reply line accepted; real replies are under 200 bytes.
inline constexpr std::size_t kMaxLineBytes = 1024;

/// "Robotmode: RUNNING" -> rtde::robot_mode::kRunning. Throws ProtocolError quoting the line.
std::int32_t parseRobotModeReply(std::string_view line);
/// "Safetystatus: PROTECTIVE_STOP" (e-Series) or "Safetymode: PROTECTIVE_STOP" (CB3) ->
/// rtde::safety_mode::kProtectiveStop. Throws ProtocolError quoting the line.
std::int32_t parseSafetyStatusReply(std::string_view line);
/// "true" / "false" reply of "is in remote control". Throws ProtocolError otherwise (a CB3
/// answers "could not understand: ...": it has no remote control mode).
bool parseRemoteControlReply(std::string_view line);
/// "Protective stop releasing" -> true; any other reply (e.g. "Cannot unlock protective stop
/// until 5s after occurrence...") -> false.
bool parseUnlockProtectiveStopReply(std::string_view line);

/// "RUNNING" for rtde::robot_mode::kRunning; "UNKNOWN" otherwise.
const char* robotModeName(std::int32_t mode);
/// "PROTECTIVE_STOP" for rtde::safety_mode::kProtectiveStop; "UNKNOWN" otherwise.
const char* safetyModeName(std::int32_t mode);
}  // namespace dashboard

struct DashboardOptions {
  std::string host = "127.0.0.1";
  std::uint16_t port = dashboard::kDefaultPort;
  std::chrono::milliseconds timeout{2000};  ///< connect and each command/reply exchange
};

/// Blocking dashboard client; connects on first use and after a lost connection.
class DashboardClient {
 public:
  explicit DashboardClient(DashboardOptions options);
  DashboardClient(const DashboardClient&) = delete;
  DashboardClient& operator=(const DashboardClient&) = delete;
  ~DashboardClient();

  /// Connect and read the greeting. ConnectionError / TimeoutError / ProtocolError.
  void connect();
  void disconnect() noexcept;

  /// Send one command line and return the reply line. `command` must be printable ASCII
  /// without line breaks (InvalidArgument otherwise). If the kept-open connection turns out to
  /// be closed by the server, reconnects once and resends.
  std::string command(std::string_view command);

  /// "robotmode": rtde::robot_mode value.
  std::int32_t robotMode();
  /// "safetystatus": rtde::safety_mode value.
  std::int32_t safetyStatus();
  /// "is in remote control" (e-Series, PolyScope 5.6+). Remote control must be on for the
  /// secondary interface to accept programs.
  bool isInRemoteControl();
  /// "unlock protective stop". Only call this when the user asked for it, after the cause has
  /// been inspected. Throws RobotStopError quoting the controller's refusal.
  void unlockProtectiveStop();

  /// "UR dashboard at 127.0.0.1:29999".
  std::string name() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace aecal::ur
