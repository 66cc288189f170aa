#include "tcp.hpp"

#include <iomanip>
#include <sstream>

#include "aecal/core/error.hpp"
#include "aecal/ur/errors.hpp"

namespace aecal::ur::detail {
namespace {
std::string seconds(std::chrono::milliseconds t) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << static_cast<double>(t.count()) / 1000.0 << " s";
  return s.str();
}
}  // namespace

void TimedTcp::run(std::chrono::milliseconds timeout, const char* what) {
  io_.restart();
  io_.run_for(timeout);
  if (!io_.stopped()) {
    asio::error_code ignored;
    socket_.close(ignored);  // cancels the operation; its handler runs below
    io_.run();
    throw TimeoutError(device_ + ": " + what + " did not complete within " + seconds(timeout) +
                       "; check that the controller is on and reachable");
  }
}

void TimedTcp::connect(const std::string& host, std::uint16_t port,
                       std::chrono::milliseconds timeout) {
  close();
  asio::error_code ec;
  asio::ip::tcp::resolver resolver(io_);
  const auto endpoints = resolver.resolve(host, std::to_string(port), ec);
  if (ec) throw ConnectionError(device_ + ": cannot resolve host '" + host + "': " + ec.message());
  asio::error_code result = asio::error::would_block;
  asio::async_connect(
      socket_, endpoints,
      [&](const asio::error_code& e, const asio::ip::tcp::endpoint&) { result = e; });
  run(timeout, "connect");
  if (result) {
    socket_.close(ec);
    throw ConnectionError(device_ + ": connection failed: " + result.message() +
                          "; check the IP address, the network cable and that the controller is "
                          "booted");
  }
  socket_.set_option(asio::ip::tcp::no_delay(true), ec);
  rx_.clear();
}

void TimedTcp::writeAll(std::string_view data, std::chrono::milliseconds timeout) {
  if (!socket_.is_open()) throw ConnectionError(device_ + ": not connected");
  asio::error_code result = asio::error::would_block;
  asio::async_write(socket_, asio::buffer(data.data(), data.size()),
                    [&](const asio::error_code& e, std::size_t) { result = e; });
  run(timeout, "write");
  if (result) {
    close();
    throw ConnectionError(device_ + ": write failed: " + result.message());
  }
}

std::string TimedTcp::readLine(std::chrono::milliseconds timeout, std::size_t max_bytes) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    const std::size_t nl = rx_.find('\n');
    if (nl != std::string::npos) {
      std::string line = rx_.substr(0, nl);
      rx_.erase(0, nl + 1);
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.size() > max_bytes) {
        close();
        throw ProtocolError(device_ + ": reply line of " + std::to_string(line.size()) +
                            " bytes exceeds " + std::to_string(max_bytes));
      }
      return line;
    }
    if (rx_.size() > max_bytes) {
      close();
      throw ProtocolError(device_ + ": more than " + std::to_string(max_bytes) +
                          " bytes without a line end; the peer is not a UR dashboard server");
    }
    if (!socket_.is_open()) throw ConnectionError(device_ + ": not connected");
    // Rounded up: truncating gave up to 1 ms before the deadline (the fault test's
    // "waited at least the timeout" caught 299.9 ms for 300 ms).
    const auto left =
        std::chrono::ceil<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      throw TimeoutError(device_ + ": no reply line within " + seconds(timeout));
    }
    char buf[1024];
    asio::error_code result = asio::error::would_block;
    std::size_t n = 0;
    socket_.async_read_some(asio::buffer(buf), [&](const asio::error_code& e, std::size_t k) {
      result = e;
      n = k;
    });
    run(left, "read");
    if (result) {
      close();
      throw ConnectionError(device_ +
                            ": connection lost while waiting for a reply: " + result.message());
    }
    rx_.append(buf, n);
  }
}

void TimedTcp::finish(std::chrono::milliseconds linger) noexcept {
  if (!socket_.is_open()) return;
  asio::error_code ec;
  socket_.shutdown(asio::ip::tcp::socket::shutdown_send, ec);
  const auto deadline = std::chrono::steady_clock::now() + linger;
  char buf[4096];
  while (!ec && std::chrono::steady_clock::now() < deadline) {
    asio::error_code result = asio::error::would_block;
    socket_.async_read_some(asio::buffer(buf),
                            [&](const asio::error_code& e, std::size_t) { result = e; });
    io_.restart();
    io_.run_until(deadline);
    if (!io_.stopped()) {
      socket_.cancel(ec);
      io_.run();
      break;
    }
    if (result) break;  // eof: the peer has closed
  }
  close();
}

void TimedTcp::close() noexcept {
  asio::error_code ignored;
  if (socket_.is_open()) {
    socket_.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
    socket_.close(ignored);
  }
  rx_.clear();
}

}  // namespace aecal::ur::detail
