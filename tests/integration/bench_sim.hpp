#pragma once
// The simulated bench on real bytes, in this process: a SimController in scaled time, its RTDE,
// URScript and dashboard servers on free loopback ports, and its AE board on a pseudo-terminal.
// The real `aecal` binary connects to it as to a UR5 and an AE board.

#include <mutex>
#include <string>
#include <vector>

#include "aecal/sim/config.hpp"
#include "aecal/sim_servers/pty_ae_server.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/ur_servers.hpp"

namespace aecal::test {

struct BenchSim {
  /// `time_scale` simulated seconds per wall second: the arm moves and the AE frames come that
  /// much faster, so a collection of several observations takes seconds of wall time.
  explicit BenchSim(double time_scale, std::uint64_t seed = 7)
      : BenchSim(time_scale, config(seed)) {}
  /// The bench of `world_config` (e.g. another probe).
  BenchSim(double time_scale, const sim::SimConfig& world_config)
      : controller(world_config, controllerOptions(time_scale)),
        servers(controller),
        ae(sim_servers::simAeSource(controller), aeOptions(controller, time_scale)) {
    ae.start();
  }

  static sim::SimConfig config(std::uint64_t seed) {
    sim::SimConfig c;
    c.seed = seed;
    return c;
  }
  static sim_servers::SimControllerOptions controllerOptions(double time_scale) {
    sim_servers::SimControllerOptions o;
    o.time_scale = time_scale;
    return o;
  }
  static sim_servers::PtyAeServerOptions aeOptions(sim_servers::SimController& c,
                                                   double time_scale) {
    sim_servers::PtyAeServerOptions o;
    // One line per simulated frame: the frame rate in wall time is scaled like the world.
    o.frame_rate_hz = time_scale / c.world().config().ae.frame_period_s;
    return o;
  }

  /// --robot 127.0.0.1 and the three ports, as `aecal` takes them.
  std::vector<std::string> robotArgs() const {
    return {"--robot",          "127.0.0.1",
            "--rtde-port",      std::to_string(servers.rtdePort()),
            "--secondary-port", std::to_string(servers.secondaryPort()),
            "--dashboard-port", std::to_string(servers.dashboardPort())};
  }

  sim_servers::SimController controller;
  sim_servers::UrServers servers;
  sim_servers::PtyAeServer ae;
};

}  // namespace aecal::test
