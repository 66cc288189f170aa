// URScript formatting (numbers only from validated doubles) and the dashboard reply parsers.
// Expected texts are written out by hand from the UR script manual / dashboard server manual.

#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "aecal/core/error.hpp"
#include "aecal/ur/dashboard.hpp"
#include "aecal/ur/errors.hpp"
#include "aecal/ur/rtde_protocol.hpp"
#include "aecal/ur/urscript.hpp"

using namespace aecal;
using namespace aecal::ur;

TEST_CASE("movel program text") {
  Eigen::Matrix<double, 6, 1> p;
  p << 0.4, -0.15, 0.3125, 0.0, 3.14159, -0.0;
  CHECK(urscript::movelProgram(p, 0.5, 0.05) ==
        "def aecal_move():\n"
        "  movel(p[0.400000, -0.150000, 0.312500, 0.000000, 3.141590, 0.000000], a=0.500000, "
        "v=0.050000)\n"
        "end\n");
  CHECK(urscript::stoplProgram(1.2) == "def aecal_stop():\n  stopl(1.200000)\nend\n");
}

TEST_CASE("movel refuses values that are not finite or out of range") {
  Eigen::Matrix<double, 6, 1> p = Eigen::Matrix<double, 6, 1>::Zero();
  CHECK_NOTHROW(urscript::movelProgram(p, 0.5, 0.05));
  for (int i = 0; i < 6; ++i) {
    auto q = p;
    q[i] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_AS(urscript::movelProgram(q, 0.5, 0.05), InvalidArgument);
    q[i] = std::numeric_limits<double>::infinity();
    CHECK_THROWS_AS(urscript::movelProgram(q, 0.5, 0.05), InvalidArgument);
  }
  auto far = p;
  far[0] = 10.5;  // beyond the 10 m bound
  CHECK_THROWS_AS(urscript::movelProgram(far, 0.5, 0.05), InvalidArgument);
  auto spin = p;
  spin[5] = 7.0;  // rotation vector longer than 2 pi
  CHECK_THROWS_AS(urscript::movelProgram(spin, 0.5, 0.05), InvalidArgument);
  CHECK_THROWS_AS(urscript::movelProgram(p, 0.0, 0.05), InvalidArgument);
  CHECK_THROWS_AS(urscript::movelProgram(p, 0.5, -0.05), InvalidArgument);
  CHECK_THROWS_AS(urscript::movelProgram(p, 0.5, 3.5), InvalidArgument);
  CHECK_THROWS_AS(urscript::stoplProgram(std::nan("")), InvalidArgument);
}

TEST_CASE("script numbers are fixed notation, never exponent notation") {
  CHECK(urscript::number(1e-9, "x", 1) == "0.000000");
  CHECK(urscript::number(-1e-9, "x", 1) == "0.000000");
  CHECK(urscript::number(-9.9999996, "x", 10) == "-10.000000");
  CHECK(urscript::number(0.0000015, "x", 1) == "0.000002");
}

TEST_CASE("dashboard robot mode replies") {
  using namespace rtde::robot_mode;
  CHECK(dashboard::parseRobotModeReply("Robotmode: RUNNING") == kRunning);
  CHECK(dashboard::parseRobotModeReply("Robotmode: POWER_OFF\r") == kPowerOff);
  CHECK(dashboard::parseRobotModeReply("  Robotmode:IDLE ") == kIdle);
  CHECK(dashboard::parseRobotModeReply("Robotmode: NO_CONTROLLER") == kNoController);
  CHECK_THROWS_AS(dashboard::parseRobotModeReply("Robotmode: FLYING"), ProtocolError);
  CHECK_THROWS_AS(dashboard::parseRobotModeReply("Safetymode: NORMAL"), ProtocolError);
  CHECK_THROWS_AS(dashboard::parseRobotModeReply(""), ProtocolError);
  CHECK_THROWS_WITH(dashboard::parseRobotModeReply(std::string(500, 'x')),
                    Catch::Contains("..."));  // long replies are quoted truncated
  CHECK(std::string(dashboard::robotModeName(kRunning)) == "RUNNING");
  CHECK(std::string(dashboard::robotModeName(99)) == "UNKNOWN");
}

TEST_CASE("dashboard safety status replies (e-Series safetystatus, CB3 safetymode)") {
  using namespace rtde::safety_mode;
  CHECK(dashboard::parseSafetyStatusReply("Safetystatus: NORMAL") == kNormal);
  CHECK(dashboard::parseSafetyStatusReply("Safetystatus: PROTECTIVE_STOP") == kProtectiveStop);
  CHECK(dashboard::parseSafetyStatusReply("Safetymode: ROBOT_EMERGENCY_STOP") ==
        kRobotEmergencyStop);
  CHECK(dashboard::parseSafetyStatusReply("Safetystatus: SYSTEM_THREE_POSITION_ENABLING_STOP") ==
        13);
  CHECK_THROWS_AS(dashboard::parseSafetyStatusReply("could not understand: 'safetystatus'"),
                  ProtocolError);
}

TEST_CASE("dashboard remote control and unlock replies") {
  CHECK(dashboard::parseRemoteControlReply("true"));
  CHECK_FALSE(dashboard::parseRemoteControlReply("false\r"));
  CHECK_THROWS_AS(
      dashboard::parseRemoteControlReply("could not understand: 'is in remote control'"),
      ProtocolError);
  CHECK_THROWS_AS(dashboard::parseRemoteControlReply("TRUE!"), ProtocolError);
  CHECK(dashboard::parseUnlockProtectiveStopReply("Protective stop releasing"));
  CHECK_FALSE(dashboard::parseUnlockProtectiveStopReply(
      "Cannot unlock protective stop until 5s after occurrence. Always inspect cause of "
      "protective stop before unlocking"));
}
