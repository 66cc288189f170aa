// aecal-sim as a separate process on free ports: the adapters find it by the ports it prints.

#include <catch2/catch.hpp>

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <asio.hpp>

#include "aecal/core/error.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/ur/rtde_client.hpp"
#include "aecal/ur/ur_robot.hpp"

#ifdef AECAL_SIM_EXE

using namespace std::chrono_literals;

namespace {
/// aecal-sim child with its stdout on a pipe; SIGTERM and reap on destruction.
struct SimProcess {
  pid_t pid = -1;
  FILE* out = nullptr;
  std::map<std::string, std::string> values;

  /// `stderr_path`: where the child's stderr goes (empty: inherited).
  explicit SimProcess(std::vector<std::string> args, const std::string& stderr_path = {}) {
    int fds[2];
    REQUIRE(pipe(fds) == 0);
    pid = fork();
    REQUIRE(pid >= 0);
    if (pid == 0) {
      dup2(fds[1], STDOUT_FILENO);
      if (!stderr_path.empty()) {
        const int err = open(stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
        if (err >= 0) dup2(err, STDERR_FILENO);
      }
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
  /// Wait for the child to exit by itself; its exit code.
  int wait() {
    int status = 0;
    waitpid(pid, &status, 0);
    pid = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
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
  SimProcess sim({"--rtde-port", "0", "--primary-port", "0", "--secondary-port", "0",
                  "--dashboard-port", "0", "--no-ae", "--unlock-delay", "0", "--duration", "30"});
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
  SimProcess sim({"--rtde-port", "0", "--primary-port", "0", "--secondary-port", "0",
                  "--dashboard-port", "0", "--no-ae", "--protective-stop-at", "1.0", "--duration",
                  "30"});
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

// With the AE board served, its frame reads used to run the World up to one frame (1/30 s)
// ahead of the RTDE stream, and the stop was checked only on the RTDE path: it fired late or
// never (issue 17). Now it strikes at its time in the World. Three runs, each must say so on
// the primary interface (the controller's log: the World's time of the stop) and show it in
// the RTDE stream no later than the package stamped T (each package reports the World at its
// stamp or, when another path has advanced it, later).
TEST_CASE("aecal-sim --protective-stop-at fires at the stated time with the AE board served") {
  for (int run = 0; run < 3; ++run) {
    SimProcess sim({"--rtde-port", "0", "--primary-port", "0", "--secondary-port", "0",
                    "--dashboard-port", "0", "--protective-stop-at", "1.5", "--duration", "30"});
    INFO("run " << run << ", ae_pty=" << sim.values["ae_pty"]);
    asio::io_context io;
    asio::ip::tcp::socket primary(io);
    primary.connect({asio::ip::make_address("127.0.0.1"), sim.port("primary_port")});
    aecal::ur::RtdeClientOptions ro;
    ro.port = sim.port("rtde_port");
    ro.frequency_hz = 500.0;
    // Every package, on the client's thread: waitForNext() returns the newest one and skips
    // those a loaded machine's test thread was too late for, which would move the first stop
    // seen past the first one sent.
    std::mutex m;
    std::optional<double> first_stopped, last_stamp;
    ro.on_sample = [&](const aecal::ur::RtdeSample& s) {
      std::lock_guard lk(m);
      if (s.timestamp_s) last_stamp = *s.timestamp_s;
      if (!first_stopped && s.timestamp_s && s.safety_status_bits &&
          (*s.safety_status_bits & aecal::ur::rtde::safety_bit::kProtectiveStopped))
        first_stopped = *s.timestamp_s;
    };
    aecal::ur::RtdeClient rtde(ro);
    rtde.connect();
    std::uint64_t seq = 0;
    for (;;) {
      seq = rtde.waitForNext(seq, 2000ms).sequence;
      std::lock_guard lk(m);
      REQUIRE(last_stamp);
      REQUIRE(*last_stamp < 3.0);
      if (first_stopped) break;
    }
    const double first_stop_stamp = [&] {
      std::lock_guard lk(m);
      return *first_stopped;
    }();
    CHECK(first_stop_stamp <= 1.5 + 1e-9);
    // Primary-interface packages until the text message: int32 size | uint8 type 20 | uint64
    // timestamp | int8 source | uint8 0 (text) | text.
    std::string text;
    for (int i = 0; i < 50 && text.empty(); ++i) {
      std::array<std::uint8_t, 4> head{};
      asio::read(primary, asio::buffer(head));
      const std::size_t size = (std::size_t{head[0]} << 24) | (std::size_t{head[1]} << 16) |
                               (std::size_t{head[2]} << 8) | head[3];
      REQUIRE(size >= 5);
      std::vector<std::uint8_t> rest(size - 4);
      asio::read(primary, asio::buffer(rest));
      if (rest[0] == 20 && rest.size() > 11 && rest[10] == 0)
        text.assign(rest.begin() + 11, rest.end());
    }
    CHECK(text == "Protective stop at t = 1.500 s (scheduled fault)");
  }
}

TEST_CASE("aecal-sim --bind with a non-loopback address warns on stderr, loopback does not") {
  const auto err_path = std::filesystem::temp_directory_path() /
                        ("aecal_sim_bind_" + std::to_string(getpid()) + ".txt");
  const auto read = [&] {
    std::ifstream in(err_path);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  {
    // 192.0.2.1 (TEST-NET-1) is on no interface here: the warning comes first, then the bind
    // fails, so nothing ever listens beyond loopback.
    SimProcess sim({"--bind", "192.0.2.1", "--rtde-port", "0", "--no-ae", "--duration", "5"},
                   err_path.string());
    CHECK(sim.wait() == 1);
    const std::string err = read();
    CHECK_THAT(err, Catch::Contains("warning: --bind 192.0.2.1 is not a loopback address"));
    CHECK_THAT(err, Catch::Contains("cannot listen on 192.0.2.1"));
  }
  {
    SimProcess sim({"--rtde-port", "0", "--primary-port", "0", "--secondary-port", "0",
                    "--dashboard-port", "0", "--no-ae", "--duration", "0.2"},
                   err_path.string());
    CHECK(sim.values.count("rtde_port") == 1);
    CHECK(sim.wait() == 0);
    CHECK(read().find("warning") == std::string::npos);
  }
  std::filesystem::remove(err_path);
}

TEST_CASE("aecal-sim --protective-stop-in-move 0 says it must be positive, not a 309-digit bound") {
  const auto err_path = std::filesystem::temp_directory_path() /
                        ("aecal_sim_numbers_" + std::to_string(getpid()) + ".txt");
  SimProcess sim({"--protective-stop-in-move", "0", "--no-ae", "--duration", "1"},
                 err_path.string());
  CHECK(sim.wait() != 0);  // a parse error: nothing was served
  std::ifstream in(err_path);
  std::stringstream ss;
  ss << in.rdbuf();
  CHECK_THAT(ss.str(), Catch::Contains(
                           "--protective-stop-in-move: must be a positive number, got '0'"));
  CHECK_THAT(ss.str(), !Catch::Contains("179769313486231570"));
  std::filesystem::remove(err_path);
}

TEST_CASE("aecal-sim --teach-scripts writes moves to the simulated user's taught poses") {
  // The rehearsal of docs/user-guide.md: the scripts move the arm to O, Px, Py for aecal teach,
  // and offset.txt is the offset to give it. Same seed as the process: the same world.
  const auto dir = std::filesystem::temp_directory_path() /
                   ("aecal_sim_teach_" + std::to_string(getpid()));
  {
    SimProcess sim({"--rtde-port", "0", "--primary-port", "0", "--secondary-port", "0",
                    "--dashboard-port", "0", "--no-ae", "--seed", "3", "--teach-scripts",
                    dir.string(), "--duration", "0.2"});
    CHECK(sim.values.at("teach_scripts") == dir.string());
    CHECK(sim.wait() == 0);
  }
  aecal::sim::SimConfig config;
  config.seed = 3;
  const aecal::sim::World world(config);
  const auto read = [&](const char* name) {
    std::ifstream in(dir / name);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  const std::pair<const char*, Eigen::Isometry3d> poses[] = {
      {"O.script", world.taught().base_T_tool_O},
      {"Px.script", world.taught().base_T_tool_Px},
      {"Py.script", world.taught().base_T_tool_Py}};
  for (const auto& [name, pose] : poses) {
    INFO(name);
    const std::string text = read(name);
    const auto open = text.find("movel(p[");
    REQUIRE(open != std::string::npos);
    std::stringstream ss(text.substr(open + 8));
    aecal::UrPose got;
    char comma = 0;
    for (int i = 0; i < 6; ++i) {
      ss >> got(i);
      if (i < 5) ss >> comma;
    }
    // Written with 6 decimals: 0.5 um and 0.5 urad of rounding; compared as transforms.
    const Eigen::Isometry3d back = aecal::fromUrPose(got);
    CHECK((back.translation() - pose.translation()).norm() < 1e-3);
    CHECK((back.linear() - pose.linear()).norm() < 1e-5);
  }
  // offset.txt: x,y,z with 3 decimals [mm], for aecal teach --offset.
  std::stringstream off(read("offset.txt"));
  Eigen::Vector3d o;
  char c1 = 0, c2 = 0;
  off >> o.x() >> c1 >> o.y() >> c2 >> o.z();
  CHECK(c1 == ',');
  CHECK(c2 == ',');
  CHECK((o - world.taught().tool_t_image_offset).norm() < 1e-3);
  std::filesystem::remove_all(dir);
}

#endif
