#include "aecal/ur/rtde_client.hpp"

#include <asio.hpp>

#include <cmath>
#include <condition_variable>
#include <deque>
#include <future>
#include <iomanip>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include "aecal/core/error.hpp"
#include "aecal/ur/errors.hpp"
#include "aecal/ur/rtde_client_codec.hpp"

namespace aecal::ur {

std::vector<std::string> defaultRtdeOutputs() {
  return {"timestamp",  "actual_TCP_pose", "actual_TCP_speed",   "actual_q",
          "robot_mode", "safety_mode",     "safety_status_bits", "runtime_state"};
}

namespace {

using Clock = std::chrono::steady_clock;

std::string seconds(std::chrono::milliseconds t) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(1) << static_cast<double>(t.count()) / 1000.0 << " s";
  return s.str();
}

template <class T>
std::optional<T> field(const rtde::Recipe& recipe, const std::vector<rtde::FieldValue>& values,
                       const char* name) {
  const auto i = recipe.indexOf(name);
  if (!i) return std::nullopt;
  if (const T* v = std::get_if<T>(&values[*i])) return *v;
  return std::nullopt;
}

enum class FaultKind { Connection, Protocol };

}  // namespace

/// One TCP connection and its io thread. A new Session per connect(), so nothing of a dead
/// connection (buffers, recipe, pending replies) survives into the next one.
struct Session {
  asio::io_context io;
  asio::ip::tcp::socket socket{io};
  asio::steady_timer watchdog{io};
  std::thread thread;
  rtde::FrameDecoder decoder;
  std::array<std::uint8_t, 8192> rx{};
  std::deque<std::vector<std::uint8_t>> outq;
};

struct RtdeClient::Impl {
  RtdeClientOptions options;
  std::string device;

  mutable std::mutex m;
  mutable std::condition_variable cv;
  std::unique_ptr<Session> session;

  // Guarded by m.
  bool up = false;
  bool streaming = false;
  std::optional<std::string> error;
  FaultKind error_kind = FaultKind::Connection;
  int protocol_version = 0;
  rtde::ControllerVersion controller_version;
  double frequency_hz = 0;
  rtde::Recipe recipe;
  bool recipe_ready = false;
  std::map<std::uint8_t, std::deque<std::vector<std::uint8_t>>> replies;
  std::optional<RtdeSample> latest;
  std::uint64_t sequence = 0;
  RtdeStats stats;
  Clock::time_point last_data{};

  // ---- io thread --------------------------------------------------------------------------

  void fail(FaultKind kind, const std::string& what) {
    {
      std::lock_guard lk(m);
      if (!error) {
        error = what;
        error_kind = kind;
      }
      up = false;
      streaming = false;
    }
    cv.notify_all();
    asio::error_code ignored;
    session->watchdog.cancel();
    session->socket.close(ignored);
  }

  void startRead() {
    session->socket.async_read_some(asio::buffer(session->rx), [this](const asio::error_code& ec,
                                                                      std::size_t n) {
      if (ec) {
        if (ec == asio::error::operation_aborted) return;
        fail(FaultKind::Connection,
             device + ": connection lost (" +
                 (ec == asio::error::eof ? std::string("closed by the controller") : ec.message()) +
                 ")");
        return;
      }
      try {
        session->decoder.feed(std::span<const std::uint8_t>(session->rx.data(), n));
        {
          std::lock_guard lk(m);
          stats.bytes_received += n;
        }
        while (auto pkg = session->decoder.next()) handle(std::move(*pkg));
      } catch (const ProtocolError& e) {
        fail(FaultKind::Protocol, device + ": " + e.what() + "; connection closed");
        return;
      }
      startRead();
    });
  }

  void handle(rtde::Package pkg) {
    const auto type = static_cast<rtde::PackageType>(pkg.type);
    std::unique_lock lk(m);
    if (type == rtde::PackageType::DataPackage && recipe_ready) {
      auto values = rtde::parseDataPackage(pkg.payload, protocol_version, recipe);
      RtdeSample s;
      s.sequence = ++sequence;
      s.received_at = Clock::now();
      s.timestamp_s = field<double>(recipe, values, "timestamp");
      s.actual_tcp_pose = field<std::array<double, 6>>(recipe, values, "actual_TCP_pose");
      s.actual_tcp_speed = field<std::array<double, 6>>(recipe, values, "actual_TCP_speed");
      s.actual_q = field<std::array<double, 6>>(recipe, values, "actual_q");
      s.robot_mode = field<std::int32_t>(recipe, values, "robot_mode");
      s.safety_mode = field<std::int32_t>(recipe, values, "safety_mode");
      s.safety_status_bits = field<std::uint32_t>(recipe, values, "safety_status_bits");
      s.runtime_state = field<std::uint32_t>(recipe, values, "runtime_state");
      s.values = std::move(values);
      if (latest && latest->timestamp_s && s.timestamp_s) {
        const double step = *s.timestamp_s - *latest->timestamp_s;
        if (!(step > 0)) ++stats.non_increasing_timestamps;
        if (stats.data_packages == 1 || step < stats.min_timestamp_step_s)
          stats.min_timestamp_step_s = step;
        if (stats.data_packages == 1 || step > stats.max_timestamp_step_s)
          stats.max_timestamp_step_s = step;
      }
      ++stats.data_packages;
      last_data = s.received_at;
      std::optional<RtdeSample> for_hook;
      if (options.on_sample) for_hook = s;
      latest = std::move(s);
      lk.unlock();
      if (for_hook) {
        try {
          options.on_sample(*for_hook);
        } catch (...) {
        }
      }
      cv.notify_all();
      return;
    }
    ++stats.other_packages;
    if (type == rtde::PackageType::TextMessage) {
      ++stats.text_messages;
      stats.last_text_message = rtde::parseTextMessage(pkg.payload, protocol_version);
      return;
    }
    auto& q = replies[pkg.type];
    if (q.size() < 16) q.push_back(std::move(pkg.payload));
    lk.unlock();
    cv.notify_all();
  }

  void armWatchdog() {
    session->watchdog.expires_after(std::chrono::milliseconds(50));
    session->watchdog.async_wait([this](const asio::error_code& ec) {
      if (ec) return;
      bool stale = false;
      std::chrono::milliseconds silent{0};
      {
        std::lock_guard lk(m);
        if (streaming) {
          silent = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - last_data);
          stale = silent > options.data_timeout;
        }
      }
      if (stale) {
        fail(FaultKind::Connection, device + ": no RTDE data package for " + seconds(silent) +
                                        " while streaming; the controller stopped sending or "
                                        "the network is down");
        return;
      }
      armWatchdog();
    });
  }

  void doWrite() {
    asio::async_write(session->socket, asio::buffer(session->outq.front()),
                      [this](const asio::error_code& ec, std::size_t) {
                        if (ec) {
                          if (ec != asio::error::operation_aborted)
                            fail(FaultKind::Connection, device + ": write failed: " + ec.message());
                          return;
                        }
                        session->outq.pop_front();
                        if (!session->outq.empty()) doWrite();
                      });
  }

  // ---- controlling thread -------------------------------------------------------------------

  [[noreturn]] void rethrowError() const {
    // Called with m held.
    if (error_kind == FaultKind::Protocol) throw ProtocolError(*error);
    throw ConnectionError(*error);
  }

  std::vector<std::uint8_t> request(rtde::PackageType type, std::vector<std::uint8_t> payload) {
    const auto code = static_cast<std::uint8_t>(type);
    {
      std::lock_guard lk(m);
      if (error) rethrowError();
      replies[code].clear();
    }
    auto bytes = rtde::encodePackage(type, payload);
    asio::post(session->io, [this, b = std::move(bytes)]() mutable {
      session->outq.push_back(std::move(b));
      if (session->outq.size() == 1) doWrite();
    });
    std::unique_lock lk(m);
    const bool got = cv.wait_for(lk, options.request_timeout,
                                 [&] { return error.has_value() || !replies[code].empty(); });
    if (!replies[code].empty()) {
      auto reply = std::move(replies[code].front());
      replies[code].pop_front();
      return reply;
    }
    if (error) rethrowError();
    (void)got;
    throw TimeoutError(device + ": no reply to " + rtde::toString(type) + " within " +
                       seconds(options.request_timeout) +
                       "; is this the RTDE port (30004) of a booted controller?");
  }

  void openSocket() {
    session = std::make_unique<Session>();
    asio::error_code ec;
    asio::ip::tcp::resolver resolver(session->io);
    const auto endpoints = resolver.resolve(options.host, std::to_string(options.port), ec);
    if (ec) {
      throw ConnectionError(device + ": cannot resolve host '" + options.host +
                            "': " + ec.message());
    }
    asio::error_code result = asio::error::would_block;
    asio::async_connect(
        session->socket, endpoints,
        [&](const asio::error_code& e, const asio::ip::tcp::endpoint&) { result = e; });
    session->io.run_for(options.request_timeout);
    if (!session->io.stopped()) {
      session->socket.close(ec);
      session->io.run();
      throw TimeoutError(device + ": TCP connect did not complete within " +
                         seconds(options.request_timeout) +
                         "; check the IP address and the network cable");
    }
    if (result) {
      throw ConnectionError(device + ": connection failed: " + result.message() +
                            "; check the IP address and that the controller is booted (RTDE "
                            "listens on port 30004)");
    }
    session->socket.set_option(asio::ip::tcp::no_delay(true), ec);
    session->io.restart();
    startRead();
    armWatchdog();
    session->thread = std::thread([s = session.get()] {
      auto guard = asio::make_work_guard(s->io);
      s->io.run();
    });
  }

  void closeSession() noexcept {
    if (!session) return;
    asio::post(session->io, [s = session.get()] {
      asio::error_code ignored;
      s->watchdog.cancel();
      s->socket.shutdown(asio::ip::tcp::socket::shutdown_both, ignored);
      s->socket.close(ignored);
    });
    session->io.stop();
    if (session->thread.joinable()) session->thread.join();
    session.reset();
  }
};

RtdeClient::RtdeClient(RtdeClientOptions options) : impl_(std::make_unique<Impl>()) {
  if (options.max_protocol_version < 1 || options.max_protocol_version > 2) {
    throw InvalidArgument("RtdeClientOptions::max_protocol_version is " +
                          std::to_string(options.max_protocol_version) + "; use 1 or 2");
  }
  if (!std::isfinite(options.frequency_hz) || options.frequency_hz < 0) {
    throw InvalidArgument("RtdeClientOptions::frequency_hz is " +
                          std::to_string(options.frequency_hz) +
                          "; use 0 (controller maximum) or a value up to 500");
  }
  if (options.outputs.empty()) {
    throw InvalidArgument("RtdeClientOptions::outputs is empty; name at least one output");
  }
  impl_->device = "RTDE at " + options.host + ":" + std::to_string(options.port);
  impl_->options = std::move(options);
}

RtdeClient::~RtdeClient() { disconnect(); }

void RtdeClient::connect() {
  Impl& d = *impl_;
  disconnect();
  {
    std::lock_guard lk(d.m);
    d.up = false;
    d.streaming = false;
    d.error.reset();
    d.protocol_version = 0;
    d.recipe = {};
    d.recipe_ready = false;
    d.replies.clear();
    d.latest.reset();
    d.stats = {};
  }
  try {
    d.openSocket();
    {
      std::lock_guard lk(d.m);
      d.up = true;
    }
    // Protocol: ask for the highest version, fall back one at a time.
    int version = 0;
    for (int v = d.options.max_protocol_version; v >= 1; --v) {
      const auto reply = d.request(rtde::PackageType::RequestProtocolVersion,
                                   rtde::protocolVersionRequest(static_cast<std::uint16_t>(v)));
      if (rtde::parseAcceptedReply(reply, "RTDE_REQUEST_PROTOCOL_VERSION")) {
        version = v;
        break;
      }
    }
    if (version == 0) {
      throw ConnectionError(d.device + ": the controller accepted neither RTDE protocol version " +
                            std::to_string(d.options.max_protocol_version) +
                            " nor any lower one; update the controller software");
    }
    {
      std::lock_guard lk(d.m);
      d.protocol_version = version;
    }
    const auto cv =
        rtde::parseControllerVersion(d.request(rtde::PackageType::GetUrControlVersion, {}));
    const double max_hz = cv.major < 5 ? rtde::kCb3MaxFrequencyHz : rtde::kESeriesMaxFrequencyHz;
    double hz = d.options.frequency_hz == 0 ? max_hz : d.options.frequency_hz;
    if (hz > max_hz) {
      throw InvalidArgument(d.device + ": requested " + std::to_string(hz) + " Hz but controller " +
                            std::to_string(cv.major) + "." + std::to_string(cv.minor) +
                            " streams at most " + std::to_string(max_hz) +
                            " Hz; lower RtdeClientOptions::frequency_hz");
    }
    if (version == 1) hz = rtde::kCb3MaxFrequencyHz;
    {
      std::lock_guard lk(d.m);
      d.controller_version = cv;
      d.frequency_hz = hz;
    }
    rtde::Recipe recipe;
    try {
      recipe = rtde::parseSetupOutputsReply(
          d.request(rtde::PackageType::SetupOutputs,
                    rtde::setupOutputsRequest(version, hz, d.options.outputs)),
          version, d.options.outputs);
    } catch (const RtdeSetupError& e) {
      throw RtdeSetupError(e.field(), e.reason(), d.device + ": " + e.what());
    }
    {
      std::lock_guard lk(d.m);
      d.recipe = std::move(recipe);
      d.recipe_ready = true;
    }
    start();
  } catch (...) {
    disconnect();
    throw;
  }
}

void RtdeClient::disconnect() noexcept {
  Impl& d = *impl_;
  d.closeSession();
  std::lock_guard lk(d.m);
  d.up = false;
  d.streaming = false;
  if (!d.error) d.error = d.device + ": disconnected by the client";
  d.error_kind = FaultKind::Connection;
  d.cv.notify_all();
}

void RtdeClient::reconnect() { connect(); }

void RtdeClient::start() {
  Impl& d = *impl_;
  if (!d.session) throw ConnectionError(d.device + ": not connected; call connect()");
  if (!rtde::parseAcceptedReply(d.request(rtde::PackageType::Start, {}),
                                "RTDE_CONTROL_PACKAGE_START")) {
    throw ConnectionError(d.device + ": the controller refused RTDE_CONTROL_PACKAGE_START");
  }
  std::lock_guard lk(d.m);
  d.streaming = true;
  d.last_data = Clock::now();
}

void RtdeClient::pause() {
  Impl& d = *impl_;
  if (!d.session) throw ConnectionError(d.device + ": not connected; call connect()");
  {
    // Stop the watchdog first: packages stop arriving as soon as the controller pauses.
    std::lock_guard lk(d.m);
    d.streaming = false;
  }
  if (!rtde::parseAcceptedReply(d.request(rtde::PackageType::Pause, {}),
                                "RTDE_CONTROL_PACKAGE_PAUSE")) {
    throw ConnectionError(d.device + ": the controller refused RTDE_CONTROL_PACKAGE_PAUSE");
  }
}

bool RtdeClient::connected() const {
  std::lock_guard lk(impl_->m);
  return impl_->up;
}

std::optional<std::string> RtdeClient::lastError() const {
  std::lock_guard lk(impl_->m);
  return impl_->up ? std::nullopt : impl_->error;
}

std::optional<RtdeSample> RtdeClient::latest() const {
  std::lock_guard lk(impl_->m);
  return impl_->latest;
}

RtdeSample RtdeClient::waitForNext(std::uint64_t after_sequence,
                                   std::chrono::milliseconds timeout) const {
  const Impl& d = *impl_;
  std::unique_lock lk(d.m);
  d.cv.wait_for(lk, timeout,
                [&] { return !d.up || (d.latest && d.latest->sequence > after_sequence); });
  if (d.latest && d.latest->sequence > after_sequence) return *d.latest;
  if (!d.up) {
    if (d.error) d.rethrowError();
    throw ConnectionError(d.device + ": not connected; call connect()");
  }
  throw TimeoutError(d.device + ": no data package within " + seconds(timeout) +
                     (d.streaming ? "" : " (the stream is paused; call start())"));
}

RtdeStats RtdeClient::stats() const {
  std::lock_guard lk(impl_->m);
  return impl_->stats;
}

int RtdeClient::protocolVersion() const {
  std::lock_guard lk(impl_->m);
  return impl_->protocol_version;
}

rtde::ControllerVersion RtdeClient::controllerVersion() const {
  std::lock_guard lk(impl_->m);
  return impl_->controller_version;
}

double RtdeClient::frequencyHz() const {
  std::lock_guard lk(impl_->m);
  return impl_->frequency_hz;
}

rtde::Recipe RtdeClient::recipe() const {
  std::lock_guard lk(impl_->m);
  return impl_->recipe;
}

std::string RtdeClient::name() const { return impl_->device; }

}  // namespace aecal::ur
