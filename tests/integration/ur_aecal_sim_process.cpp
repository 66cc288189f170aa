// aecal-sim as a separate process on free ports: the adapters find it by the ports it prints.

#include <catch2/catch.hpp>

#include <csignal>
#include <cstdio>
#include <map>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

#include "aecal/core/error.hpp"
#include "aecal/ur/ur_robot.hpp"

#ifdef AECAL_SIM_EXE

using namespace std::chrono_literals;

namespace {
/// aecal-sim child with its stdout on a pipe; SIGTERM and reap on destruction.
struct SimProcess {
  pid_t pid = -1;
  FILE* out = nullptr;
  std::map<std::string, std::string> values;

  explicit SimProcess(std::vector<std::string> args) {
    int fds[2];
    REQUIRE(pipe(fds) == 0);
    pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      dup2(fds[1], STDOUT_FILENO);
      close(fds[0]);
      close(fds[1]);
      std::vector<char*> argv;
      std::string exe = AECAL_SIM_EXE;
      argv.push_back(exe.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    out = fdopen(fds[0], "r");
    char line[512];
    while (std::fgets(line, sizeof line, out)) {
      std::string l(line);
      while (!l.empty() && (l.back() == '\n' || l.back() == '\r')) l.pop_back();
      if (l == "ready") break;
      const auto eq = l.find('=');
      if (eq != std::string::npos) values[l.substr(0, eq)] = l.substr(eq + 1);
    }
  }
  ~SimProcess() {
    if (pid > 0) {
      kill(pid, SIGTERM);
      int status = 0;
      waitpid(pid, &status, 0);
    }
    if (out) std::fclose(out);
  }
  std::uint16_t port(const std::string& key) const {
    return static_cast<std::uint16_t>(std::stoi(values.at(key)));
  }
};
}  // namespace

TEST_CASE("aecal-sim serves the UR interfaces on the free ports it prints") {
  SimProcess sim({"--rtde-port", "0", "--secondary-port", "0", "--dashboard-port", "0", "--no-ae",
                  "--unlock-delay", "0", "--duration", "30"});
  REQUIRE(sim.values.count("rtde_port"));
  REQUIRE(sim.values.count("secondary_port"));
  REQUIRE(sim.values.count("dashboard_port"));
  aecal::ur::UrRobotOptions o;
  o.rtde_port = sim.port("rtde_port");
  o.secondary_port = sim.port("secondary_port");
  o.dashboard_port = sim.port("dashboard_port");
  aecal::ur::UrRobot robot(o);
  CHECK(robot.rtde().frequencyHz() == 500.0);
  CHECK(robot.isInRemoteControl());
  const Eigen::Isometry3d start = robot.pose();
  Eigen::Isometry3d target = start;
  target.translation().z() += 10.0;
  robot.moveTo(target, aecal::MoveLimits{}, 5000ms);
  // Reported pose within UrRobotOptions::position_tolerance_mm of the target.
  CHECK((robot.pose().translation() - target.translation()).norm() <= 0.5);
}

TEST_CASE("aecal-sim --protective-stop-at stops a move at that simulated time") {
  SimProcess sim({"--rtde-port", "0", "--secondary-port", "0", "--dashboard-port", "0", "--no-ae",
                  "--protective-stop-at", "1.0", "--duration", "30"});
  aecal::ur::UrRobotOptions o;
  o.rtde_port = sim.port("rtde_port");
  o.secondary_port = sim.port("secondary_port");
  o.dashboard_port = sim.port("dashboard_port");
  aecal::ur::UrRobot robot(o);
  Eigen::Isometry3d target = robot.pose();
  target.translation().x() += 80.0;  // 1.7 s at 50 mm/s: still moving at t = 1 s
  CHECK_THROWS_AS(robot.moveTo(target, aecal::MoveLimits{}, 5000ms), aecal::RobotStopError);
  CHECK(robot.state() == aecal::RobotState::ProtectiveStop);
}

#endif
