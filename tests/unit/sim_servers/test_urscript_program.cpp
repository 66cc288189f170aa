// The simulator's URScript: parser errors, the runner's timing semantics on a fake controller,
// and the SimController running programs (no sockets).

#include <catch2/catch.hpp>

#include "aecal/core/error.hpp"
#include "aecal/core/ur_pose.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/sim_servers/urscript_program.hpp"
#include "aecal/sim_servers/urscript_runner.hpp"
#include "aecal/ur/urscript.hpp"

using namespace aecal;
using namespace aecal::sim_servers;
namespace us = aecal::sim_servers::urscript;

namespace {

/// A controller with a 2 ms cycle whose moves take `move_s` and whose registers are arrays.
struct FakeHost final : us::Host {
  double t = 0.0;
  double move_s = 0.05;
  double move_end = -1.0;
  std::vector<MoveCommand> moves;
  std::array<double, 48> in_i{}, out_i{}, out_f{};
  std::vector<std::string> texts;
  std::string watchdog;

  double nowS() const override { return t; }
  double cycleS() const override { return 0.002; }
  void move(const MoveCommand& c) override {
    moves.push_back(c);
    move_end = c.kind == MoveCommand::Kind::Movel ? t + move_s : -1.0;
  }
  bool moving() const override { return t < move_end; }
  double inputRegister(char kind, int i) const override {
    return kind == 'i' ? in_i[static_cast<std::size_t>(i)] : 0.0;
  }
  double outputRegister(char kind, int i) const override {
    return kind == 'i' ? out_i[static_cast<std::size_t>(i)] : out_f[static_cast<std::size_t>(i)];
  }
  void setOutputRegister(char kind, int i, double v) override {
    (kind == 'i' ? out_i : out_f)[static_cast<std::size_t>(i)] = v;
  }
  void setWatchdog(const std::string& variable, double, const std::string& action) override {
    watchdog = variable + " " + action;
  }
  std::array<double, 6> actualTcpPose() override { return {}; }
  std::array<double, 6> targetTcpPose() override { return {}; }
  std::array<double, 6> actualQ() override { return {}; }
  std::array<double, 6> poseOfJoints(const std::array<double, 6>&) override { return {}; }
  void textMessage(const std::string& text) override { texts.push_back(text); }
};

}  // namespace

TEST_CASE("the program UrRobot sends parses to its def name and its numbers") {
  Eigen::Matrix<double, 6, 1> p;
  p << 0.4, -0.15, 0.3125, 0.1, 3.0, -0.2;
  const us::Program prog = us::parseProgram(ur::urscript::movelProgram(p, 0.5, 0.05));
  CHECK(prog.name == "aecal_move");
  REQUIRE(prog.body.size() == 1);
  const us::Expr& call = *prog.body[0].expr;
  CHECK(call.text == "movel");
  REQUIRE(call.args.size() == 3);
  REQUIRE(call.args[0]->kind == us::Expr::Kind::Pose);
  for (std::size_t i = 0; i < 6; ++i)
    CHECK(call.args[0]->args[i]->number == p[static_cast<int>(i)]);
  CHECK(call.keywords[1] == "a");
  CHECK(call.args[1]->number == 0.5);
  CHECK(call.args[2]->number == 0.05);
  CHECK(us::parseProgram("movel(p[0,0,0,0,0,0])\n").name == "<unnamed>");
}

TEST_CASE("outside the language: ParseError with line and column, before anything runs") {
  const auto fails = [](const char* text, const char* what, std::size_t line) {
    try {
      us::parseProgram(text);
      FAIL("parsed: " << text);
    } catch (const ParseError& e) {
      CHECK(e.line() == line);
      CHECK_THAT(e.what(), Catch::Contains(what));
    }
  };
  fails("movel(p[0,0,0,0,0])\n", "6 elements", 1);
  fails("def f():\n  set_digital_out(1, True)\nend\n", "set_digital_out", 2);
  fails("def f():\n  movel(p[0,0,0,0,0,0])\n", "no 'end'", 1);
  fails("def f():\n  if True:\n    sync()\nend\n", "no 'end'", 1);
  fails("end\n", "without 'def'", 1);
  fails("movel(p[0,0,0,0,0,1e999])\n", "expected a number", 1);
  fails("movel(p[0,0,0,0,0,0]) x\n", "unexpected text", 1);
  fails("def a():\nend\ndef b():\nend\n", "one def", 1);
  fails("def f():\n  sync(1)\nend\n", "takes 0 arguments", 2);
  fails("x = = 1\n", "expected an expression", 1);
  fails("def f(x):\nend\n", "without parameters", 1);
}

TEST_CASE("runner: threads take turns, sync waits one cycle, moves and registers") {
  FakeHost host;
  us::Runner runner(host);
  runner.start(us::parseProgram(R"(def t():
  global n = 0
  thread counter():
    while True:
      n = n + 1
      sync()
    end
  end
  thrd = run counter()
  write_output_integer_register(0, 7)
  rtde_set_watchdog("input_int_register_0", 1, "PAUSE")
  sleep(0.01)
  write_output_integer_register(1, n)
  kill thrd
  while read_input_integer_register(0) == 0:
    sync()
  end
  movel(p[0.1, 0.2, 0.3, 0, 3.14, 0], a=1.2, v=0.25)
  write_output_float_register(0, 2.5)
end
)"));
  CHECK(runner.name() == "t");
  runner.step();  // t = 0: main writes 7 and sleeps; counter counts once and syncs
  CHECK(host.out_i[0] == 7);
  CHECK(host.watchdog == "input_int_register_0 PAUSE");
  REQUIRE(runner.nextWakeS());
  CHECK(*runner.nextWakeS() == Approx(0.002));  // the counter's sync: one 2 ms cycle
  for (int k = 1; k <= 5; ++k) {
    host.t = k * 0.002;
    runner.step();
  }
  // In a cycle the threads run before the main program: at t = 10 ms the main program reads n
  // after the counter's increments at 0, 2, 4, 6, 8 and 10 ms: 6. Then it kills the counter.
  CHECK(host.out_i[1] == 6);
  for (int k = 6; k <= 20; ++k) {
    host.t = k * 0.002;
    runner.step();
  }
  CHECK(host.moves.empty());  // waiting for input register 0
  host.in_i[0] = 1;
  host.t = 0.042;
  runner.step();
  REQUIRE(host.moves.size() == 1);
  CHECK(host.moves[0].pose[2] == 0.3);
  CHECK(host.moves[0].a == 1.2);
  CHECK(host.moves[0].v == 0.25);
  host.t = 0.042 + 0.04;  // still moving (50 ms)
  runner.step();
  CHECK(host.out_f[0] == 0.0);
  CHECK(runner.running());
  host.t = 0.042 + 0.05;
  runner.step();
  CHECK(host.out_f[0] == 2.5);
  CHECK_FALSE(runner.running());
  CHECK_FALSE(runner.takeError());
}

TEST_CASE("runner: a loop that never waits ends the program as an infinite loop") {
  FakeHost host;
  us::Runner runner(host);
  runner.start(us::parseProgram("def spin():\n  while True:\n    x = 1\n  end\nend\n"));
  runner.step();
  CHECK_FALSE(runner.running());
  const auto e = runner.takeError();
  REQUIRE(e);
  CHECK_THAT(*e, Catch::Contains("infinite loop") && Catch::Contains("'spin' at line 3"));
}

TEST_CASE("runner: pause stops the move and resume commands it again") {
  FakeHost host;
  us::Runner runner(host);
  runner.start(us::parseProgram("movel(p[0.1, 0.2, 0.3, 0, 3.14, 0], v=0.1)\n"));
  runner.step();
  REQUIRE(host.moves.size() == 1);
  host.t = 0.01;
  runner.pause();
  REQUIRE(host.moves.size() == 2);
  CHECK(host.moves[1].kind == MoveCommand::Kind::Stopl);
  CHECK(runner.paused());
  runner.resume();
  REQUIRE(host.moves.size() == 3);
  CHECK(host.moves[2].pose[0] == 0.1);
  CHECK(host.moves[2].v == 0.1);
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
  SimControllerOptions frozen;
  frozen.time_scale = 0.0;
  CHECK_THROWS_AS(SimController(sim::SimConfig{}, frozen), InvalidArgument);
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
  CHECK(c.dashboardCommand("programState") == "PLAYING two");  // the program's def name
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
  CHECK_FALSE(c.runProgram("movel(p[0])\n"));
  CHECK(c.programsRejected() == 1);
  CHECK(c.lastScriptError().value_or("").find("URScript:1") != std::string::npos);
}

TEST_CASE("controller: an argument the simulator does not model is a runtime error") {
  SimController c(sim::SimConfig{}, SimControllerOptions{});
  const auto p = toUrPose(c.world().robot().truePose());
  REQUIRE(c.runProgram("def blend():\n  movel(p[" + std::to_string(p[0]) +
                       ", 0, 0.3, 0, 3.14, 0], r=0.01)\nend\n"));
  CHECK(c.snapshotAt(c.world().nowS() + 0.01).runtime_state == ur::rtde::runtime_state::kStopped);
  CHECK_THAT(c.lastScriptError().value_or(""),
             Catch::Contains("'blend' at line 2") && Catch::Contains("not supported"));
  CHECK_THAT(c.takeProgramMessages().back(), Catch::Contains("not supported"));
}
