// UR's RTDE control-loop example against the simulator, replayed byte for byte without its
// code: examples/example_control_loop.py of UniversalRobots' RTDE_Python_Client_Library, with
// its control_loop_configuration.xml recipes, against examples/ur/rtde_control_loop.script
// (our URScript of its rtde_control_loop.urp) sent on the secondary interface. The example was
// run against aecal-sim (docs/hardware.md); each step below is one it takes:
//
//   connect, protocol version 2, get_controller_version;
//   send_output_setup(target_q, target_qd, output_int_register_0) at its default 125 Hz;
//   send_input_setup(input_double_register_0..5) -> "setp", (input_int_register_0) -> "watchdog";
//   send_start; then per received state: if output_int_register_0 == 1 and the last move is
//   done, send the other of two set points and watchdog = 1; if output_int_register_0 == 0
//   while a move is pending, the move is confirmed and watchdog = 0; send the watchdog.

#include <catch2/catch.hpp>

#include <asio.hpp>

#include <fstream>
#include <sstream>

#include "aecal/core/ur_pose.hpp"
#include "ur_bench.hpp"
#include "ur_rtde_peer.hpp"

using namespace aecal;
namespace rtde = ur::rtde;
using test::Be;
using test::Peer;
using test::UrBench;

#ifdef AECAL_EXAMPLE_UR_DIR

namespace {

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  REQUIRE(in);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void sendProgram(std::uint16_t port, const std::string& text) {
  asio::io_context io;
  asio::ip::tcp::socket s(io);
  s.connect({asio::ip::make_address("127.0.0.1"), port});
  asio::write(s, asio::buffer(text));
}

std::string payloadText(const rtde::Package& p, std::size_t skip) {
  return std::string(p.payload.begin() + static_cast<std::ptrdiff_t>(skip), p.payload.end());
}

}  // namespace

TEST_CASE("UR's RTDE control-loop example moves the arm between its two set points") {
  sim_servers::SimControllerOptions copt = UrBench::defaultControllerOptions();
  copt.time_scale = 10.0;  // the moves take ~1.5 s of simulated time each
  UrBench bench(copt);
  sendProgram(bench.servers.secondaryPort(),
              readFile(AECAL_EXAMPLE_UR_DIR "/rtde_control_loop.script"));

  Peer peer(bench.servers.rtdePort());
  CHECK(peer.request(rtde::PackageType::RequestProtocolVersion, Be{}.u8(0).u8(2).b).payload ==
        std::vector<std::uint8_t>{1});
  peer.request(rtde::PackageType::GetUrControlVersion, {});
  const auto outputs =
      peer.request(rtde::PackageType::SetupOutputs,
                   Be{}.f64(125.0).str("target_q,target_qd,output_int_register_0").b);
  REQUIRE(payloadText(outputs, 1) == "VECTOR6D,VECTOR6D,INT32");
  const std::uint8_t out_id = outputs.payload[0];
  const auto setp = peer.request(rtde::PackageType::SetupInputs,
                                 Be{}.str("input_double_register_0,input_double_register_1,"
                                          "input_double_register_2,input_double_register_3,"
                                          "input_double_register_4,input_double_register_5")
                                     .b);
  REQUIRE(payloadText(setp, 1) == "DOUBLE,DOUBLE,DOUBLE,DOUBLE,DOUBLE,DOUBLE");
  const auto watchdog =
      peer.request(rtde::PackageType::SetupInputs, Be{}.str("input_int_register_0").b);
  REQUIRE(payloadText(watchdog, 1) == "INT32");
  const std::uint8_t setp_id = setp.payload[0], watchdog_id = watchdog.payload[0];
  CHECK(peer.request(rtde::PackageType::Start, {}).payload == std::vector<std::uint8_t>{1});

  const std::array<double, 6> setp1 = {-0.12, -0.43, 0.14, 0, 3.11, 0.04};
  const std::array<double, 6> setp2 = {-0.12, -0.51, 0.21, 0, 3.11, 0.04};
  std::array<double, 6> current{};
  bool move_completed = true;
  std::int32_t watchdog_value = 0;
  std::vector<std::array<double, 6>> confirmed;
  // 4 moves of <= 7 s of simulated time (the first from the start pose) at 125 Hz.
  for (int n = 0; n < 125 * 30 && confirmed.size() < 4; ++n) {
    const rtde::Package p = peer.reply(rtde::PackageType::DataPackage);
    REQUIRE(p.payload.size() == 1 + 48 + 48 + 4);
    CHECK(p.payload[0] == out_id);
    const std::int32_t out0 = static_cast<std::int32_t>(
        (std::uint32_t{p.payload[97]} << 24) | (std::uint32_t{p.payload[98]} << 16) |
        (std::uint32_t{p.payload[99]} << 8) | std::uint32_t{p.payload[100]});
    if (move_completed && out0 == 1) {
      move_completed = false;
      current = current == setp2 ? setp1 : setp2;
      Be b;
      b.u8(setp_id);
      for (double x : current) b.f64(x);
      peer.send(b.package('U'));
      watchdog_value = 1;
    } else if (!move_completed && out0 == 0) {
      confirmed.push_back(current);
      // The program confirmed the move: the arm is at the set point, within the simulated
      // arm's 0.1 mm repeatability.
      const Eigen::Vector3d at = bench.truePose().translation();
      CHECK((at - Eigen::Vector3d(current[0], current[1], current[2]) * 1000.0).norm() <=
            0.1 + 1e-6);
      move_completed = true;
      watchdog_value = 0;
    }
    peer.send(Be{}.u8(watchdog_id).i32(watchdog_value).package('U'));
  }
  REQUIRE(confirmed.size() == 4);
  CHECK(confirmed[0] == setp2);
  CHECK(confirmed[1] == setp1);
  CHECK(confirmed[2] == setp2);
  CHECK(bench.controller.dashboardCommand("programState") == "PLAYING rtde_control_loop");
  CHECK_FALSE(bench.controller.lastScriptError());
}

TEST_CASE("the control-loop program pauses when the client stops kicking its RTDE watchdog") {
  sim_servers::SimControllerOptions copt = UrBench::defaultControllerOptions();
  copt.time_scale = 10.0;
  UrBench bench(copt);
  sendProgram(bench.servers.secondaryPort(),
              readFile(AECAL_EXAMPLE_UR_DIR "/rtde_control_loop.script"));
  Peer peer(bench.servers.rtdePort());
  peer.request(rtde::PackageType::RequestProtocolVersion, Be{}.u8(0).u8(2).b);
  const auto watchdog =
      peer.request(rtde::PackageType::SetupInputs, Be{}.str("input_int_register_0").b);
  REQUIRE(payloadText(watchdog, 1) == "INT32");
  // The watchdog arms with the first update; then nothing for 1 s (its 1 Hz): PAUSE.
  peer.send(Be{}.u8(watchdog.payload[0]).i32(0).package('U'));
  const auto t0 = std::chrono::steady_clock::now();
  while (bench.controller.dashboardCommand("programState") != "PAUSED rtde_control_loop" &&
         test::secondsSince(t0) < 1.0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  // 1 s of simulated time is 0.1 s of wall time at x10; 1 s of wall time bounds a loaded CI.
  CHECK(bench.controller.dashboardCommand("programState") == "PAUSED rtde_control_loop");
  CHECK(bench.controller.dashboardCommand("play") == "Failed to execute: play");  // nothing loaded
}

#endif
