// The simulator's URScript subset and its controller, without sockets.

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/urscript_subset.hpp"
#include "aecal/ur/urscript.hpp"

using namespace aecal;
using namespace aecal::sim_servers;
using Kind = ScriptCommand::Kind;

TEST_CASE("the program UrRobot sends parses to its numbers") {
  Eigen::Matrix<double, 6, 1> p;
  p << 0.4, -0.15, 0.3125, 0.1, 3.0, -0.2;
  const auto cmds = parseUrScript(ur::urscript::movelProgram(p, 0.5, 0.05));
  REQUIRE(cmds.size() == 1);
  CHECK(cmds[0].kind == Kind::Movel);
  for (int i = 0; i < 6; ++i) CHECK(cmds[0].pose[static_cast<std::size_t>(i)] == p[i]);
  CHECK(cmds[0].a == 0.5);
  CHECK(cmds[0].v == 0.05);
  const auto stop = parseUrScript(ur::urscript::stoplProgram(1.2));
  REQUIRE(stop.size() == 1);
  CHECK(stop[0].kind == Kind::Stopl);
  CHECK(stop[0].a == 1.2);
}

TEST_CASE("subset: bare lines, movej with a pose, positional arguments, comments") {
  const auto cmds = parseUrScript(
      "movej(p[0.1, 0.2, 0.3, 0, 0, 0], 1.4, 1.05)  # joint move to a pose\n"
      "\n"
      "sleep(0.5)\n"
      "movel(p[1e-1, -2E-2, +0.3, 0, 3.14, 0], v=0.25, a=1.2, t=0, r=0)\n"
      "textmsg(\"hello # not a comment\")\n"
      "stopj(2)\n");
  REQUIRE(cmds.size() == 4);
  CHECK(cmds[0].kind == Kind::Movej);
  CHECK(cmds[0].a == 1.4);
  CHECK(cmds[0].v == 1.05);
  CHECK(cmds[1].kind == Kind::Sleep);
  CHECK(cmds[1].t == 0.5);
  CHECK(cmds[2].pose[0] == 0.1);
  CHECK(cmds[2].pose[1] == -0.02);
  CHECK(cmds[2].v == 0.25);
  CHECK(cmds[2].a == 1.2);
  CHECK(cmds[3].kind == Kind::Stopj);
}

TEST_CASE("outside the subset: ParseError with line and column") {
  const auto fails = [](const char* text, const char* what, std::size_t line) {
    try {
      parseUrScript(text);
      FAIL("parsed: " << text);
    } catch (const ParseError& e) {
      CHECK(e.line() == line);
      CHECK_THAT(e.what(), Catch::Contains(what));
    }
  };
  fails("movel([0,0,0,0,0,0])\n", "expected a pose", 1);  // joint vector, not p[...]
  fails("movel(p[0,0,0,0,0])\n", "expected ','", 1);      // five numbers
  fails("def f():\n  set_digital_out(1, True)\nend\n", "set_digital_out", 2);
  fails("def f():\n  movel(p[0,0,0,0,0,0])\n", "no 'end'", 1);
  fails("end\n", "without 'def'", 1);
  fails("movel(p[0,0,0,0,0,0], a=-1)\n", "> 0", 1);
  fails("movel(p[0,0,0,0,0,0], r=0.01)\n", "not supported", 1);
  fails("movel(p[0,0,0,0,0,nan])\n", "expected a number", 1);
  fails("movel(p[0,0,0,0,0,0]) x\n", "unexpected text", 1);
  fails("def a():\nend\ndef b():\nend\n", "only one", 3);
}

TEST_CASE("controller: dashboard replies and scaled time") {
  SimControllerOptions o;
  o.time_scale = 10.0;
  SimController c(sim::SimConfig{}, o);
  CHECK(c.dashboardCommand("robotmode") == "Robotmode: RUNNING");
  CHECK(c.dashboardCommand("safetystatus") == "Safetystatus: NORMAL");
  CHECK(c.dashboardCommand("is in remote control") == "true");
  CHECK(c.dashboardCommand("power on the moon") == "could not understand: 'power on the moon'");
  CHECK(c.maxFrequencyHz() == 500.0);
  const auto t0 = std::chrono::steady_clock::now();
  CHECK(c.simTimeAt(t0 + std::chrono::milliseconds(100)) - c.simTimeAt(t0) ==
        Approx(1.0).margin(1e-9));  // 0.1 s of wall time is 1 s of simulated time at x10
  c.protectiveStop();
  CHECK(c.dashboardCommand("safetystatus") == "Safetystatus: PROTECTIVE_STOP");
  // unlock_delay_s defaults to the real controller's 5 s.
  CHECK_THAT(c.unlockProtectiveStop(), Catch::StartsWith("Cannot unlock"));
  CHECK_THROWS_AS(SimController(sim::SimConfig{}, SimControllerOptions{0.0}), InvalidArgument);
}

TEST_CASE("controller runs a two-move program in order, in simulated time") {
  SimControllerOptions o;
  SimController c(sim::SimConfig{}, o);
  const Eigen::Isometry3d start = c.world().robot().truePose();
  Eigen::Isometry3d a = start, b = start;
  a.translation().x() += 10.0;
  b.translation().y() += 10.0;
  const auto pa = toUrPose(a), pb = toUrPose(b);
  // One program from the formatter's own movel lines.
  const auto line = [](const std::string& prog) {
    const auto s = prog.find("movel");
    return prog.substr(s, prog.find('\n', s) - s);
  };
  const std::string program = "def two():\n  " + line(ur::urscript::movelProgram(pa, 0.5, 0.05)) +
                              "\n  " + line(ur::urscript::movelProgram(pb, 0.5, 0.05)) + "\nend\n";
  REQUIRE(c.runProgram(program));
  CHECK(c.snapshotAt(0.0).runtime_state == ur::rtde::runtime_state::kPlaying);
  // start -> a is 10 mm at 50 mm/s, 500 mm/s^2: T = 0.2 + 0.1 = 0.3 s; a -> b is 14.1 mm:
  // T = 0.283 + 0.1 = 0.383 s, starting where the first ends. Half-way through the first move
  // the arm is between start and a; after 0.683 s (+ margin) both are done.
  const double t_start = c.world().nowS();
  c.snapshotAt(t_start + 0.15);
  const double x_mid = c.world().robot().truePose().translation().x() - start.translation().x();
  CHECK(x_mid > 1.0);
  CHECK(x_mid < 9.0);
  const auto end = c.snapshotAt(t_start + 0.75);
  CHECK(end.runtime_state == ur::rtde::runtime_state::kStopped);
  // Executed within RobotConfig::repeatability_mm (0.1 mm) of the last target.
  CHECK((c.world().robot().truePose().translation() - b.translation()).norm() <= 0.1 + 1e-9);
  CHECK(c.programsAccepted() == 1);
  CHECK_FALSE(c.runProgram("movel(j[0])\n"));
  CHECK(c.programsRejected() == 1);
  CHECK(c.lastScriptError().value_or("").find("URScript:1") != std::string::npos);
}
