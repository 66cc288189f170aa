// UrRobot (RTDE + URScript + dashboard) driving the simulated controller: moves and their
// completion, protective stop mid-move, unlock, stop().
//
// Tolerances: the simulated arm executes a commanded pose within RobotConfig::repeatability_mm
// (0.1 mm) and reports it with 0.03 mm / 0.01 deg noise; UrRobot declares completion within its
// position_tolerance_mm (0.5 mm). So after moveTo the true pose is within 0.1 mm of the target
// and the reported one within 0.5 mm.

#include <catch2/catch.hpp>

#include <future>
#include <thread>

#include "aecal/core/error.hpp"
#include "aecal/ur/errors.hpp"
#include "ur_bench.hpp"

using namespace aecal;
using namespace std::chrono_literals;
using test::limits;
using test::secondsSince;
using test::shifted;
using test::UrBench;

TEST_CASE_METHOD(test::UrBenchRobot,
                 "moveTo reaches the target and completes after the motion, not before") {
  CHECK(robot.state() == RobotState::Ready);
  CHECK(robot.isInRemoteControl());
  CHECK(robot.dashboard().robotMode() == ur::rtde::robot_mode::kRunning);

  CHECK((start.translation() - bench.truePose().translation()).norm() < 0.5);
  const Eigen::Isometry3d target = shifted(start, {20.0, -5.0, 10.0});
  // |d| = 22.9 mm at 100 mm/s, 500 mm/s^2: d >= v^2/a = 20 mm, so T = d/v + v/a = 0.429 s.
  const auto t0 = std::chrono::steady_clock::now();
  robot.moveTo(target, limits(100.0), 10000ms);
  const double elapsed = secondsSince(t0);
  CHECK(elapsed >= 0.42);
  CHECK(elapsed < 0.429 * 1.5 + 2.0);  // the derived deadline
  CHECK((bench.truePose().translation() - target.translation()).norm() <= 0.1 + 1e-9);
  CHECK((robot.pose().translation() - target.translation()).norm() <= 0.5);
  CHECK(robot.state() == RobotState::Ready);
  CHECK(bench.controller.programsAccepted() == 1);
}

TEST_CASE_METHOD(test::UrBenchRobot,
                 "a pure rotation is sent with the angular limits and completes") {
  Eigen::Isometry3d target = start;
  target.linear() =
      start.linear() *
      Eigen::AngleAxisd(10.0 * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  robot.moveTo(target, MoveLimits{}, 10000ms);
  const Eigen::AngleAxisd err(bench.truePose().linear().transpose() * target.linear());
  CHECK(err.angle() < 0.0035);  // UrRobotOptions::rotation_tolerance_rad
  CHECK((bench.truePose().translation() - start.translation()).norm() <= 0.1 + 1e-9);
}

TEST_CASE_METHOD(
    test::UrBenchRobot,
    "protective stop mid-move aborts with RobotStopError, then unlock and move again") {
  // 60 mm at 50 mm/s: 1.3 s of motion; the stop strikes 0.4 s after the program starts.
  bench.controller.scheduleProtectiveStop(bench.controller.snapshot().t_s + 0.4);
  const auto t0 = std::chrono::steady_clock::now();
  try {
    robot.moveTo(shifted(start, {60.0, 0.0, 0.0}), limits(50.0), 10000ms);
    FAIL("moveTo returned");
  } catch (const RobotStopError& e) {
    CHECK_THAT(e.what(), Catch::Contains("protective stop"));
  }
  // The client saw the stop in the stream rather than waiting out the move's 10 s timeout
  // (the stopped arm never ends the move). Half that timeout separates the two whatever the
  // machine's load: a loaded 2-core machine delays a wake-up by tens of ms, not 4.6 s. (On an
  // idle machine it takes 0.4 s + a few 2 ms RTDE periods; this is not a latency benchmark.)
  CHECK(secondsSince(t0) < 0.5 * 10.0);
  CHECK(robot.state() == RobotState::ProtectiveStop);
  CHECK(robot.dashboard().safetyStatus() == ur::rtde::safety_mode::kProtectiveStop);
  const double stopped_at = (bench.truePose().translation() - start.translation()).norm();
  CHECK(stopped_at > 1.0);
  CHECK(stopped_at < 59.0);

  // Moving while stopped is refused at once, naming the stop.
  CHECK_THROWS_WITH(robot.moveTo(start, limits(50.0), 5000ms), Catch::Contains("cannot move"));

  robot.unlockProtectiveStop();
  const auto seq = robot.rtde().latest()->sequence;
  robot.rtde().waitForNext(seq + 2, 1000ms);
  CHECK(robot.state() == RobotState::Ready);
  robot.moveTo(start, limits(100.0), 10000ms);
  CHECK((bench.truePose().translation() - start.translation()).norm() <= 0.1 + 1e-9);
}

TEST_CASE("unlock is refused within the controller's 5 s after the stop") {
  auto copt = UrBench::defaultControllerOptions();
  copt.unlock_delay_s = 5.0;
  UrBench bench(copt);
  ur::UrRobot robot(bench.robotOptions());
  bench.controller.protectiveStop();
  CHECK_THROWS_AS(robot.unlockProtectiveStop(), RobotStopError);
}

TEST_CASE_METHOD(test::UrBenchRobot, "stop() from another thread ends a move with RobotStopError") {
  auto move = std::async(std::launch::async, [&] {
    robot.moveTo(shifted(start, {0.0, 60.0, 0.0}), limits(50.0), 10000ms);
  });
  std::this_thread::sleep_for(400ms);
  robot.stop();
  CHECK_THROWS_AS(move.get(), RobotStopError);
  CHECK_FALSE(robot.lastStopError());
  const auto seq = robot.rtde().latest()->sequence;
  robot.rtde().waitForNext(seq + 2, 1000ms);
  CHECK(robot.state() == RobotState::Ready);
}

TEST_CASE_METHOD(test::LocalControlUr,
                 "a controller in local control never runs the program: clear error, no hang") {
  CHECK_FALSE(robot.isInRemoteControl());
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH(robot.moveTo(shifted(robot.pose(), {10.0, 0.0, 0.0}), limits(50.0), 10000ms),
                    Catch::Contains("remote control"));
  CHECK(secondsSince(t0) < 2.0);
  CHECK(bench.controller.programsRejected() == 1);
}

TEST_CASE_METHOD(
    test::UrBenchRobot,
    "a move outside the workspace ends in a protective stop, as on a real controller") {
  Eigen::Isometry3d far = robot.pose();
  far.translation() = Eigen::Vector3d(2000.0, 0.0, 300.0);  // beyond the 850 mm reach
  CHECK_THROWS_AS(robot.moveTo(far, limits(100.0), 10000ms), RobotStopError);
}
