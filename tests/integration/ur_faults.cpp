// Faults between the adapters and the controller: the controller drops the client, a peer goes
// silent, malformed and oversize packages. Each must be reported (within 1 s for a lost
// connection), never crash or hang, and reconnect() must bring the data back.

#include <catch2/catch.hpp>

#include <asio.hpp>

#include <thread>

#include "aecal/core/error.hpp"
#include "aecal/ur/errors.hpp"
#include "aecal/ur/rtde_protocol.hpp"
#include "ur_bench.hpp"

using namespace aecal;
using namespace std::chrono_literals;
using test::secondsSince;
using test::UrBench;

namespace {
/// Poll until `pred` or `limit` passes; returns the seconds it took (or `limit`).
template <class Pred>
double timeUntil(Pred pred, double limit_s) {
  const auto t0 = std::chrono::steady_clock::now();
  while (!pred() && secondsSince(t0) < limit_s) std::this_thread::sleep_for(5ms);
  return secondsSince(t0);
}
}  // namespace

TEST_CASE("controller drops the RTDE client: reported within 1 s, reconnect streams again") {
  UrBench bench;
  ur::UrRobot robot(bench.robotOptions());
  const auto before = robot.rtde().waitForNext(0, 1000ms);
  bench.servers.dropRtdeClients();
  const double detected_s =
      timeUntil([&] { return robot.state() == RobotState::Disconnected; }, 2.0);
  CHECK(detected_s < 1.0);
  CHECK_THROWS_AS(robot.pose(), ConnectionError);
  CHECK_THROWS_AS(robot.rtde().waitForNext(robot.rtde().latest()->sequence, 100ms),
                  ConnectionError);
  CHECK_THAT(robot.rtde().lastError().value_or(""), Catch::Contains("closed by the controller"));
  CHECK_THROWS_AS(robot.moveTo(bench.truePose(), MoveLimits{}, 1000ms), ConnectionError);

  robot.reconnect();
  CHECK(robot.rtde().connected());
  // Data really flows again: new samples with advancing timestamps, and a move works.
  const auto a = robot.rtde().waitForNext(before.sequence, 1000ms);
  const auto b = robot.rtde().waitForNext(a.sequence + 50, 2000ms);
  CHECK(*b.timestamp_s > *a.timestamp_s);
  CHECK(*a.timestamp_s > *before.timestamp_s);
  CHECK(robot.rtde().stats().data_packages >= 50);
  CHECK(bench.servers.rtdeStats().connections == 2);
  Eigen::Isometry3d target = robot.pose();
  target.translation().x() += 5.0;
  robot.moveTo(target, MoveLimits{}, 5000ms);
  CHECK((bench.truePose().translation() - target.translation()).norm() <= 0.1 + 1e-9);
}

TEST_CASE("scheduled drop (aecal-sim --drop-rtde-at) closes the stream at that time") {
  sim_servers::UrServersOptions sopt;
  sopt.drop_rtde_at_s = 0.5;
  UrBench bench(UrBench::defaultControllerOptions(), sopt);
  ur::RtdeClient client(bench.rtdeOptions(125.0));
  client.connect();
  const double t = timeUntil([&] { return !client.connected(); }, 3.0);
  CHECK(t < 1.5);
  CHECK_FALSE(client.connected());
  const auto last = client.latest();
  REQUIRE(last);
  CHECK(*last->timestamp_s < 0.5 + 1e-9);
}

TEST_CASE("malformed packages from the controller are errors, not crashes or hangs") {
  UrBench bench;
  ur::RtdeClient client(bench.rtdeOptions(125.0));
  SECTION("size field below the header") {
    client.connect();
    client.waitForNext(0, 1000ms);
    bench.servers.injectRtdeBytes({0x00, 0x02, 'U'});
    CHECK(timeUntil([&] { return !client.connected(); }, 2.0) < 1.0);
    CHECK_THAT(client.lastError().value_or(""), Catch::Contains("below the 3-byte header"));
    CHECK_THROWS_AS(client.waitForNext(client.latest()->sequence, 100ms), ur::ProtocolError);
  }
  SECTION("oversize package") {
    client.connect();
    client.waitForNext(0, 1000ms);
    bench.servers.injectRtdeBytes({0xEA, 0x60, 'U', 0, 0, 0});  // announces 60000 bytes
    CHECK(timeUntil([&] { return !client.connected(); }, 2.0) < 1.0);
    CHECK_THAT(client.lastError().value_or(""), Catch::Contains("60000"));
  }
  SECTION("data package that does not match the recipe") {
    client.connect();
    client.waitForNext(0, 1000ms);
    bench.servers.injectRtdeBytes(ur::rtde::encodePackage(ur::rtde::PackageType::DataPackage,
                                                          std::vector<std::uint8_t>{1, 2, 3}));
    CHECK(timeUntil([&] { return !client.connected(); }, 2.0) < 1.0);
    CHECK_THAT(client.lastError().value_or(""), Catch::Contains("recipe"));
  }
  // In every case a reconnect gets a healthy stream back.
  client.reconnect();
  const auto s = client.waitForNext(client.latest() ? client.latest()->sequence : 0, 1000ms);
  CHECK(s.timestamp_s);
}

TEST_CASE("a peer that sets up the stream and then goes silent is reported within 1 s") {
  // A scripted controller: answers the setup correctly, then never sends a data package (a
  // pulled cable looks like this: the socket stays open).
  asio::io_context io;
  asio::ip::tcp::acceptor acceptor(io, {asio::ip::make_address("127.0.0.1"), 0});
  const auto port = acceptor.local_endpoint().port();
  std::atomic<bool> done{false};
  std::thread peer([&] {
    asio::ip::tcp::socket s(io);
    acceptor.accept(s);
    namespace rtde = ur::rtde;
    rtde::FrameDecoder d;
    std::array<std::uint8_t, 1024> buf{};
    while (!done) {
      asio::error_code ec;
      const std::size_t n = s.read_some(asio::buffer(buf), ec);
      if (ec) break;
      d.feed(std::span<const std::uint8_t>(buf.data(), n));
      while (auto p = d.next()) {
        std::vector<std::uint8_t> reply;
        switch (static_cast<rtde::PackageType>(p->type)) {
          case rtde::PackageType::GetUrControlVersion:
            reply = rtde::encodePackage(rtde::PackageType::GetUrControlVersion,
                                        rtde::controllerVersionReply({5, 11, 0, 0}));
            break;
          case rtde::PackageType::SetupOutputs:
            reply = rtde::encodePackage(rtde::PackageType::SetupOutputs,
                                        rtde::setupOutputsReply(2, 1, {"DOUBLE"}));
            break;
          default:
            reply = rtde::encodePackage(static_cast<rtde::PackageType>(p->type),
                                        rtde::acceptedReply(true));
        }
        asio::write(s, asio::buffer(reply), ec);
      }
    }
  });
  ur::RtdeClientOptions o;
  o.port = port;
  o.outputs = {"timestamp"};
  ur::RtdeClient client(o);
  client.connect();
  const double t = timeUntil([&] { return !client.connected(); }, 3.0);
  CHECK(t < 1.0);
  CHECK_THAT(client.lastError().value_or(""), Catch::Contains("no RTDE data package"));
  done = true;
  client.disconnect();
  peer.join();
}

TEST_CASE("nothing listening: connect fails with ConnectionError naming the endpoint") {
  asio::io_context io;
  std::uint16_t port = 0;
  {
    asio::ip::tcp::acceptor a(io, {asio::ip::make_address("127.0.0.1"), 0});
    port = a.local_endpoint().port();
  }  // closed again: the port is (almost certainly) free and refuses connections
  ur::RtdeClientOptions o;
  o.port = port;
  ur::RtdeClient client(o);
  CHECK_THROWS_AS(client.connect(), ConnectionError);
  CHECK_THROWS_WITH(client.connect(), Catch::Contains("127.0.0.1:" + std::to_string(port)));
}

TEST_CASE("dashboard client: wrong port and refused unlock are clear errors") {
  UrBench bench;
  SECTION("the RTDE port sends no greeting: TimeoutError, no hang") {
    ur::DashboardOptions o;
    o.port = bench.servers.rtdePort();
    o.timeout = 300ms;
    ur::DashboardClient d(o);
    const auto t0 = std::chrono::steady_clock::now();
    CHECK_THROWS_AS(d.connect(), TimeoutError);
    // It waited the 300 ms it was given (a lower bound, which load cannot break), and not the
    // 2 s default (DashboardOptions) or longer: 2 s is 1.7 s above the given timeout, far more
    // than a loaded machine delays a wake-up.
    const double waited_s = secondsSince(t0);
    CHECK(waited_s >= 0.3);
    CHECK(waited_s < std::chrono::duration<double>(ur::DashboardOptions{}.timeout).count());
  }
  SECTION("commands and replies") {
    ur::DashboardOptions o;
    o.port = bench.servers.dashboardPort();
    ur::DashboardClient d(o);
    CHECK(d.robotMode() == ur::rtde::robot_mode::kRunning);  // connects on first use
    CHECK(d.command("programState") == "STOPPED <unnamed>");
    CHECK_THROWS_AS(d.command("robotmode\nquit"), InvalidArgument);
    CHECK(d.command("quit") == "Disconnected");
    // The server closed the connection; the next command reconnects.
    CHECK(d.safetyStatus() == ur::rtde::safety_mode::kNormal);
  }
}
