#pragma once
/// \file
/// The AE board on a pseudo-terminal: writes readings from any aecal::AeSensor (the
/// simulator's SimAeSensor, a test source) as board lines at the frame rate into a pty master,
/// so the real serial adapter (aecal::serial_ae::SerialAeSensor) reads the slave path exactly
/// as it reads /dev/ttyUSB0. Faults on demand: raw bytes on the line (garbage, overlong, cut
/// lines), unplug (the master closes: the reader sees a hang-up and the path disappears) and
/// replug (a new pty, usually under a new path, like a re-enumerated USB adapter).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "aecal/core/devices.hpp"
#include "aecal/serial_ae/line_parser.hpp"

namespace aecal::sim_servers {

class SimController;

/// How the pty AE server paces and writes.
struct PtyAeServerOptions {
  /// Lines per wall-clock second [Hz]: the US frame rate (30 by default). For a simulator
  /// running `time_scale` times real time, use frame rate x time_scale.
  double frame_rate_hz = 30.0;
  /// The board's line format (default "ntotal,dly,es,tc").
  serial_ae::LineFormat format;
  /// Timeout passed to AeSensor::read for each frame [ms] (the sensor's own time base).
  std::chrono::milliseconds source_timeout{100};
  /// If set, a symlink kept pointing at the current slave and removed while unplugged, like
  /// udev's /dev/serial/by-id/... link: readers can always open this one name.
  std::string link_path;
  /// When the source throws IoError (the simulated board unplugged) the pty is unplugged too,
  /// and replugged (new pty) at the first reading the source delivers again.
  bool follow_source_unplug = true;
  /// Called (on the calling or the server thread, without the server's lock) with the new slave
  /// path after every plug and with "" after every unplug, e.g. to print it.
  std::function<void(const std::string& slave_path)> on_plug;
  /// The board's sensitivity command (docs/hardware.md "AE sensitivity command"). When
  /// enabled, lines the reader writes are read once per frame; a command line is passed to
  /// `set_sensitivity` (on the server thread, without the server's lock) and, if the protocol
  /// has one, acknowledged before the next reading line. Other lines are counted and ignored.
  serial_ae::SensitivityProtocol sensitivity;
  /// Applies a commanded level; throws InvalidArgument for one the board refuses (then no
  /// acknowledgement is sent). The AeSensor constructor fills it in (AeSensor::setSensitivity)
  /// when the sensor supports sensitivity and this is empty.
  std::function<void(double level)> set_sensitivity;
};

/// Counters of what the server did (monotonic).
struct PtyAeServerStats {
  std::uint64_t frames = 0;          ///< frame ticks
  std::uint64_t lines_written = 0;   ///< reading lines fully handed to the pty
  std::uint64_t no_reading = 0;      ///< frames where the source gave no reading (timeout, drop)
  std::uint64_t lines_dropped = 0;   ///< readings not written (unplugged, or nobody reading)
  std::uint64_t injected_bytes = 0;  ///< bytes written by injectBytes()
  std::uint64_t plugs = 0;           ///< ptys opened (the first one included)
  std::uint64_t unplugs = 0;         ///< ptys closed
  /// Frames where the source threw something other than IoError, or a replug failed; the
  /// frame thread carries on. The last message is in PtyAeServer::lastError().
  std::uint64_t errors = 0;
  std::uint64_t sensitivity_commands = 0;  ///< sensitivity commands applied (and acknowledged)
  std::uint64_t sensitivity_refused = 0;   ///< commands refused by set_sensitivity
  std::uint64_t unknown_commands = 0;      ///< lines from the reader that are no command
};

/// See file comment. Thread-safe: the frame thread and callers share one mutex.
class PtyAeServer {
 public:
  /// A frame's reading: std::nullopt for "no line this frame"; throw TimeoutError for the same;
  /// throw IoError for "the board is unplugged".
  using Source = std::function<std::optional<AeReading>()>;

  /// Opens the first pty now (slavePath() is valid before start()). Throws IoError if no pty
  /// can be opened, InvalidArgument for a bad frame rate or line format.
  explicit PtyAeServer(Source source, PtyAeServerOptions options = {});
  /// Reads `sensor` once per frame with options.source_timeout, holding `sensor_mutex` (if
  /// given; e.g. SimController::worldMutex()) around each read. `sensor` must outlive the
  /// server.
  PtyAeServer(AeSensor& sensor, PtyAeServerOptions options = {},
              std::recursive_mutex* sensor_mutex = nullptr);
  PtyAeServer(const PtyAeServer&) = delete;
  PtyAeServer& operator=(const PtyAeServer&) = delete;
  /// Stops the frame thread and unplugs.
  ~PtyAeServer();

  /// Start writing a line per frame on a background thread. Idempotent.
  void start();
  /// Stop the frame thread (the pty stays plugged). Idempotent.
  void stop();

  /// Current slave path ("/dev/pts/N"); "" while unplugged.
  std::string slavePath() const;
  /// options.link_path if set, else slavePath(): the name a reader should open.
  std::string devicePath() const;
  bool plugged() const;

  /// Write raw bytes onto the line now (garbage, an overlong or a cut line). Returns the number
  /// of bytes the pty accepted (0 while unplugged).
  std::size_t injectBytes(std::string_view bytes);
  /// Pull the plug: close the pty (its slave path disappears; a reader gets a hang-up).
  void unplug();
  /// Plug in again: a new pty (the kernel may or may not reuse the old number). Returns the
  /// new slave path. Throws IoError if no pty can be opened.
  std::string replug();

  PtyAeServerStats stats() const;
  /// The last error counted in PtyAeServerStats::errors, "" if none.
  std::string lastError() const;

 private:
  void run();
  void tick();
  std::string plugLocked();
  void unplugLocked();
  std::size_t writeLocked(std::string_view bytes);
  void notify(const std::string& path);
  /// Complete lines the reader wrote since the last call (needs the lock).
  std::vector<std::string> takeCommandLinesLocked();

  Source source_;
  PtyAeServerOptions options_;
  mutable std::mutex m_;
  std::condition_variable cv_;
  bool running_ = false;
  std::thread thread_;
  int master_ = -1;
  int slave_ = -1;  // held open so the pty keeps its (raw) settings with no reader attached
  std::string slave_path_;
  bool source_unplugged_ = false;  // unplugged because the source said so (auto replug)
  PtyAeServerStats stats_;
  std::string last_error_;
  std::string command_buf_;  // bytes from the reader without a line end yet
};

/// The serial time of one reading line that simAeSource holds its lines for [s]: 20 bytes of 10
/// bits at 115200 baud, the reader's default (CollectOptions::ae_line_s).
inline constexpr double kSimAeLineS = 20.0 * 10.0 / 115200.0;

/// The source for the simulator's AE behind a SimController (what aecal-sim serves): under the
/// controller's world lock, bring the world to the current wall time (SimController::snapshot)
/// and take the frame that ends then (SimAeSensor::readFrameEndingNow: the clock is not run
/// ahead, so the RTDE stream keeps reporting the arm's pose at wall time); then, outside the
/// lock, hold the line for half a frame (of wall time) and kSimAeLineS before the server
/// writes it: a hardware board's latency as the reader's default models it (docs/simulator.md
/// "aecal-sim's AE timing"). Without the first step nothing would advance simulated time while
/// no RTDE client is connected, so a timed AE unplug fault would never end. `timeout` is
/// ignored (kept for source compatibility). `controller` must outlive the server.
PtyAeServer::Source simAeSource(SimController& controller,
                                std::chrono::milliseconds timeout = std::chrono::milliseconds(100));

}  // namespace aecal::sim_servers
