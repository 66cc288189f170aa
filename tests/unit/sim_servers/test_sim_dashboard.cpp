// The simulated dashboard server against what Universal_Robots_Client_Library's DashboardClient
// (G5 policy, the one its dashboard_example picks for PolyScope 5) expects. Each pattern below
// is copied by hand from that client's command table or its command functions (it sends a
// command, std::regex_match-es the reply, then polls robotmode or programState until the state
// it waits for shows); the steps are dashboard_example's, in its order.

#include <catch2/catch.hpp>

#include <regex>

#include "aecal/sim_servers/sim_controller.hpp"

using namespace aecal;
using namespace aecal::sim_servers;

namespace {

struct Dashboard {
  SimController c{sim::SimConfig{}, SimControllerOptions{}};
  /// The reply to `command`, which must match `pattern` as the client checks it.
  std::string expect(const std::string& command, const std::string& pattern) {
    const std::string reply = c.dashboardCommand(command);
    CHECK_THAT(reply, Catch::Matches(pattern));
    INFO(command << " -> " << reply);
    CHECK(std::regex_match(reply, std::regex(pattern)));
    return reply;
  }
};

}  // namespace

TEST_CASE("dashboard: URCL's dashboard_example sequence gets the replies and states it waits for") {
  Dashboard d;
  // connect(): the greeting, then PolyscopeVersion, parsed between the first ' ' and ' ('.
  const std::string v = d.expect("PolyscopeVersion", "(?:URSoftware ).*");
  CHECK(v.substr(v.find(' ') + 1, v.find(" (") - v.find(' ') - 1) == "5.11.1.108318");
  d.expect("is in remote control", "(?:true|false)");
  d.expect("power off", "Powering off");
  d.expect("robotmode", "Robotmode: POWER_OFF");
  d.expect("close safety popup", "closing safety popup");
  // A powered-off arm runs no program.
  CHECK_FALSE(d.c.runProgram("sync()\n"));
  d.expect("power on", "Powering on");
  d.expect("robotmode", "Robotmode: (IDLE|RUNNING)");
  d.expect("brake release", "Brake releasing");
  d.expect("robotmode", "Robotmode: RUNNING");
  d.expect("load wait_program.urp", "(?:Loading program: ).*(?:wait_program.urp).*");
  d.expect("programState", "STOPPED wait_program.urp");
  d.expect("play", "Starting program");
  d.expect("programState", "(?:PLAYING ).*");
  d.expect("pause", "Pausing program");
  d.expect("programState", "(?:PAUSED ).*");
  d.expect("play", "Starting program");  // e-Series resumes with play
  d.expect("programState", "(?:PLAYING ).*");
  d.expect("stop", "Stopped");
  d.expect("programState", "(?:STOPPED ).*");
  d.expect("power off", "Powering off");
  d.expect("robotmode", "Robotmode: POWER_OFF");
  d.expect("saveLog", "Log saved to disk");
  d.expect("programState", "(STOPPED|PLAYING|PAUSED) .*");
}

TEST_CASE("dashboard: the information and popup commands of URCL's command table") {
  Dashboard d;
  d.expect("get serial number", "(?:20).*");
  d.expect("get robot model", "(?:UR).*");
  d.expect("get loaded program", "No program loaded");
  d.expect("load /programs/cal.urp", "(?:Loading program: ).*(?:cal.urp).*");
  d.expect("get loaded program", "(?:Loaded program: ).*");
  d.expect("isProgramSaved", "(?:true|false).*");
  d.expect("popup Hello", "showing popup");
  d.expect("close popup", "closing popup");
  d.expect("addToLog calibration started", "Added log message");
  d.expect("get operational mode", "(NONE|MANUAL|AUTOMATIC)");
  d.expect("running", "(?:Program running: ).*");
  d.expect("load installation default.installation",
           "(?:Loading installation: ).*(?:default.installation).*");
  d.expect("load notes.txt", "File not found: notes.txt");
  d.expect("stop", "Failed to execute: stop");  // nothing runs
  d.expect("shutdown", "Shutting down");
  d.expect("robotmode", "Robotmode: POWER_OFF");
  CHECK(d.c.takeProgramMessages() == std::vector<std::string>{"log: calibration started"});
}

TEST_CASE("dashboard: programState names the running program's def, pause holds the arm") {
  Dashboard d;
  Eigen::Isometry3d target = d.c.world().robot().truePose();
  target.translation().x() += 40.0;  // 0.9 s at 50 mm/s
  const Eigen::Vector3d t = target.translation() / 1000.0;
  const std::string move = "movel(p[" + std::to_string(t.x()) + ", " + std::to_string(t.y()) +
                           ", " + std::to_string(t.z()) + ", 0, 3.14159, 0])";
  REQUIRE(d.c.runProgram("def probe_sweep():\n  " + move + "\nend\n"));
  d.expect("programState", "PLAYING probe_sweep");
  const double t0 = d.c.world().nowS();
  d.c.snapshotAt(t0 + 0.3);
  d.expect("pause", "Pausing program");
  d.expect("programState", "PAUSED probe_sweep");
  const Eigen::Vector3d held = d.c.world().robot().truePose().translation();
  d.c.snapshotAt(t0 + 0.6);
  CHECK((d.c.world().robot().truePose().translation() - held).norm() == 0.0);
  d.expect("running", "Program running: false");
}
