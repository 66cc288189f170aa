// The OpenIGTLink live-view server: asio owns the sockets (so the server can listen on one
// address, e.g. loopback only, and write without blocking), OpenIGTLink packs the messages.
#include "aecal/igtl/live_view.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <mutex>
#include <set>
#include <thread>
#include <vector>

#include <igtlPointMessage.h>
#include <igtlTimeStamp.h>
#include <igtlTransformMessage.h>
#include <asio.hpp>

#include "aecal/core/error.hpp"

namespace aecal::igtl {

namespace {

using asio::ip::tcp;
using Bytes = std::vector<std::uint8_t>;
using Message = std::shared_ptr<const Bytes>;

/// The OpenIGTLink v1 header's device-name field [bytes] (igtl_header.h, IGTL_HEADER_NAME_SIZE).
constexpr std::size_t kMaxDeviceName = 20;

enum class Kind { Transform, Point };

/// One device's latest value.
struct Device {
  std::string name;  // empty: off
  Kind kind = Kind::Transform;
  Eigen::Matrix4d value = Eigen::Matrix4d::Identity();  // a point is the translation column
  double stamp_s = 0;  // wall time of the publish call [s since the Unix epoch]
  bool has_value = false;
  bool dirty = false;
  std::uint64_t version = 0;  // publish calls accepted for this device
};

enum DeviceIndex : std::size_t { kToolToBase, kImageToTool, kAe, kAePoint, kGoal, kDevices };

double wallTimeS() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

Bytes copyPack(::igtl::MessageBase& msg) {
  msg.Pack();
  const auto* p = static_cast<const std::uint8_t*>(msg.GetPackPointer());
  return Bytes(p, p + msg.GetPackSize());
}

/// One OpenIGTLink message for a device's value. Throws only std::bad_alloc.
Message pack(const Device& d) {
  ::igtl::TimeStamp::Pointer ts = ::igtl::TimeStamp::New();
  ts->SetTime(d.stamp_s);
  if (d.kind == Kind::Transform) {
    ::igtl::TransformMessage::Pointer msg = ::igtl::TransformMessage::New();
    msg->SetDeviceName(d.name.c_str());
    msg->SetTimeStamp(ts);
    ::igtl::Matrix4x4 m;  // m[row][column], as Eigen's (row, column)
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m[r][c] = static_cast<float>(d.value(r, c));
    }
    msg->SetMatrix(m);
    return std::make_shared<const Bytes>(copyPack(*msg));
  }
  ::igtl::PointElement::Pointer point = ::igtl::PointElement::New();
  point->SetName("AE");
  point->SetGroupName("Fiducial");
  point->SetRGBA(255, 64, 0, 255);
  point->SetPosition(static_cast<float>(d.value(0, 3)), static_cast<float>(d.value(1, 3)),
                     static_cast<float>(d.value(2, 3)));
  point->SetRadius(1.0F);  // [mm], the AE element's order of size
  point->SetOwner("");
  ::igtl::PointMessage::Pointer msg = ::igtl::PointMessage::New();
  msg->SetDeviceName(d.name.c_str());
  msg->SetTimeStamp(ts);
  msg->AddPointElement(point);
  return std::make_shared<const Bytes>(copyPack(*msg));
}

void checkOptions(const LiveViewOptions& o) {
  if (o.port < 0 || o.port > 65535) {
    throw InvalidArgument("LiveViewOptions::port " + std::to_string(o.port) +
                          " is not a TCP port; use 1..65535, or 0 for a free one");
  }
  const std::pair<const char*, const std::string*> names[] = {{"tool_to_base", &o.tool_to_base},
                                                              {"image_to_tool", &o.image_to_tool},
                                                              {"ae", &o.ae},
                                                              {"ae_point", &o.ae_point},
                                                              {"goal_to_base", &o.goal_to_base}};
  for (const auto& [field, name] : names) {
    if (name->size() > kMaxDeviceName) {
      throw InvalidArgument("LiveViewOptions::" + std::string(field) + " '" + *name + "' has " +
                            std::to_string(name->size()) +
                            " bytes; an OpenIGTLink device name has at most 20");
    }
  }
  if (!(o.max_rate_hz > 0) || !std::isfinite(o.max_rate_hz)) {
    throw InvalidArgument("LiveViewOptions::max_rate_hz " + std::to_string(o.max_rate_hz) +
                          " must be a positive number of messages per second");
  }
  if (o.socket_send_buffer_bytes < 0) {
    throw InvalidArgument("LiveViewOptions::socket_send_buffer_bytes " +
                          std::to_string(o.socket_send_buffer_bytes) +
                          " must be 0 (the system's) or a size in bytes");
  }
  if (o.max_queued_messages == 0) {
    throw InvalidArgument("LiveViewOptions::max_queued_messages must be at least 1");
  }
}

struct Client;

/// The server's state shared by its thread and the publishing threads.
struct Core {
  LiveViewOptions options;
  asio::io_context io;
  tcp::acceptor acceptor{io};
  asio::steady_timer timer{io};  // the next flush
  asio::steady_timer retry{io};  // the next accept after a failed one
  std::thread thread;
  int bound_port = 0;
  std::chrono::steady_clock::duration period;

  /// Longest the destructor waits for the last values to reach the clients (shutdown flush).
  static constexpr std::chrono::milliseconds kDrainTimeout{2000};
  asio::steady_timer drain_deadline{io};
  bool stopping = false;  // server thread only: the destructor's flush has run

  mutable std::mutex m;  // guards everything below
  std::array<Device, kDevices> devices;
  std::set<std::shared_ptr<Client>> clients;
  LiveViewStats stats;
  bool flush_scheduled = false;
  std::chrono::steady_clock::time_point last_flush{};

  explicit Core(LiveViewOptions o) : options(std::move(o)) {
    period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(
        std::chrono::duration<double>(1.0 / options.max_rate_hz));
    devices[kToolToBase].name = options.tool_to_base;
    devices[kImageToTool].name = options.image_to_tool;
    devices[kAe].name = options.ae;
    devices[kAePoint].name = options.ae_point;
    devices[kAePoint].kind = Kind::Point;
    devices[kGoal].name = options.goal_to_base;
  }

  void listen();
  void accept();
  void adopt(tcp::socket socket);
  void armFlush();
  void flush();
  void shutdown();
  void stopIfDrained();
  void publish(std::size_t index, const Eigen::Matrix4d& value) noexcept;
  void countError() noexcept {
    std::lock_guard lk(m);
    ++stats.errors;
  }
};

/// One connected client: a queue of packed messages written one after another, and a read
/// loop that discards what the client sends (Slicer may push its own nodes) and notices EOF.
struct Client : std::enable_shared_from_this<Client> {
  Core& srv;
  tcp::socket socket;
  std::deque<Message> outq;
  /// The version of each device last queued to this client: a value is sent once, so a client
  /// that connects between a publish and the next flush does not receive it twice.
  std::array<std::uint64_t, kDevices> queued_version{};
  std::array<std::uint8_t, 1024> rx{};
  bool writing = false;
  bool closed = false;

  Client(Core& s, tcp::socket sock) : srv(s), socket(std::move(sock)) {}

  void send(Message msg) {
    if (closed) return;
    outq.push_back(std::move(msg));
    if (outq.size() > srv.options.max_queued_messages) {
      close(false);  // stopped reading: drop it rather than hold memory or time for it
      return;
    }
    if (!writing) write();
  }

  void write() {
    writing = true;
    // The buffer is outq.front(), kept alive until this handler runs, even after close().
    asio::async_write(socket, asio::buffer(*outq.front()),
                      [self = shared_from_this()](const asio::error_code& ec, std::size_t) {
                        self->writing = false;
                        if (ec || self->closed) {
                          self->close(false);
                          self->outq.clear();
                          return;
                        }
                        {
                          std::lock_guard lk(self->srv.m);
                          ++self->srv.stats.messages_sent;
                        }
                        self->outq.pop_front();
                        if (!self->outq.empty()) {
                          self->write();
                        } else if (self->srv.stopping) {
                          self->close(false, true);  // shutdown flush delivered: hang up
                        }
                      });
  }

  void read() {
    socket.async_read_some(asio::buffer(rx),
                           [self = shared_from_this()](const asio::error_code& ec, std::size_t) {
                             if (ec) {
                               self->close(ec == asio::error::eof);
                               return;
                             }
                             self->read();
                           });
  }

  /// `by_client`: the client ended the stream; otherwise the server dropped it, or, with
  /// `on_shutdown`, closed it at the end (not counted as a drop).
  void close(bool by_client, bool on_shutdown = false) {
    if (closed) return;
    closed = true;
    if (!writing) outq.clear();  // else the write in flight still reads outq.front()
    asio::error_code ignored;
    socket.shutdown(tcp::socket::shutdown_both, ignored);
    socket.close(ignored);
    {
      std::lock_guard lk(srv.m);
      if (by_client)
        ++srv.stats.clients_closed;
      else if (!on_shutdown)
        ++srv.stats.clients_dropped;
      srv.clients.erase(shared_from_this());
    }
    if (srv.stopping) srv.stopIfDrained();
  }
};

}  // namespace

struct LiveViewServer::Impl : Core {
  using Core::Core;
};

void Core::listen() {
  const std::string where = options.host + ":" + std::to_string(options.port);
  asio::error_code ec;
  tcp::endpoint ep;
  const auto address = asio::ip::make_address(options.host, ec);
  if (!ec) {
    ep = tcp::endpoint(address, static_cast<std::uint16_t>(options.port));
  } else {
    tcp::resolver resolver(io);
    const auto found = resolver.resolve(options.host, std::to_string(options.port), ec);
    if (ec || found.empty()) {
      throw IoError("OpenIGTLink live view: cannot resolve host '" + options.host + "' (" +
                    ec.message() + "); give an IP address such as 127.0.0.1");
    }
    ep = found.begin()->endpoint();
  }
  acceptor.open(ep.protocol(), ec);
  if (!ec) acceptor.set_option(tcp::acceptor::reuse_address(true), ec);
  if (!ec) acceptor.bind(ep, ec);
  if (!ec) acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) {
    throw IoError("OpenIGTLink live view: cannot listen on " + where + ": " + ec.message() +
                  "; another program (a second aecal, PLUS, Slicer's own server) may hold the "
                  "port: choose another port, or 0 for a free one");
  }
  bound_port = acceptor.local_endpoint().port();
}

void Core::accept() {
  acceptor.async_accept([this](const asio::error_code& ec, tcp::socket socket) {
    if (ec == asio::error::operation_aborted) return;
    if (!ec && stopping) {  // accepted just before shutdown() closed the acceptor
      adopt(std::move(socket));
      return;
    }
    if (!acceptor.is_open()) return;
    if (!ec) {
      accept();  // first: a failure below must not stop the server accepting
      adopt(std::move(socket));
      return;
    }
    countError();  // e.g. out of file descriptors: retry later rather than spin
    retry.expires_after(std::chrono::milliseconds(100));
    retry.async_wait([this](const asio::error_code& e) {
      if (!e) accept();
    });
  });
}

/// A new client: it first receives the latest value of every device.
void Core::adopt(tcp::socket socket) {
  asio::error_code ignored;
  socket.set_option(tcp::no_delay(true), ignored);  // small messages, sent at once
  if (options.socket_send_buffer_bytes > 0) {
    socket.set_option(asio::socket_base::send_buffer_size(options.socket_send_buffer_bytes),
                      ignored);
  }
  auto client = std::make_shared<Client>(*this, std::move(socket));
  std::vector<std::pair<std::size_t, Device>> latest;
  {
    std::lock_guard lk(m);
    clients.insert(client);
    ++stats.clients_accepted;
    for (std::size_t i = 0; i < kDevices; ++i) {
      const Device& d = devices[i];
      if (!d.name.empty() && d.has_value) latest.emplace_back(i, d);
    }
  }
  client->read();
  for (const auto& [i, d] : latest) {
    client->queued_version[i] = d.version;
    client->send(pack(d));
  }
  if (stopping && !client->writing) client->close(false, true);  // nothing to deliver
}

void Core::armFlush() {
  timer.expires_at(std::max(std::chrono::steady_clock::now(), last_flush + period));
  timer.async_wait([this](const asio::error_code& ec) {
    if (!ec) flush();
  });
}

void Core::flush() {
  std::vector<std::pair<std::size_t, Device>> changed;
  std::vector<std::shared_ptr<Client>> targets;
  {
    std::lock_guard lk(m);
    for (std::size_t i = 0; i < kDevices; ++i) {
      Device& d = devices[i];
      if (d.dirty) changed.emplace_back(i, d);
      d.dirty = false;
    }
    flush_scheduled = false;
    last_flush = std::chrono::steady_clock::now();
    targets.assign(clients.begin(), clients.end());
  }
  for (const auto& [i, d] : changed) {
    Message msg;  // packed once, for the first client that lacks this version
    for (const auto& c : targets) {
      if (c->queued_version[i] == d.version) continue;  // it got this value on connect
      if (!msg) msg = pack(d);
      c->queued_version[i] = d.version;
      c->send(msg);
    }
  }
}

/// The destructor's last act on the server thread: clients that connected but were not yet
/// accepted are taken in, every device's latest value not yet sent goes out, and each client
/// is closed once its queue is written (or after kDrainTimeout, for one that stopped reading).
void Core::shutdown() {
  asio::error_code ec;
  acceptor.non_blocking(true, ec);
  while (!ec && acceptor.is_open()) {
    tcp::socket s(io);
    acceptor.accept(s, ec);
    if (!ec) adopt(std::move(s));
  }
  acceptor.close(ec);
  timer.cancel();
  retry.cancel();
  flush();
  stopping = true;
  std::vector<std::shared_ptr<Client>> all;
  {
    std::lock_guard lk(m);
    all.assign(clients.begin(), clients.end());
  }
  for (auto& c : all) {
    if (!c->writing && c->outq.empty()) c->close(false, true);
  }
  drain_deadline.expires_after(kDrainTimeout);
  drain_deadline.async_wait([this](const asio::error_code& e) {
    if (e) return;  // cancelled: everything was delivered
    std::vector<std::shared_ptr<Client>> left;
    {
      std::lock_guard lk(m);
      left.assign(clients.begin(), clients.end());
    }
    for (auto& c : left) c->close(false, true);
    io.stop();
  });
  stopIfDrained();
}

void Core::stopIfDrained() {
  bool empty = false;
  {
    std::lock_guard lk(m);
    empty = clients.empty();
  }
  if (empty) {
    drain_deadline.cancel();
    io.stop();
  }
}

void Core::publish(std::size_t index, const Eigen::Matrix4d& value) noexcept {
  if (devices[index].name.empty()) return;  // fixed at construction: no lock needed
  if (!value.allFinite()) {
    countError();  // a NaN pose would only hide the model in Slicer
    return;
  }
  try {
    bool post = false;
    {
      std::lock_guard lk(m);
      Device& d = devices[index];
      d.value = value;
      d.stamp_s = wallTimeS();
      d.has_value = true;
      d.dirty = true;
      ++d.version;
      ++stats.updates;
      post = !flush_scheduled;
      flush_scheduled = true;
    }
    if (post) asio::post(io, [this] { armFlush(); });
  } catch (...) {
    std::lock_guard lk(m);
    ++stats.errors;
    flush_scheduled = false;
  }
}

LiveViewServer::LiveViewServer(LiveViewOptions options) {
  checkOptions(options);
  impl_ = std::make_unique<Impl>(std::move(options));
  Impl& d = *impl_;
  d.listen();
  d.accept();
  d.thread = std::thread([&d] {
    auto guard = asio::make_work_guard(d.io);
    for (;;) {
      try {
        d.io.run();
        return;
      } catch (...) {
        d.countError();  // a handler failed (std::bad_alloc): keep serving the others
      }
    }
  });
}

LiveViewServer::~LiveViewServer() {
  Impl& d = *impl_;
  asio::post(d.io, [&d] { d.shutdown(); });
  if (d.thread.joinable()) d.thread.join();
  // Handlers still queued hold clients; release them before the io_context goes.
  std::lock_guard lk(d.m);
  d.clients.clear();
}

int LiveViewServer::port() const { return impl_->bound_port; }

const LiveViewOptions& LiveViewServer::options() const { return impl_->options; }

void LiveViewServer::publishToolToBase(const Eigen::Isometry3d& base_T_tool) noexcept {
  impl_->publish(kToolToBase, base_T_tool.matrix());
}

void LiveViewServer::publishImageToTool(const Eigen::Isometry3d& tool_T_image) noexcept {
  impl_->publish(kImageToTool, tool_T_image.matrix());
}

void LiveViewServer::publishAe(const Eigen::Vector3d& P_base) noexcept {
  Eigen::Matrix4d base_T_ae = Eigen::Matrix4d::Identity();
  base_T_ae.topRightCorner<3, 1>() = P_base;
  impl_->publish(kAe, base_T_ae);
  impl_->publish(kAePoint, base_T_ae);
}

void LiveViewServer::publishGoalToBase(const Eigen::Isometry3d& base_T_tool_goal) noexcept {
  impl_->publish(kGoal, base_T_tool_goal.matrix());
}

std::size_t LiveViewServer::clients() const {
  std::lock_guard lk(impl_->m);
  return impl_->clients.size();
}

LiveViewStats LiveViewServer::stats() const {
  std::lock_guard lk(impl_->m);
  return impl_->stats;
}

}  // namespace aecal::igtl
