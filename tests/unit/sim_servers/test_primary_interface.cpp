// The primary / secondary client interface bytes against the layout that
// Universal_Robots_Client_Library's PrimaryParser reads (primary_parser.h, robot_state/*.cpp,
// robot_message/version_message.cpp), written out here by hand: a package is int32 size (whole
// package) | uint8 type; robot state (16) is a run of sub-packages uint32 size | uint8 type |
// fields, parsed field by field (a sub-package with bytes left over is "not parsed completely",
// one too short fails the parse); a robot message (20) is uint64 timestamp | int8 source |
// uint8 message type | fields.

#include <catch2/catch.hpp>

#include <bit>
#include <cstring>

#include "aecal/sim_servers/primary_interface.hpp"

using namespace aecal;
using namespace aecal::sim_servers;

namespace {

/// Reads big-endian fields as URCL's BinParser does, and fails the test past the end.
struct Reader {
  const std::vector<std::uint8_t>& b;
  std::size_t pos = 0;
  template <typename T>
  T get() {
    REQUIRE(pos + sizeof(T) <= b.size());
    unsigned char raw[sizeof(T)];
    for (std::size_t i = 0; i < sizeof(T); ++i) raw[i] = b[pos + sizeof(T) - 1 - i];
    pos += sizeof(T);
    T v;
    std::memcpy(&v, raw, sizeof(T));
    return v;
  }
};

ControllerSnapshot snapshot() {
  ControllerSnapshot s;
  s.t_s = 12.3;
  s.actual_tcp_pose = {0.4, -0.1, 0.3, 0.0, 3.1, 0.05};
  s.actual_q = {0.1, -1.5, 1.4, -1.4, -1.6, 0.2};
  s.speed_slider_fraction = 0.5;
  s.runtime_state = ur::rtde::runtime_state::kPlaying;
  return s;
}

}  // namespace

TEST_CASE("primary interface: the version message a client reads on connect, byte for byte") {
  const std::vector<std::uint8_t> expected = {
      0x00, 0x00, 0x00, 0x32,                                                // size 50
      0x14,                                                                  // robot message (20)
      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x05, 0xdc,                        // timestamp 1500 ms
      0xfe,                                                                  // source -2
      0x03,                                                                  // version message
      0x09, 'U',  'R',  'C',  'o',  'n',  't',  'r',  'o', 'l', 0x05, 0x0b,  // major 5, minor 11
      0x00, 0x00, 0x00, 0x01,                                                // bugfix 1
      0x00, 0x01, 0xa7, 0x1e,                                                // build 108318
      'a',  'e',  'c',  'a',  'l',  ' ',  's',  'i',  'm', 'u', 'l',  'a',  't', 'o', 'r'};
  CHECK(primary::versionMessage({5, 11, 1, 108318}, 1.5) == expected);
}

TEST_CASE("primary interface: a text message, byte for byte") {
  const std::vector<std::uint8_t> expected = {0x00, 0x00, 0x00, 0x11, 0x14, 0,    0,   0,  0,
                                              0,    0,    0,    0xfa, 0xfe, 0x00, 'h', 'i'};
  CHECK(primary::textMessage("hi", 0.25) == expected);
}

TEST_CASE("primary interface: robot state sub-packages have the sizes and fields URCL parses") {
  const ControllerSnapshot s = snapshot();
  const auto first = primary::robotStatePackage(s, true);
  const auto later = primary::robotStatePackage(s, false);
  // 5 (header) + robot mode 47 + joint data 251 + cartesian 101 [+ kinematics 225 +
  // configuration 445 in the first package after connect].
  CHECK(first.size() == 1074);
  CHECK(later.size() == 404);

  Reader r{first};
  CHECK(r.get<std::int32_t>() == 1074);
  CHECK(r.get<std::uint8_t>() == 16);
  // Robot mode data: URCL's RobotModeData::parseWith.
  CHECK(r.get<std::uint32_t>() == 47);
  CHECK(r.get<std::uint8_t>() == 0);
  CHECK(r.get<std::uint64_t>() == 12300);  // ms
  CHECK(r.get<std::uint8_t>() == 0);       // real robot connected: no, a simulator
  CHECK(r.get<std::uint8_t>() == 0);       // real robot enabled
  CHECK(r.get<std::uint8_t>() == 1);       // power on
  CHECK(r.get<std::uint8_t>() == 0);       // emergency stopped
  CHECK(r.get<std::uint8_t>() == 0);       // protective stopped
  CHECK(r.get<std::uint8_t>() == 1);       // program running
  CHECK(r.get<std::uint8_t>() == 0);       // program paused
  CHECK(r.get<std::int8_t>() == 7);        // ROBOT_MODE_RUNNING
  CHECK(r.get<std::uint8_t>() == 0);       // control mode
  CHECK(r.get<double>() == 0.5);           // target speed fraction
  CHECK(r.get<double>() == 0.5);           // speed scaling
  CHECK(r.get<double>() == 1.0);           // target speed fraction limit
  CHECK(r.get<std::uint8_t>() == 0);       // reserved
  // Joint data: 6 x (q_actual, q_target, qd_actual, I, V, T_motor, T_micro, joint mode).
  CHECK(r.get<std::uint32_t>() == 251);
  CHECK(r.get<std::uint8_t>() == 1);
  for (std::size_t j = 0; j < 6; ++j) {
    CHECK(r.get<double>() == s.actual_q[j]);
    CHECK(r.get<double>() == s.actual_q[j]);
    r.get<double>();
    for (int k = 0; k < 4; ++k) r.get<float>();
    CHECK(r.get<std::uint8_t>() == 253);  // JOINT_RUNNING_MODE
  }
  // Cartesian info: the TCP pose, then the TCP offset.
  CHECK(r.get<std::uint32_t>() == 101);
  CHECK(r.get<std::uint8_t>() == 4);
  for (std::size_t k = 0; k < 6; ++k) CHECK(r.get<double>() == s.actual_tcp_pose[k]);
  for (int k = 0; k < 6; ++k) CHECK(r.get<double>() == 0.0);
  // Kinematics info: checksums, DH theta, a, d, alpha, calibration status.
  CHECK(r.get<std::uint32_t>() == 225);
  CHECK(r.get<std::uint8_t>() == 5);
  for (int k = 0; k < 6; ++k) r.get<std::uint32_t>();
  for (int k = 0; k < 6; ++k) CHECK(r.get<double>() == 0.0);
  const double ur5_a[6] = {0.0, -0.425, -0.39225, 0.0, 0.0, 0.0};  // UR's UR5 DH table [m]
  const double ur5_d[6] = {0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823};
  for (double a : ur5_a) CHECK(r.get<double>() == Approx(a).margin(1e-15));
  for (double d : ur5_d) CHECK(r.get<double>() == Approx(d).margin(1e-15));
  for (int k = 0; k < 6; ++k) r.get<double>();
  r.get<std::uint32_t>();
  // Configuration data: joint limits, motion limits, 5 defaults, DH a, d, alpha, theta,
  // masterboard version, controller box type, robot type, sub type.
  CHECK(r.get<std::uint32_t>() == 445);
  CHECK(r.get<std::uint8_t>() == 6);
  for (int k = 0; k < 24 + 5 + 24; ++k) r.get<double>();
  r.get<std::int32_t>();
  r.get<std::int32_t>();
  CHECK(r.get<std::int32_t>() == 1);  // URCL RobotType::UR5
  r.get<std::int32_t>();
  CHECK(r.pos == first.size());
}

TEST_CASE("primary interface: power off and protective stop show in robot mode and joint modes") {
  ControllerSnapshot s = snapshot();
  s.robot_mode = ur::rtde::robot_mode::kPowerOff;
  s.safety_status_bits = ur::rtde::safety_bit::kProtectiveStopped;
  s.runtime_state = ur::rtde::runtime_state::kPaused;
  const auto b = primary::robotStatePackage(s, false);
  // Offsets: package header 5, sub-package header 5, timestamp 8, then the 7 flags.
  CHECK(b[5 + 5 + 8 + 2] == 0);      // power on
  CHECK(b[5 + 5 + 8 + 4] == 1);      // protective stopped
  CHECK(b[5 + 5 + 8 + 5] == 0);      // program running
  CHECK(b[5 + 5 + 8 + 6] == 1);      // program paused
  CHECK(b[5 + 5 + 8 + 7] == 3);      // ROBOT_MODE_POWER_OFF
  CHECK(b[5 + 47 + 5 + 40] == 239);  // first joint's mode: JOINT_POWER_OFF
}
