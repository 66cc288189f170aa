// The RTDE client against the simulator's RTDE server: negotiation, recipes, streaming rates,
// pause/start, NOT_FOUND / IN_USE.
//
// Timing on a loaded 2-core machine: the wall-clock rate is not asserted tightly. What must
// hold exactly is the stream's integrity: consecutive timestamps differ by exactly one period
// (the server stamps package k with k * period and catches late ticks up), so the package count
// equals the timestamp span / period + 1 (no loss). The count is then only checked to be at
// least half of what 2 s of wall time would give (a slow machine delays, it does not lose).

#include <catch2/catch.hpp>

#include <cmath>
#include <thread>

#include "aecal/core/error.hpp"
#include "aecal/ur/errors.hpp"
#include "ur_bench.hpp"

using namespace aecal;
using namespace std::chrono_literals;
using test::UrBench;

namespace {

/// Stream for `duration` and check integrity; returns the number of packages received.
std::uint64_t streamAndCheck(ur::RtdeClient& client, double period_s,
                             std::chrono::milliseconds duration) {
  const auto first = client.waitForNext(0, 1000ms);
  std::this_thread::sleep_for(duration);
  const auto last = client.waitForNext(first.sequence, 1000ms);
  const auto st = client.stats();
  REQUIRE(first.timestamp_s);
  REQUIRE(last.timestamp_s);
  CHECK(st.non_increasing_timestamps == 0);
  // Timestamps are k * period computed in double: equal steps to ~1e-12 s.
  CHECK(st.min_timestamp_step_s == Approx(period_s).margin(1e-9));
  CHECK(st.max_timestamp_step_s == Approx(period_s).margin(1e-9));
  const double span_periods = (*last.timestamp_s - *first.timestamp_s) / period_s;
  CHECK(static_cast<double>(last.sequence - first.sequence) == Approx(span_periods).margin(1e-6));
  const double wall_expected = static_cast<double>(duration.count()) / 1000.0 / period_s;
  CHECK(static_cast<double>(last.sequence - first.sequence) >= 0.5 * wall_expected);
  return last.sequence - first.sequence;
}

}  // namespace

TEST_CASE("e-Series: v2, controller version, 500 Hz for 2 s without loss") {
  UrBench bench;
  ur::RtdeClient client(bench.rtdeOptions());  // 0 = controller maximum
  client.connect();
  CHECK(client.protocolVersion() == 2);
  CHECK(client.controllerVersion().major == 5);
  CHECK(client.frequencyHz() == 500.0);
  CHECK(client.recipe().id == 1);
  const auto n = streamAndCheck(client, 1.0 / 500.0, 2000ms);
  INFO("packages in 2 s at 500 Hz: " << n);
  CHECK(bench.servers.rtdeStats().skipped_cycles == 0);
  const auto s = *client.latest();
  REQUIRE(s.actual_tcp_pose);
  REQUIRE(s.robot_mode);
  CHECK(*s.robot_mode == ur::rtde::robot_mode::kRunning);
  CHECK(*s.safety_status_bits == ur::rtde::safety_bit::kNormalMode);
  CHECK(*s.runtime_state == ur::rtde::runtime_state::kStopped);
}

TEST_CASE("CB3: 125 Hz for 2 s without loss, and 500 Hz is refused with a clear error") {
  auto copt = UrBench::defaultControllerOptions();
  copt.e_series = false;
  UrBench bench(copt);
  ur::RtdeClient client(bench.rtdeOptions());
  client.connect();
  CHECK(client.controllerVersion().major == 3);
  CHECK(client.frequencyHz() == 125.0);
  streamAndCheck(client, 1.0 / 125.0, 2000ms);

  ur::RtdeClient fast(bench.rtdeOptions(500.0));
  CHECK_THROWS_WITH(fast.connect(), Catch::Contains("at most 125"));
}

TEST_CASE("protocol fallback to v1 when the controller refuses v2") {
  sim_servers::UrServersOptions sopt;
  sopt.max_protocol_version = 1;
  UrBench bench(UrBench::defaultControllerOptions(), sopt);
  ur::RtdeClient client(bench.rtdeOptions());
  client.connect();
  CHECK(client.protocolVersion() == 1);
  CHECK(client.frequencyHz() == 125.0);  // v1 has no frequency field
  const auto a = client.waitForNext(0, 1000ms);
  const auto b = client.waitForNext(a.sequence, 1000ms);
  REQUIRE(a.timestamp_s);
  CHECK(*b.timestamp_s - *a.timestamp_s == Approx(1.0 / 125.0).margin(1e-9));
}

TEST_CASE("timestamps count from the controller's boot and survive pause / start") {
  UrBench bench;
  std::this_thread::sleep_for(300ms);  // the controller has been up for >= 0.3 s
  ur::RtdeClient client(bench.rtdeOptions(125.0));
  client.connect();
  const auto first = client.waitForNext(0, 1000ms);
  CHECK(*first.timestamp_s >= 0.3);

  client.pause();
  // Packages already on the wire may still arrive; after that, silence.
  std::this_thread::sleep_for(100ms);
  const auto before = client.stats().data_packages;
  std::this_thread::sleep_for(300ms);
  CHECK(client.stats().data_packages == before);
  CHECK(client.connected());  // the watchdog does not fire while paused

  client.start();
  const auto seq = client.latest()->sequence;
  const auto resumed = client.waitForNext(seq, 1000ms);
  // Resumed timestamps continue the boot clock: at least the 0.3 s of pause later.
  CHECK(*resumed.timestamp_s >= *first.timestamp_s + 0.3);
  const auto next = client.waitForNext(resumed.sequence, 1000ms);
  CHECK(*next.timestamp_s - *resumed.timestamp_s == Approx(1.0 / 125.0).margin(1e-9));
}

TEST_CASE("recipe ids are per connection") {
  UrBench bench;
  ur::RtdeClient a(bench.rtdeOptions(125.0)), b(bench.rtdeOptions(125.0));
  a.connect();
  b.connect();
  CHECK(a.recipe().id == 1);
  CHECK(b.recipe().id == 1);
  CHECK(bench.servers.rtdeClients() == 2);
  // Both connections stream: two successive packages each, later in controller time by a
  // whole number of 125 Hz periods (timestamps are k * period in double, ~1e-12 s; a cycle
  // the loaded server skipped makes that number 2, not a fraction).
  for (ur::RtdeClient* c : {&a, &b}) {
    const auto first = c->waitForNext(0, 1000ms);
    const auto second = c->waitForNext(first.sequence, 1000ms);
    CHECK(second.sequence > first.sequence);
    REQUIRE(first.timestamp_s);
    REQUIRE(second.timestamp_s);
    const double periods = (*second.timestamp_s - *first.timestamp_s) * 125.0;
    CHECK(periods >= 1.0 - 1e-6);
    CHECK(periods == Approx(std::round(periods)).margin(1e-6));
  }
}

TEST_CASE("NOT_FOUND and IN_USE in the setup reply name the field") {
  sim_servers::UrServersOptions sopt;
  sopt.rtde_in_use_outputs = {"actual_q"};
  UrBench bench(UrBench::defaultControllerOptions(), sopt);
  SECTION("misspelt output") {
    auto o = bench.rtdeOptions();
    o.outputs = {"timestamp", "actual_TCP_pse"};
    ur::RtdeClient client(o);
    try {
      client.connect();
      FAIL("connect succeeded");
    } catch (const ur::RtdeSetupError& e) {
      CHECK(e.field() == "actual_TCP_pse");
      CHECK(e.reason() == "NOT_FOUND");
      CHECK_THAT(e.what(), Catch::Contains("RTDE at 127.0.0.1:"));
    }
    CHECK_FALSE(client.connected());
  }
  SECTION("output owned elsewhere") {
    ur::RtdeClient client(bench.rtdeOptions());  // the default recipe has actual_q
    try {
      client.connect();
      FAIL("connect succeeded");
    } catch (const ur::RtdeSetupError& e) {
      CHECK(e.field() == "actual_q");
      CHECK(e.reason() == "IN_USE");
    }
  }
}

TEST_CASE("every output of UR's record example is served with its documented type") {
  UrBench bench;
  auto o = bench.rtdeOptions(125.0);
  // The recipe of UR's examples/record_configuration.xml.
  o.outputs = {"timestamp",
               "target_q",
               "target_qd",
               "target_qdd",
               "target_current",
               "target_moment",
               "actual_q",
               "actual_qd",
               "actual_current",
               "joint_control_output",
               "actual_TCP_pose",
               "actual_TCP_speed",
               "actual_TCP_force",
               "target_TCP_pose",
               "target_TCP_speed",
               "actual_digital_input_bits",
               "joint_temperatures",
               "actual_execution_time",
               "robot_mode",
               "joint_mode",
               "safety_mode",
               "actual_tool_accelerometer",
               "speed_scaling",
               "target_speed_fraction",
               "actual_momentum",
               "actual_main_voltage",
               "actual_robot_voltage",
               "actual_robot_current",
               "actual_joint_voltage",
               "actual_digital_output_bits",
               "runtime_state"};
  ur::RtdeClient client(o);
  client.connect();
  const auto r = client.recipe();
  using F = ur::rtde::FieldType;
  CHECK(r.types[0] == F::Double);
  CHECK(r.types[15] == F::Uint64);
  CHECK(r.types[19] == F::Vector6Int32);
  CHECK(r.types[21] == F::Vector3d);
  CHECK(r.types[30] == F::Uint32);
  const auto s = client.waitForNext(0, 1000ms);
  CHECK(s.values.size() == o.outputs.size());
}
