// One seed fixes every draw: the same seed gives the same run bit for bit; and a collection's
// worth of moves and readings runs far faster than real time.
#include <chrono>
#include <cstring>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/core/protocol.hpp"
#include "aecal/sim/world.hpp"
#include "sim_test_util.hpp"

using namespace aecal;
using namespace aecal::sim;
using namespace aecal::sim::test;

namespace {

/// Everything observable from a scripted session, as raw doubles.
std::vector<double> session(std::uint64_t seed, int targets, int steps_per_target) {
  SimConfig c;  // all noise on
  c.seed = seed;
  World world(c);
  SimRobot& robot = world.robot();
  SimAeSensor& ae = world.ae();
  std::vector<double> out;
  auto push = [&out](const Eigen::Isometry3d& T) {
    out.insert(out.end(), T.matrix().data(), T.matrix().data() + 16);
  };
  push(world.taught().base_T_tool_O);
  push(world.taught().base_T_tool_Px);
  push(world.taught().base_T_tool_Py);
  const Eigen::Matrix3d R0 = (world.taught().base_T_tool_O * world.trueToolTImage()).linear();
  const Protocol protocol = fullProtocol();
  for (int i = 0; i < targets; ++i) {
    const ProtocolTarget& t =
        protocol.targets[static_cast<std::size_t>(i) % protocol.targets.size()];
    const Eigen::Matrix3d R = R0 * rot(t.rotation_rad);
    // A mid-plane search's worth: steps along image y through the AE, a reading at each.
    for (int k = 0; k < steps_per_target; ++k) {
      const double y = -2.0 + 4.0 * k / steps_per_target;
      const Eigen::Isometry3d goal = world.toolPoseSeeing({t.ae_xz_mm.x(), y, t.ae_xz_mm.y()}, R);
      robot.moveTo(goal, robot.defaultLimits(), std::chrono::milliseconds(60000));
      const AeReading r = ae.read(std::chrono::milliseconds(2000));
      out.push_back(r.dly_samples);
      out.push_back(r.es);
      out.push_back(r.tc);
      out.push_back(r.t_s);
      push(robot.pose());
    }
  }
  out.push_back(world.nowS());
  return out;
}

}  // namespace

TEST_CASE("same seed, same run bit for bit, and another seed differs", "[sim][determinism]") {
  const std::vector<double> a = session(7, 6, 5);
  const std::vector<double> b = session(7, 6, 5);
  const std::vector<double> c = session(8, 6, 5);
  REQUIRE(a.size() == b.size());
  CHECK(std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
  REQUIRE(a.size() == c.size());
  CHECK(std::memcmp(a.data(), c.data(), a.size() * sizeof(double)) != 0);
}

TEST_CASE("a 40-observation collection's worth of moves and readings is fast", "[sim][speed]") {
  // 40 targets x 20 search steps = 800 moves + 800 readings, about what a collection with a
  // mid-plane search at every target does. Generous bound for a loaded 2-core machine; the
  // measured time is printed.
  const auto wall0 = std::chrono::steady_clock::now();
  const std::vector<double> run = session(3, 40, 20);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double simulated_s = run.back();
  WARN("800 moves + 800 readings: wall " << wall_s << " s, simulated " << simulated_s << " s");
  CHECK(wall_s < 5.0);
  CHECK(simulated_s > 100.0 * wall_s);
}
