// The simulator's pty AE server and the real serial adapter together: every byte goes through
// a kernel pseudo-terminal, as it would through a USB serial adapter.
//
// Timing: the server runs at 200 Hz so tests take tenths of a second. Reads that must succeed
// get 2 s (a line is due every 5 ms; the margin is for a loaded 2-core machine). Counting
// checks use the server's own counters, not wall-clock expectations, so a slow machine cannot
// make them fail; only the "never faster than the rate" bound involves time, with +2 frames
// of slack for the first and last tick.
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/serial_ae/serial_ae_sensor.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/sim_servers/pty_ae_server.hpp"
#include "aecal/sim_servers/sim_controller.hpp"

using namespace std::chrono_literals;
using aecal::AeReading;
using aecal::IoError;
using aecal::serial_ae::ReadPolicy;
using aecal::serial_ae::SerialAeOptions;
using aecal::serial_ae::SerialAeSensor;
using aecal::sim_servers::PtyAeServer;
using aecal::sim_servers::PtyAeServerOptions;

namespace {

constexpr auto kArrives = 2000ms;
constexpr double kRateHz = 200.0;

/// A board whose n-th reading is tc = n, dly = 1000 + n/4, es = 1 + n % 128: every value
/// identifies its frame, and DLY exercises a decimal.
class CountingAe final : public aecal::AeSensor {
 public:
  AeReading read(std::chrono::milliseconds /*timeout*/) override {
    const int n = next++;
    AeReading r;
    r.ntotal = 128;
    r.tc = n;
    r.dly_samples = 1000.0 + 0.25 * n;
    r.es = 1 + n % 128;
    return r;
  }
  std::string name() const override { return "counting AE"; }
  std::atomic<int> next{0};
};

PtyAeServerOptions fastOptions() {
  PtyAeServerOptions o;
  o.frame_rate_hz = kRateHz;
  return o;
}

SerialAeSensor queuedReader(const std::string& path) {
  SerialAeOptions o;
  o.device = path;
  o.policy = ReadPolicy::Queued;
  return SerialAeSensor(o);
}

bool sameValues(const AeReading& a, const AeReading& b) {
  return a.ntotal == b.ntotal && a.dly_samples == b.dly_samples && a.es == b.es && a.tc == b.tc;
}

std::filesystem::path tempLinkPath(const std::string& tag) {
  return std::filesystem::temp_directory_path() /
         ("aecal-pty-ae-" + tag + "-" + std::to_string(::getpid()));
}

/// reopen() until it succeeds or `wait` passes (a replug happens on the server's thread).
bool reopenWithin(SerialAeSensor& sensor, std::chrono::milliseconds wait) {
  const auto until = std::chrono::steady_clock::now() + wait;
  while (std::chrono::steady_clock::now() < until) {
    try {
      sensor.reopen();
      return true;
    } catch (const IoError&) {
      std::this_thread::sleep_for(5ms);
    }
  }
  return false;
}

}  // namespace

TEST_CASE("server lines reach the serial adapter unchanged, in order, without loss",
          "[serial_ae][pty_server]") {
  CountingAe source;
  PtyAeServer server(source, fastOptions());
  REQUIRE(server.plugged());
  REQUIRE(server.slavePath().rfind("/dev/pts/", 0) == 0);
  SerialAeSensor reader = queuedReader(server.devicePath());  // open before the first line
  server.start();
  // Frame 0 is the line dropped on open (resync); frames 1.. must all arrive, in order.
  for (int n = 1; n <= 60; ++n) {
    const AeReading r = reader.read(kArrives);
    REQUIRE(r.tc == n);
    CHECK(r.dly_samples == 1000.0 + 0.25 * n);
    CHECK(r.es == 1 + n % 128);
    CHECK(r.ntotal == 128);
  }
  server.stop();
  CHECK(server.stats().lines_dropped == 0);
  CHECK(reader.stats().rejected() == 0);
}

TEST_CASE("every line the server writes is received: count vs expected, rate not exceeded",
          "[serial_ae][pty_server]") {
  CountingAe source;
  PtyAeServer server(source, fastOptions());
  SerialAeSensor reader = queuedReader(server.slavePath());
  const auto t0 = std::chrono::steady_clock::now();
  server.start();
  std::uint64_t received = 0;
  while (std::chrono::steady_clock::now() - t0 < 1s) {
    reader.read(kArrives);
    ++received;
  }
  server.stop();
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  // Drain what was written before stop().
  try {
    for (;;) {
      reader.read(200ms);
      ++received;
    }
  } catch (const aecal::TimeoutError&) {
  }
  const auto st = server.stats();
  CHECK(st.lines_dropped == 0);
  CHECK(received + 1 == st.lines_written);  // + the line dropped on open
  CHECK(static_cast<double>(st.frames) <= elapsed_s * kRateHz + 2.0);
  CHECK(reader.stats().rejected() == 0);
}

TEST_CASE("the simulator's AE through the pty, its garbage frames rejected, not read",
          "[serial_ae][pty_server][sim]") {
  aecal::sim::World world;  // default SimConfig, seed 1: deterministic readings
  world.addFault(aecal::sim::Fault::byCount(aecal::sim::FaultKind::GarbageReading, 15, 10));
  std::mutex sent_m;
  std::vector<AeReading> sent;
  PtyAeServer server(
      [&]() -> std::optional<AeReading> {
        const AeReading r = world.ae().read(100ms);  // 100 ms of sim time > one 33 ms frame
        const std::lock_guard<std::mutex> lock(sent_m);
        sent.push_back(r);
        return r;
      },
      fastOptions());
  SerialAeSensor reader = queuedReader(server.slavePath());
  server.start();
  std::vector<AeReading> got;
  for (int i = 0; i < 30; ++i) got.push_back(reader.read(kArrives));
  server.stop();

  // Expected: what the sim produced after the line dropped on open, minus the lines the
  // parser must reject (computed by the parser's own rules on the formatted line).
  std::vector<AeReading> expected;
  std::size_t invalid = 0;
  {
    const std::lock_guard<std::mutex> lock(sent_m);
    REQUIRE(sent.size() > 30);
    for (std::size_t i = 1; i < sent.size() && expected.size() < got.size(); ++i) {
      std::string line = aecal::serial_ae::formatLine(sent[i]);
      line.pop_back();
      if (aecal::serial_ae::parseLine(line, {}).reading) {
        expected.push_back(sent[i]);
      } else {
        ++invalid;
      }
    }
  }
  REQUIRE(expected.size() == got.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    INFO("reading " << i);
    CHECK(sameValues(got[i], expected[i]));
  }
  // Seed 1 puts ES outside [1, 128] in some of frames 15..24 (ES is drawn in [-128, 256)).
  CHECK(invalid > 0);
  CHECK(reader.stats().out_of_range == invalid);
}

TEST_CASE("injected garbage, overlong and cut lines are counted by the reader, and readings go on",
          "[serial_ae][pty_server]") {
  CountingAe source;
  PtyAeServer server(source, fastOptions());
  SerialAeSensor reader = queuedReader(server.slavePath());
  server.start();
  reader.read(kArrives);
  CHECK(server.injectBytes(std::string("\x00\xff\x13 noise\n", 10)) == 10);
  CHECK(server.injectBytes(std::string(500, '8') + "\n") == 501);
  CHECK(server.injectBytes("128,10") == 6);  // cut: glued to the next line -> 7 columns
  const int before = reader.read(kArrives).tc;
  // Let lines (and the injected bytes) pass, then check the counts.
  for (int i = 0; i < 10; ++i) CHECK(reader.read(kArrives).tc > before);
  server.stop();
  CHECK(reader.stats().garbage == 1);
  CHECK(reader.stats().overlong == 1);
  CHECK(reader.stats().field_count == 1);
  CHECK(server.stats().injected_bytes == 517);
}

TEST_CASE("unplug is an IoError for the reader, and replug gives a new pty that reopen(path) reads",
          "[serial_ae][pty_server]") {
  CountingAe source;
  std::vector<std::string> plug_events;
  std::mutex events_m;
  PtyAeServerOptions o = fastOptions();
  o.on_plug = [&](const std::string& path) {
    const std::lock_guard<std::mutex> lock(events_m);
    plug_events.push_back(path);
  };
  PtyAeServer server(source, o);
  const std::string first_path = server.slavePath();
  SerialAeSensor reader = queuedReader(first_path);
  server.start();
  reader.read(kArrives);

  server.unplug();
  CHECK_FALSE(server.plugged());
  CHECK(server.slavePath().empty());
  struct stat st {};
  CHECK(::stat(first_path.c_str(), &st) != 0);  // the device node is gone, as with USB
  CHECK_THROWS_AS(
      [&] {
        for (;;) reader.read(kArrives);  // lines already buffered may still come first
      }(),
      IoError);
  CHECK_FALSE(reader.isOpen());
  const auto dropped_before = server.stats().lines_dropped;
  std::this_thread::sleep_for(50ms);
  CHECK(server.stats().lines_dropped > dropped_before);  // the board "sends" into the void

  const std::string second_path = server.replug();
  reader.reopen(second_path);
  const int n = reader.read(kArrives).tc;
  CHECK(reader.read(kArrives).tc == n + 1);
  server.stop();
  const std::lock_guard<std::mutex> lock(events_m);
  REQUIRE(plug_events.size() == 3);
  CHECK(plug_events[0] == first_path);
  CHECK(plug_events[1].empty());
  CHECK(plug_events[2] == second_path);
  CHECK(server.stats().plugs == 2);
  CHECK(server.stats().unplugs == 1);
}

TEST_CASE("behind a stable link, reopen() on the same name works after replug",
          "[serial_ae][pty_server]") {
  CountingAe source;
  PtyAeServerOptions o = fastOptions();
  o.link_path = tempLinkPath("link").string();
  PtyAeServer server(source, o);
  CHECK(server.devicePath() == o.link_path);
  CHECK(std::filesystem::read_symlink(o.link_path) == server.slavePath());
  SerialAeSensor reader = queuedReader(server.devicePath());
  server.start();
  reader.read(kArrives);
  server.unplug();
  CHECK_FALSE(std::filesystem::is_symlink(o.link_path));  // removed, as udev does
  CHECK_THROWS_AS(reader.reopen(), IoError);
  server.replug();
  reader.reopen();
  CHECK(reader.name() == o.link_path);
  const int n = reader.read(kArrives).tc;
  CHECK(reader.read(kArrives).tc == n + 1);
  server.stop();
  server.unplug();
  CHECK_FALSE(std::filesystem::exists(o.link_path));
}

TEST_CASE("the simulated board's unplug fault unplugs the pty, and its return replugs it",
          "[serial_ae][pty_server][sim]") {
  aecal::sim::World world;
  // Frames 20..29 find the board unplugged (every read attempt counts as a frame).
  world.addFault(aecal::sim::Fault::byCount(aecal::sim::FaultKind::AeUnplugged, 20, 10));
  PtyAeServerOptions o = fastOptions();
  o.link_path = tempLinkPath("sim").string();
  PtyAeServer server(world.ae(), o);
  SerialAeSensor reader = queuedReader(server.devicePath());
  server.start();
  int readings_before = 0;
  try {
    for (;;) {
      reader.read(kArrives);
      ++readings_before;
    }
  } catch (const aecal::TimeoutError&) {
    FAIL("the unplug was reported as a timeout");
  } catch (const IoError&) {
  }
  // Frames 1..19 were written (frame 0 is dropped on open). A hang-up discards what the reader
  // had not read yet (Linux flushes a hung-up tty's input, as a pulled USB adapter loses what
  // the driver had not delivered), so a reader that fell behind on a loaded machine sees fewer;
  // never more, which would mean a reading from an unplugged board.
  CHECK(readings_before <= 19);
  CHECK(server.stats().lines_written >= 20);
  REQUIRE(reopenWithin(reader, 3000ms));
  reader.read(kArrives);
  server.stop();
  CHECK(server.stats().unplugs == 1);
  CHECK(server.stats().plugs == 2);
  CHECK(server.stats().no_reading >= 10);
}

TEST_CASE("behind a SimController, a timed AE unplug ends on wall time with no RTDE client",
          "[serial_ae][pty_server][sim]") {
  // aecal-sim's set-up: simulated time follows the wall clock (x10 here, so 0.5 s of sim time is
  // 50 ms), the board is unplugged during [0.5, 1.0) s of sim time, and nobody else advances
  // the world. The server must replug once wall time has carried the world past 1.0 s.
  aecal::sim_servers::SimControllerOptions copt;
  copt.time_scale = 10.0;
  aecal::sim_servers::SimController controller(aecal::sim::SimConfig{}, copt);
  {
    const std::lock_guard<std::recursive_mutex> lock(controller.worldMutex());
    controller.world().addFault(
        aecal::sim::Fault::byTime(aecal::sim::FaultKind::AeUnplugged, 0.5, 0.5));
  }
  PtyAeServerOptions o;
  o.frame_rate_hz = 30.0 * copt.time_scale;
  o.link_path = tempLinkPath("controller").string();
  PtyAeServer server(aecal::sim_servers::simAeSource(controller), o);
  SerialAeSensor reader = queuedReader(server.devicePath());
  server.start();
  CHECK_THROWS_AS(
      [&] {
        for (;;) reader.read(kArrives);
      }(),
      IoError);
  REQUIRE(reopenWithin(reader, 3000ms));  // 50 ms of wall time after the unplug, normally
  const AeReading r = reader.read(kArrives);
  CHECK(r.ntotal == 128);
  CHECK(r.t_s > 0.0);
  server.stop();
  CHECK(server.stats().plugs == 2);
}

TEST_CASE("with nobody reading the server never blocks, and a late reader gets fresh lines",
          "[serial_ae][pty_server]") {
  CountingAe source;
  PtyAeServerOptions o = fastOptions();
  o.frame_rate_hz = 2000.0;  // fill the pty's buffer quickly
  PtyAeServer server(source, o);
  server.start();
  std::this_thread::sleep_for(500ms);
  const int sent_before_open = source.next.load();
  SerialAeSensor reader = queuedReader(server.slavePath());
  const AeReading r = reader.read(kArrives);
  CHECK(r.tc >= sent_before_open);  // nothing buffered from before the open
  const auto t0 = std::chrono::steady_clock::now();
  server.stop();
  CHECK(std::chrono::steady_clock::now() - t0 < 1s);  // the frame thread was not stuck
}

TEST_CASE("server options are validated", "[serial_ae][pty_server]") {
  CountingAe source;
  PtyAeServerOptions o;
  o.frame_rate_hz = 0.0;
  CHECK_THROWS_AS(PtyAeServer(source, o), aecal::InvalidArgument);
  o.frame_rate_hz = 30.0;
  o.link_path = "/nonexistent-dir-aecal/ae";
  CHECK_THROWS_AS(PtyAeServer(source, o), IoError);
}
