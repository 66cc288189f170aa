#include "aecal/sim_servers/pty_ae_server.hpp"

#include <fcntl.h>
#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <deque>
#include <filesystem>
#include <memory>
#include <system_error>
#include <thread>
#include <utility>
#include <vector>

#include <fmt/format.h>

#include "aecal/core/error.hpp"
#include "aecal/sim_servers/sim_controller.hpp"

namespace aecal::sim_servers {
namespace {

PtyAeServer::Source sensorSource(AeSensor& sensor, std::chrono::milliseconds timeout,
                                 std::recursive_mutex* sensor_mutex) {
  return [&sensor, timeout, sensor_mutex]() -> std::optional<AeReading> {
    if (sensor_mutex != nullptr) {
      const std::lock_guard<std::recursive_mutex> lock(*sensor_mutex);
      return sensor.read(timeout);
    }
    return sensor.read(timeout);
  };
}

/// Point `link` at `target` atomically (a reader never sees it missing while re-pointed).
void pointLink(const std::string& link, const std::string& target) {
  const std::string tmp = link + ".tmp";
  std::error_code ec;
  std::filesystem::remove(tmp, ec);
  std::filesystem::create_symlink(target, tmp, ec);
  if (!ec) std::filesystem::rename(tmp, link, ec);
  if (ec) {
    throw IoError(
        fmt::format("pty AE server: cannot point link {} at {}: {}", link, target, ec.message()));
  }
}

}  // namespace

PtyAeServer::PtyAeServer(Source source, PtyAeServerOptions options)
    : source_(std::move(source)), options_(std::move(options)) {
  if (!(options_.frame_rate_hz > 0.0) || !(options_.frame_rate_hz <= 10000.0)) {
    throw InvalidArgument(fmt::format("pty AE server frame_rate_hz = {} must be in (0, 10000] Hz",
                                      options_.frame_rate_hz));
  }
  std::string why;
  if (!options_.format.isValid(&why)) {
    throw InvalidArgument(fmt::format("pty AE server line format: {}", why));
  }
  if (!source_) throw InvalidArgument("pty AE server: the reading source is empty");
  if (options_.sensitivity.enabled && !options_.sensitivity.isValid(&why))
    throw InvalidArgument(fmt::format("pty AE server: {}", why));
  std::string path;
  {
    const std::lock_guard<std::mutex> lock(m_);
    path = plugLocked();
  }
  notify(path);
}

namespace {

PtyAeServerOptions withSensorSensitivity(PtyAeServerOptions options, AeSensor& sensor,
                                         std::recursive_mutex* sensor_mutex) {
  if (!options.set_sensitivity && sensor.supportsSensitivity()) {
    options.set_sensitivity = [&sensor, sensor_mutex](double level) {
      if (sensor_mutex != nullptr) {
        const std::lock_guard<std::recursive_mutex> lock(*sensor_mutex);
        sensor.setSensitivity(level);
      } else {
        sensor.setSensitivity(level);
      }
    };
  }
  return options;
}

}  // namespace

PtyAeServer::PtyAeServer(AeSensor& sensor, PtyAeServerOptions options,
                         std::recursive_mutex* sensor_mutex)
    : PtyAeServer(sensorSource(sensor, options.source_timeout, sensor_mutex),
                  withSensorSensitivity(std::move(options), sensor, sensor_mutex)) {}

std::vector<std::string> PtyAeServer::takeCommandLinesLocked() {
  std::vector<std::string> lines;
  if (master_ < 0) return lines;
  char buf[256];
  for (;;) {
    const ssize_t n = ::read(master_, buf, sizeof buf);
    if (n <= 0) break;  // EAGAIN: nothing more; EIO: no reader attached
    command_buf_.append(buf, static_cast<std::size_t>(n));
  }
  std::size_t start = 0;
  for (std::size_t i = 0; i < command_buf_.size(); ++i) {
    if (command_buf_[i] != '\n' && command_buf_[i] != '\r') continue;
    if (i > start) lines.push_back(command_buf_.substr(start, i - start));
    start = i + 1;
  }
  command_buf_.erase(0, start);
  if (command_buf_.size() > 256) command_buf_.clear();  // no line end: noise, not a command
  return lines;
}

PtyAeServer::~PtyAeServer() {
  stop();
  const std::lock_guard<std::mutex> lock(m_);
  unplugLocked();
}

std::string PtyAeServer::plugLocked() {
  int master = -1;
  int slave = -1;
  char name[256] = {};
  if (::openpty(&master, &slave, name, nullptr, nullptr) != 0) {
    throw IoError(fmt::format("pty AE server: cannot open a pseudo-terminal: {}",
                              std::generic_category().message(errno)));
  }
  // Raw, so the bytes reach a reader unchanged even before it sets its own mode; the master is
  // non-blocking so an absent reader can never stall the frame thread.
  termios tio{};
  if (::tcgetattr(slave, &tio) == 0) {
    ::cfmakeraw(&tio);
    (void)::tcsetattr(slave, TCSANOW, &tio);
  }
  (void)::fcntl(master, F_SETFL, ::fcntl(master, F_GETFL) | O_NONBLOCK);
  (void)::fcntl(master, F_SETFD, FD_CLOEXEC);
  (void)::fcntl(slave, F_SETFD, FD_CLOEXEC);
  if (!options_.link_path.empty()) {
    try {
      pointLink(options_.link_path, name);
    } catch (...) {
      ::close(slave);
      ::close(master);
      throw;
    }
  }
  master_ = master;
  slave_ = slave;
  slave_path_ = name;
  source_unplugged_ = false;
  ++stats_.plugs;
  return slave_path_;
}

void PtyAeServer::unplugLocked() {
  if (master_ < 0) return;
  if (!options_.link_path.empty()) {
    std::error_code ec;
    std::filesystem::remove(options_.link_path, ec);  // as udev removes /dev/serial/by-id links
  }
  ::close(slave_);
  ::close(master_);
  master_ = slave_ = -1;
  slave_path_.clear();
  ++stats_.unplugs;
}

void PtyAeServer::notify(const std::string& path) {
  if (options_.on_plug) options_.on_plug(path);
}

void PtyAeServer::start() {
  const std::lock_guard<std::mutex> lock(m_);
  if (running_) return;
  running_ = true;
  thread_ = std::thread([this] { run(); });
}

void PtyAeServer::stop() {
  {
    const std::lock_guard<std::mutex> lock(m_);
    running_ = false;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void PtyAeServer::run() {
  using SteadyClock = std::chrono::steady_clock;
  const auto period = std::chrono::duration_cast<SteadyClock::duration>(
      std::chrono::duration<double>(1.0 / options_.frame_rate_hz));
  SteadyClock::time_point next = SteadyClock::now() + period;
  for (;;) {
    {
      std::unique_lock<std::mutex> lock(m_);
      if (cv_.wait_until(lock, next, [this] { return !running_; })) return;
    }
    // An absolute schedule keeps the mean rate exact; after a stall (loaded machine) skip the
    // missed frames instead of bursting them, as a board would not send them either.
    next += period;
    const SteadyClock::time_point now = SteadyClock::now();
    if (next < now) next = now + period;
    tick();
  }
}

void PtyAeServer::tick() {
  // Commands first: a reading taken after an acknowledged command has the new setting.
  if (options_.sensitivity.enabled) {
    std::vector<std::string> lines;
    {
      const std::lock_guard<std::mutex> lock(m_);
      lines = takeCommandLinesLocked();
    }
    for (const std::string& line : lines) {
      const std::optional<double> level =
          serial_ae::parseSensitivityCommand(line, options_.sensitivity);
      bool applied = false;
      std::string refused;
      if (level && options_.set_sensitivity) {
        try {
          options_.set_sensitivity(*level);  // outside our lock: it may lock the world
          applied = true;
        } catch (const std::exception& e) {
          refused = e.what();
        }
      }
      const std::lock_guard<std::mutex> lock(m_);
      if (!level) {
        ++stats_.unknown_commands;
      } else if (!applied) {
        ++stats_.sensitivity_refused;
        last_error_ = refused.empty() ? "sensitivity command but no set_sensitivity" : refused;
      } else {
        ++stats_.sensitivity_commands;
        const std::string ack = serial_ae::formatSensitivityAck(*level, options_.sensitivity);
        if (!ack.empty() && master_ >= 0) writeLocked(ack);
      }
    }
  }
  std::optional<AeReading> reading;
  bool source_gone = false;
  std::string source_error;
  try {
    reading = source_();  // outside our lock: a source may block for its timeout
  } catch (const TimeoutError&) {
    reading.reset();
  } catch (const IoError&) {
    source_gone = true;
  } catch (const std::exception& e) {
    source_error = e.what();
  }
  std::optional<std::string> plugged_path;
  {
    const std::lock_guard<std::mutex> lock(m_);
    ++stats_.frames;
    if (!source_error.empty()) {
      ++stats_.no_reading;
      ++stats_.errors;
      last_error_ = "reading source: " + source_error;
    } else if (source_gone) {
      ++stats_.no_reading;
      if (options_.follow_source_unplug && master_ >= 0) {
        unplugLocked();
        source_unplugged_ = true;
        plugged_path = std::string();
      }
    } else if (!reading) {
      ++stats_.no_reading;
    } else {
      if (master_ < 0 && source_unplugged_) {
        try {
          plugged_path = plugLocked();
        } catch (const std::exception& e) {  // no pty right now: try again next frame
          ++stats_.errors;
          last_error_ = e.what();
        }
      }
      const std::string line = serial_ae::formatLine(*reading, options_.format);
      if (master_ >= 0 && writeLocked(line) == line.size()) {
        ++stats_.lines_written;
      } else {
        ++stats_.lines_dropped;
      }
    }
  }
  if (plugged_path) notify(*plugged_path);
}

std::size_t PtyAeServer::writeLocked(std::string_view bytes) {
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(master_, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && errno == EINTR) {
      continue;
    } else {
      // EAGAIN: nobody is draining the line and the pty's buffer is full. A UART would send the
      // bytes into the void; dropping them keeps a late reader from getting stale lines.
      break;
    }
  }
  return done;
}

std::size_t PtyAeServer::injectBytes(std::string_view bytes) {
  const std::lock_guard<std::mutex> lock(m_);
  if (master_ < 0) return 0;
  const std::size_t n = writeLocked(bytes);
  stats_.injected_bytes += n;
  return n;
}

void PtyAeServer::unplug() {
  {
    const std::lock_guard<std::mutex> lock(m_);
    if (master_ < 0) return;
    unplugLocked();
    source_unplugged_ = false;  // by hand: stays unplugged until replug()
  }
  notify(std::string());
}

std::string PtyAeServer::replug() {
  std::string path;
  {
    const std::lock_guard<std::mutex> lock(m_);
    unplugLocked();
    path = plugLocked();
  }
  notify(path);
  return path;
}

std::string PtyAeServer::slavePath() const {
  const std::lock_guard<std::mutex> lock(m_);
  return slave_path_;
}

std::string PtyAeServer::devicePath() const {
  if (!options_.link_path.empty()) return options_.link_path;
  return slavePath();
}

bool PtyAeServer::plugged() const {
  const std::lock_guard<std::mutex> lock(m_);
  return master_ >= 0;
}

PtyAeServerStats PtyAeServer::stats() const {
  const std::lock_guard<std::mutex> lock(m_);
  return stats_;
}

std::string PtyAeServer::lastError() const {
  const std::lock_guard<std::mutex> lock(m_);
  return last_error_;
}

PtyAeServer::Source simAeSource(SimController& controller, std::chrono::milliseconds timeout) {
  (void)timeout;  // a frame is read as it ends: nothing to wait for
  using SteadyClock = std::chrono::steady_clock;
  struct Pending {
    SteadyClock::time_point due;
    AeReading reading;
  };
  // Frames taken but not yet due, oldest first. The hold may exceed a frame period (at
  // --time-scale 20 a frame is 1.7 ms of wall time, the line alone 1.74 ms), so frames queue
  // here rather than the frame thread sleeping through its next tick.
  auto pending = std::make_shared<std::deque<Pending>>();
  return [&controller, pending]() -> std::optional<AeReading> {
    const SteadyClock::time_point now = SteadyClock::now();
    double frame_s = 0;  // one frame of wall time
    {
      const std::lock_guard<std::recursive_mutex> lock(controller.worldMutex());
      controller.snapshot();  // world -> wall time, even with no RTDE client driving it
      frame_s = controller.world().config().ae.frame_period_s / controller.options().time_scale;
      const double hold_s = 0.5 * frame_s + kSimAeLineS;
      try {
        pending->push_back({now + std::chrono::duration_cast<SteadyClock::duration>(
                                      std::chrono::duration<double>(hold_s)),
                            controller.world().ae().readFrameEndingNow()});
      } catch (const TimeoutError&) {  // a dropped frame: nothing to send for it
      } catch (const IoError&) {
        pending->clear();  // unplugged: the lines in flight are lost with the cable
        throw;
      }
    }
    // The board's report leaves half a frame after the frame saw the AE, on average, and its
    // line takes its serial time: the latency the reader's default assumes (docs/hardware.md
    // "Search while moving on a UR"). The oldest frame is due within one frame period of this
    // tick; wait for it outside the world's lock (the RTDE stream goes on), then send it. One
    // due only after the next tick waits for that tick.
    const auto next_tick = now + std::chrono::duration_cast<SteadyClock::duration>(
                                     std::chrono::duration<double>(frame_s));
    if (pending->empty() || pending->front().due >= next_tick) return std::nullopt;
    std::this_thread::sleep_until(pending->front().due);
    const AeReading r = pending->front().reading;
    pending->pop_front();
    return r;
  };
}

}  // namespace aecal::sim_servers
