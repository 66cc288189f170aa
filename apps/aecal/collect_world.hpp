#pragma once
// The world an `aecal collect` / `aecal teach` run works in: the simulator, or a real UR
// controller + AE board + steady clock. Header-only (the CLI's CMake globs only cmd_*.cpp);
// included by cmd_collect.cpp and cmd_teach.cpp.
//
// Built only when aecal::collect, aecal::sim and aecal::io are part of the build (the includer
// checks); the hardware world needs aecal::ur and aecal::serial_ae as well.

#include <memory>
#include <optional>
#include <string>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "aecal/collect/journal.hpp"
#include "aecal/core/dataset.hpp"
#include "aecal/core/devices.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/steady_clock.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim/world.hpp"
#if __has_include("aecal/ur/ur_robot.hpp") && __has_include("aecal/serial_ae/serial_ae_sensor.hpp")
#include "aecal/serial_ae/serial_ae_sensor.hpp"
#include "aecal/ur/ur_robot.hpp"
#define AECAL_CLI_HAVE_HARDWARE 1
#endif

namespace aecal::cli {

/// Devices, time and what is known about them, for one run.
class CollectWorld {
 public:
  CollectWorld() = default;
  CollectWorld(const CollectWorld&) = delete;
  CollectWorld& operator=(const CollectWorld&) = delete;
  virtual ~CollectWorld() = default;

  virtual Robot& robot() = 0;
  virtual AeSensor& ae() = 0;
  virtual Clock& clock() = 0;
  /// The probe geometry to localise with (its speed of sound is set by the caller).
  virtual ProbeGeometry probe() const = 0;
  /// Water temperature the world knows [deg C] (the simulator's); nullopt on hardware, where
  /// the user must say (--water-temp or --sos).
  virtual std::optional<double> waterTemperatureC() const { return std::nullopt; }
  /// Ground truth (simulator only).
  virtual std::optional<GroundTruth> truth() const { return std::nullopt; }
  /// The journal header's context: enough to rebuild this world on --resume.
  virtual nlohmann::json context() const = 0;
  /// "simulated world" / "UR at 192.0.2.10, AE board on /dev/ttyUSB0".
  virtual std::string description() const = 0;
  /// The simulated world, when this is one (manual mode jogs it; tests read its truth).
  virtual sim::World* simWorld() { return nullptr; }
};

/// The simulator in process (its own simulated Clock).
class SimCollectWorld final : public CollectWorld {
 public:
  explicit SimCollectWorld(const sim::SimConfig& config) : world_(config) {}
  Robot& robot() override { return world_.robot(); }
  AeSensor& ae() override { return world_.ae(); }
  Clock& clock() override { return world_.clock(); }
  ProbeGeometry probe() const override { return world_.config().probe; }
  std::optional<double> waterTemperatureC() const override {
    return world_.config().water.temperature_c;
  }
  std::optional<GroundTruth> truth() const override { return world_.groundTruth(); }
  nlohmann::json context() const override {
    return {{"world", "sim"}, {"sim_config", nlohmann::json(world_.config())}};
  }
  std::string description() const override { return "simulated world"; }
  sim::World* simWorld() override { return &world_; }

 private:
  sim::World world_;
};

/// Where the real devices are. Ports default to the UR controller's standard ones.
struct HardwareEndpoints {
  std::string robot_host;  ///< "192.168.1.10" or "192.168.1.10:30004" (RTDE port)
  std::string ae_device;   ///< "/dev/ttyUSB0", better /dev/serial/by-id/...
  std::optional<int> rtde_port, secondary_port, dashboard_port;
  int baud = 115200;
};

#ifdef AECAL_CLI_HAVE_HARDWARE

/// Splits "host[:port]"; a port in the host string is the RTDE port.
inline std::pair<std::string, std::optional<int>> splitHostPort(const std::string& host_port) {
  const auto colon = host_port.rfind(':');
  if (colon == std::string::npos || host_port.find(':') != colon) return {host_port, std::nullopt};
  const std::string port = host_port.substr(colon + 1);
  int p = -1;
  try {
    std::size_t used = 0;
    p = std::stoi(port, &used);
    if (used != port.size()) p = -1;
  } catch (const std::exception&) {
    p = -1;
  }
  if (p < 1 || p > 65535)
    throw InvalidArgument(fmt::format(
        "--robot '{}': '{}' is not a TCP port; give HOST or HOST:PORT (e.g. 192.168.1.10:30004)",
        host_port, port));
  return {host_port.substr(0, colon), p};
}

inline std::uint16_t tcpPort(int p, const char* option) {
  if (p < 1 || p > 65535)
    throw InvalidArgument(fmt::format("{} {} is not a TCP port (1..65535)", option, p));
  return static_cast<std::uint16_t>(p);
}

/// Connects to the UR controller (RTDE now; URScript and dashboard on use). Errors name the
/// host and port and what to check.
inline std::unique_ptr<ur::UrRobot> connectRobot(const HardwareEndpoints& e) {
  const auto [host, port_in_host] = splitHostPort(e.robot_host);
  ur::UrRobotOptions o;
  o.host = host;
  if (port_in_host) o.rtde_port = tcpPort(*port_in_host, "--robot HOST:PORT");
  if (e.rtde_port) o.rtde_port = tcpPort(*e.rtde_port, "--rtde-port");
  if (e.secondary_port) o.secondary_port = tcpPort(*e.secondary_port, "--secondary-port");
  if (e.dashboard_port) o.dashboard_port = tcpPort(*e.dashboard_port, "--dashboard-port");
  try {
    return std::make_unique<ur::UrRobot>(o);
  } catch (const InvalidArgument&) {
    throw;
  } catch (const Error& err) {
    throw ConnectionError(fmt::format(
        "cannot reach the UR controller at {} (RTDE port {}): {}\n  what to do: check that the "
        "controller is booted and on the network (ping {}; 'nc {} {}' must answer), that RTDE "
        "is enabled (e-Series: Settings > Security > Services), and the --robot address "
        "(docs/hardware.md 'UR controller')",
        host, o.rtde_port, err.what(), host, host, o.dashboard_port));
  }
}

/// Opens the AE board, stamping readings with `clock`. Errors name the device.
inline std::unique_ptr<serial_ae::SerialAeSensor> openAe(const HardwareEndpoints& e,
                                                         const Clock& clock) {
  serial_ae::SerialAeOptions o;
  o.device = e.ae_device;
  o.baud = e.baud;
  o.clock = &clock;
  try {
    return std::make_unique<serial_ae::SerialAeSensor>(o);
  } catch (const InvalidArgument& err) {
    throw InvalidArgument(fmt::format("--ae {} --baud {}: {}", e.ae_device, e.baud, err.what()));
  } catch (const Error& err) {
    throw IoError(fmt::format(
        "cannot open the AE board on {}: {}\n  what to do: check the board's USB cable and "
        "power, the device name (ls /dev/serial/by-id/), and that you may open it (group "
        "'dialout'); docs/hardware.md 'AE board'",
        e.ae_device, err.what()));
  }
}

/// A real UR controller and AE board, on a steady clock.
class HardwareCollectWorld final : public CollectWorld {
 public:
  /// `probe`: the geometry of the probe on the arm (the journal's, the teach file's, else
  /// ProbeGeometry's defaults: 128 elements, 38 mm, 40 MHz receiver, 40 mm depth).
  HardwareCollectWorld(const HardwareEndpoints& endpoints, const ProbeGeometry& probe)
      : endpoints_(endpoints),
        probe_(probe),
        robot_(connectRobot(endpoints)),
        ae_(openAe(endpoints, clock_)) {}
  Robot& robot() override { return *robot_; }
  AeSensor& ae() override { return *ae_; }
  Clock& clock() override { return clock_; }
  ProbeGeometry probe() const override { return probe_; }
  /// The devices as reached, ports included, so `aecal collect --resume JOURNAL` alone
  /// reconnects to them.
  nlohmann::json context() const override {
    const ur::UrRobotOptions defaults;
    const std::optional<int> port_in_host = splitHostPort(endpoints_.robot_host).second;
    return {{"world", "hardware"},
            {"robot", endpoints_.robot_host},
            {"rtde_port", endpoints_.rtde_port.value_or(port_in_host.value_or(defaults.rtde_port))},
            {"secondary_port", endpoints_.secondary_port.value_or(defaults.secondary_port)},
            {"dashboard_port", endpoints_.dashboard_port.value_or(defaults.dashboard_port)},
            {"ae", endpoints_.ae_device},
            {"baud", endpoints_.baud}};
  }
  std::string description() const override {
    return fmt::format("{}, AE board on {}", robot_->name(), ae_->name());
  }

 private:
  HardwareEndpoints endpoints_;
  ProbeGeometry probe_;
  SteadyClock clock_;
  std::unique_ptr<ur::UrRobot> robot_;
  std::unique_ptr<serial_ae::SerialAeSensor> ae_;
};

#endif  // AECAL_CLI_HAVE_HARDWARE

/// Connects the hardware world, or explains why this build cannot.
inline std::unique_ptr<CollectWorld> makeHardwareWorld(
    [[maybe_unused]] const HardwareEndpoints& endpoints,
    [[maybe_unused]] const ProbeGeometry& probe) {
  if (endpoints.robot_host.empty() || endpoints.ae_device.empty())
    throw InvalidArgument(
        "real hardware needs both --robot HOST (the UR controller) and --ae DEVICE (the AE "
        "board's serial port)");
#ifdef AECAL_CLI_HAVE_HARDWARE
  return std::make_unique<HardwareCollectWorld>(endpoints, probe);
#else
  throw Error(
      "real hardware (--robot HOST --ae DEVICE) needs the aecal::ur and aecal::serial_ae "
      "adapters, which are not built into this aecal; rebuild with them (docs/hardware.md) "
      "or run on the simulator with --sim");
#endif
}

}  // namespace aecal::cli
