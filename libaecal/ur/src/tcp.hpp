#pragma once
// Private: a blocking TCP connection whose every operation has a deadline, built on the
// standalone-Asio idiom "start the async operation, io_context::run_for(timeout), cancel if it
// did not finish". Used by the dashboard and URScript clients; the RTDE client has its own
// background io thread.

#include <asio.hpp>

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

namespace aecal::ur::detail {

class TimedTcp {
 public:
  /// `device` names the peer in messages ("UR dashboard at 192.0.2.10:29999").
  explicit TimedTcp(std::string device) : device_(std::move(device)) {}
  TimedTcp(const TimedTcp&) = delete;
  TimedTcp& operator=(const TimedTcp&) = delete;

  /// Resolve and connect; ConnectionError if refused/unreachable, TimeoutError after timeout.
  void connect(const std::string& host, std::uint16_t port, std::chrono::milliseconds timeout);
  /// Write every byte; ConnectionError on failure, TimeoutError after timeout.
  void writeAll(std::string_view data, std::chrono::milliseconds timeout);
  /// One '\n'-terminated line without the terminator (a trailing '\r' is dropped too).
  /// ProtocolError if the line exceeds max_bytes, ConnectionError on close, TimeoutError.
  std::string readLine(std::chrono::milliseconds timeout, std::size_t max_bytes = 4096);
  /// Graceful end: half-close the sending side (FIN after every queued byte), discard what the
  /// peer still sends until it closes or `linger` passes, then close. Closing with unread
  /// received bytes would make the kernel send RST and could drop our last bytes; the
  /// secondary interface streams state packages, so this matters there. Never throws.
  void finish(std::chrono::milliseconds linger) noexcept;
  /// Close now. Never throws.
  void close() noexcept;
  bool isOpen() const { return socket_.is_open(); }
  const std::string& device() const { return device_; }

 private:
  /// Run the pending operation to completion or time out (closing the socket).
  void run(std::chrono::milliseconds timeout, const char* what);

  std::string device_;
  asio::io_context io_;
  asio::ip::tcp::socket socket_{io_};
  std::string rx_;
};

}  // namespace aecal::ur::detail
