#pragma once
// A simulated controller with its three servers on free loopback ports, in this process.

#include <chrono>
#include <memory>
#include <thread>

#include "aecal/sim/config.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/ur_servers.hpp"
#include "aecal/ur/rtde_client.hpp"
#include "aecal/ur/ur_robot.hpp"

namespace aecal::test {

struct UrBench {
  explicit UrBench(sim_servers::SimControllerOptions copt = defaultControllerOptions(),
                   sim_servers::UrServersOptions sopt = {})
      : controller(quietConfig(), copt), servers(controller, sopt) {}

  static sim_servers::SimControllerOptions defaultControllerOptions() {
    sim_servers::SimControllerOptions o;
    o.unlock_delay_s = 0.0;  // tests unlock at once
    return o;
  }
  /// Default world with its seed fixed.
  static sim::SimConfig quietConfig() {
    sim::SimConfig c;
    c.seed = 7;
    return c;
  }

  ur::RtdeClientOptions rtdeOptions(double frequency_hz = 0.0) const {
    ur::RtdeClientOptions o;
    o.port = servers.rtdePort();
    o.frequency_hz = frequency_hz;
    return o;
  }
  ur::UrRobotOptions robotOptions() const {
    ur::UrRobotOptions o;
    o.rtde_port = servers.rtdePort();
    o.secondary_port = servers.secondaryPort();
    o.dashboard_port = servers.dashboardPort();
    return o;
  }
  /// The arm's executed pose [mm], from the world's ground truth.
  Eigen::Isometry3d truePose() {
    std::lock_guard lk(controller.worldMutex());
    return controller.world().robot().truePose();
  }

  sim_servers::SimController controller;
  sim_servers::UrServers servers;
};

/// A UrRobot on a fresh UrBench, and the pose its arm is at when connected: the fixture of the
/// tests that drive the arm (TEST_CASE_METHOD(UrBenchRobot, ...)).
struct UrBenchRobot {
  UrBench bench;
  ur::UrRobot robot{bench.robotOptions()};
  const Eigen::Isometry3d start = robot.pose();
};

/// A controller in local control (it ignores every program, as a real e-Series in local mode
/// does) and a UrRobot on it that gives a program 0.5 s to start, not its default: the fixture
/// of the tests that the refusal is an error, and a quick one.
struct LocalControlUr {
  LocalControlUr() : bench(controllerOptions()), robot(robotOptions(bench)) {}

  UrBench bench;
  ur::UrRobot robot;

 private:
  static sim_servers::SimControllerOptions controllerOptions() {
    sim_servers::SimControllerOptions o = UrBench::defaultControllerOptions();
    o.remote_control = false;
    return o;
  }
  static ur::UrRobotOptions robotOptions(const UrBench& b) {
    ur::UrRobotOptions o = b.robotOptions();
    o.program_start_timeout_s = 0.5;
    return o;
  }
};

inline double secondsSince(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

/// `T` moved by `d_base_mm` in the base frame.
inline Eigen::Isometry3d shifted(const Eigen::Isometry3d& T, const Eigen::Vector3d& d_base_mm) {
  Eigen::Isometry3d out = T;
  out.translation() += d_base_mm;
  return out;
}

/// Move limits at `speed_mm_per_s` and 500 mm/s^2.
inline MoveLimits limits(double speed_mm_per_s) {
  MoveLimits l;
  l.speed_mm_per_s = speed_mm_per_s;
  l.accel_mm_per_s2 = 500.0;
  return l;
}

}  // namespace aecal::test
