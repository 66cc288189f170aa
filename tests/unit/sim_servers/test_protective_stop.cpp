// The simulator's protective-stop fault injector fires at the stated point, whichever path
// advances the clock. A board that reads ahead of the RTDE stream (SimAeSensor::read runs the
// World to its next frame slot; aecal-sim's board did so before it took frames as they end,
// docs/simulator.md "aecal-sim's AE timing"), and the stop used to be checked only when the
// RTDE path advanced the World: with the board served it fired late or never (issue 17: across
// 7 runs the pause came after 0, 2, 2, 2, 6, 11 observations, once not at all).

#include <catch2/catch.hpp>

#include "aecal/core/ur_pose.hpp"
#include "aecal/sim_servers/sim_controller.hpp"
#include "aecal/ur/urscript.hpp"

using namespace aecal;
using namespace aecal::sim_servers;

namespace {

/// The interleaving of aecal-sim with a board and an RTDE client: a frame read (the World
/// runs to the next frame slot, 1/30 s ahead), then the RTDE ticks of that frame, stamped
/// behind the World's time.
void runLikeAecalSim(SimController& c, double until_s) {
  while (c.world().nowS() < until_s) {
    std::lock_guard lk(c.worldMutex());
    c.world().ae().read(std::chrono::milliseconds(1000));
    const double frame_t = c.world().nowS();
    for (double t = frame_t - 1.0 / 30.0; t < frame_t; t += 0.002) c.snapshotAt(t);
  }
}

std::string movel(const Eigen::Isometry3d& target) {
  const std::string p = ur::urscript::movelProgram(toUrPose(target), 0.5, 0.05);
  const auto s = p.find("movel");
  return p.substr(s, p.find('\n', s) - s);
}

}  // namespace

TEST_CASE(
    "a protective stop scheduled at T strikes at T during a move while the AE board reads ahead") {
  SimController c(sim::SimConfig{}, SimControllerOptions{});
  const Eigen::Isometry3d start = c.world().robot().truePose();
  Eigen::Isometry3d target = start;
  target.translation().x() += 80.0;  // 80 mm at 50 mm/s: 1.7 s, still moving at T
  const double T = 0.5;
  c.scheduleProtectiveStop(T);
  REQUIRE(c.runProgram("def long():\n  " + movel(target) + "\nend\n"));
  const double t0 = c.world().nowS();  // the move starts here (a few ms after construction)
  REQUIRE(t0 < 0.1);
  runLikeAecalSim(c, 1.0);
  REQUIRE(c.world().robot().state() == RobotState::ProtectiveStop);
  // The arm stopped where the trapezoid put it at T: 2.5 mm of acceleration (0.1 s at
  // 500 mm/s^2) then 50 mm/s. The target's repeatability offset changes the path's length, not
  // the distance covered by T in the cruise, so the check is to rounding (1e-6 mm).
  const double travelled =
      (c.world().robot().truePose().translation() - start.translation()).norm();
  CHECK(travelled == Approx(2.5 + 50.0 * (T - t0 - 0.1)).margin(1e-6));
  // The RTDE stream reports it from the first package at or after T.
  CHECK(c.snapshotAt(T).safety_mode == ur::rtde::safety_mode::kProtectiveStop);
  CHECK(c.dashboardCommand("programState") == "STOPPED <unnamed>");
}

TEST_CASE("a protective stop scheduled between moves holds the arm, and the next move is refused") {
  SimController c(sim::SimConfig{}, SimControllerOptions{});
  c.scheduleProtectiveStop(0.3);
  runLikeAecalSim(c, 0.25);
  CHECK(c.world().robot().state() == RobotState::Ready);
  runLikeAecalSim(c, 0.35);
  REQUIRE(c.world().robot().state() == RobotState::ProtectiveStop);
  Eigen::Isometry3d target = c.world().robot().truePose();
  target.translation().z() += 5.0;
  const Eigen::Isometry3d before = c.world().robot().truePose();
  c.runProgram(movel(target) + "\n");
  runLikeAecalSim(c, 0.6);
  CHECK((c.world().robot().truePose().translation() - before.translation()).norm() == 0.0);
  CHECK_THAT(c.lastScriptError().value_or(""), Catch::Contains("protective stop"));
}

TEST_CASE(
    "a protective stop in the N-th move strikes halfway through that move, whatever the timing") {
  for (const double frame_steps : {1.0, 7.0}) {  // coarse and fine clock steps
    SimController c(sim::SimConfig{}, SimControllerOptions{});
    c.scheduleProtectiveStopInMove(2);
    const Eigen::Isometry3d start = c.world().robot().truePose();
    Eigen::Isometry3d a = start, b = start;
    a.translation().x() += 10.0;
    b = a;
    b.translation().y() += 20.0;
    REQUIRE(c.runProgram("def two():\n  " + movel(a) + "\n  " + movel(b) + "\nend\n"));
    for (double t = c.world().nowS(); t < 2.0; t += frame_steps * 0.002) c.snapshotAt(t);
    REQUIRE(c.world().robot().state() == RobotState::ProtectiveStop);
    // Halfway in time through a -> b (20 mm: 0.1 s accelerating, 0.3 s at 50 mm/s, 0.1 s
    // braking; symmetric, so half the time is half the way): 10 mm from a, within the 0.1 mm
    // repeatability of each executed target.
    const Eigen::Vector3d p = c.world().robot().truePose().translation();
    CHECK((p - a.translation()).norm() == Approx(10.0).margin(0.2));
    CHECK((p - b.translation()).norm() == Approx(10.0).margin(0.2));
  }
}
