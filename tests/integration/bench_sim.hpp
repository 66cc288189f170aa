#pragma once
// The simulated bench on real bytes, in this process: a SimController in scaled time, its RTDE,
// URScript and dashboard servers on free loopback ports, and its AE board on a pseudo-terminal.
// The real `aecal` binary connects to it as to a UR5 and an AE board.

#include <filesystem>
#include <mutex>
#include <string>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/core/probe.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim_servers/pty_ae_server.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/ur_servers.hpp"
#include "aecal_test/sim_collect.hpp"

namespace aecal::test {

struct BenchSim {
  /// `time_scale` simulated seconds per wall second: the arm moves and the AE frames come that
  /// much faster, so a collection of several observations takes seconds of wall time.
  explicit BenchSim(double time_scale, std::uint64_t seed = 7)
      : BenchSim(time_scale, seededSimConfig(seed)) {}
  /// The bench of `world_config` (e.g. another probe). With `ae_link`, the AE board is also
  /// behind that stable name (like /dev/serial/by-id/...), which a replug re-points.
  BenchSim(double time_scale, const sim::SimConfig& world_config,
           const std::filesystem::path& ae_link = {})
      : controller(world_config, controllerOptions(time_scale)),
        servers(controller),
        ae(sim_servers::simAeSource(controller), aeOptions(controller, time_scale, ae_link)) {
    ae.start();
  }

  static sim_servers::SimControllerOptions controllerOptions(double time_scale) {
    sim_servers::SimControllerOptions o;
    o.time_scale = time_scale;
    return o;
  }
  static sim_servers::PtyAeServerOptions aeOptions(sim_servers::SimController& c, double time_scale,
                                                   const std::filesystem::path& link) {
    sim_servers::PtyAeServerOptions o;
    // One line per simulated frame: the frame rate in wall time is scaled like the world.
    o.frame_rate_hz = time_scale / c.world().config().ae.frame_period_s;
    o.link_path = link.string();
    return o;
  }

  /// What the bench's world was taught and is, read under its lock: a teach file of its O, Px
  /// and Py (with the world's probe if `with_probe`, else none), the water temperature
  /// `aecal --water-temp` takes [deg C], and the true X and probe to check a result against.
  struct Taught {
    io::TeachFile teach;
    double water_c = 0;
    Eigen::Isometry3d X_true = Eigen::Isometry3d::Identity();
    ProbeGeometry probe;
  };
  Taught taught(bool with_probe = true) {
    std::lock_guard lk(controller.worldMutex());
    const sim::World& w = controller.world();
    Taught t;
    static_cast<Teach&>(t.teach) = w.teach();
    t.probe = w.config().probe;
    if (with_probe) t.teach.probe = t.probe;
    t.water_c = w.config().water.temperature_c;
    t.X_true = w.trueToolTImage();
    return t;
  }

  /// --robot 127.0.0.1 and the three ports, as `aecal` takes them.
  std::vector<std::string> robotArgs() const {
    return {"--robot",          "127.0.0.1",
            "--rtde-port",      std::to_string(servers.rtdePort()),
            "--secondary-port", std::to_string(servers.secondaryPort()),
            "--dashboard-port", std::to_string(servers.dashboardPort())};
  }

  /// Eight targets: +-20 deg about each image axis, two at zero rotation (enough for X and its
  /// covariance: 24 equations for 12 unknowns in the closed form); a hardware run of it takes
  /// seconds in scaled time.
  static constexpr const char* kBench8Protocol = R"({"name": "bench8", "targets": [
  {"rotation_deg": [20, 0, 0], "ae_xz_mm": [-8, 20], "label": "rx+20"},
  {"rotation_deg": [-20, 0, 0], "ae_xz_mm": [8, 28], "label": "rx-20"},
  {"rotation_deg": [0, 20, 0], "ae_xz_mm": [8, 22], "label": "ry+20"},
  {"rotation_deg": [0, -20, 0], "ae_xz_mm": [-8, 30], "label": "ry-20"},
  {"rotation_deg": [0, 0, 20], "ae_xz_mm": [-10, 24], "label": "rz+20"},
  {"rotation_deg": [0, 0, -20], "ae_xz_mm": [10, 16], "label": "rz-20"},
  {"rotation_deg": [0, 0, 0], "ae_xz_mm": [-12, 25], "label": "r0a"},
  {"rotation_deg": [0, 0, 0], "ae_xz_mm": [12, 15], "label": "r0b"}]})";

  sim_servers::SimController controller;
  sim_servers::UrServers servers;
  sim_servers::PtyAeServer ae;
};

}  // namespace aecal::test
