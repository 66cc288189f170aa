// UrRobot's move without waiting (startMove / moveInProgress, for the fast search's sweep) and
// its stamped pose stream (poseAt) on the simulated controller in real time.
//
// Tolerances: the simulated arm reports its pose with 0.03 mm noise per axis and executes a
// command within 0.1 mm (RobotConfig::repeatability_mm); UrRobot declares a move complete within
// 0.5 mm (position_tolerance_mm).

#include <catch2/catch.hpp>

#include <future>
#include <thread>
#include <vector>

#include "aecal/core/error.hpp"
#include "aecal/ur/errors.hpp"
#include "ur_bench.hpp"

using namespace aecal;
using namespace std::chrono_literals;
using test::limits;
using test::secondsSince;
using test::shifted;

namespace {
double steadyNowS() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

TEST_CASE_METHOD(test::UrBenchRobot,
                 "startMove returns with the arm moving, moveInProgress ends on the target") {
  REQUIRE(robot.supportsStartMove());
  const Eigen::Isometry3d target = shifted(start, {20.0, 0.0, 0.0});
  // 20 mm at 20 mm/s, 500 mm/s^2: T = d/v + v/a = 1.04 s.
  const auto t0 = std::chrono::steady_clock::now();
  REQUIRE(robot.startMove(target, limits(20.0)));
  // It returned at the program start (0.1 s on the simulator), long before the motion's end.
  CHECK(secondsSince(t0) < 0.8);
  CHECK(robot.moveInProgress());
  CHECK(robot.state() == RobotState::Moving);
  int polls = 0;
  while (robot.moveInProgress() && secondsSince(t0) < 10.0) {
    std::this_thread::sleep_for(10ms);
    ++polls;
  }
  const double elapsed = secondsSince(t0);
  CHECK(polls > 10);
  CHECK(elapsed >= 1.04);
  CHECK(elapsed < 1.04 * 1.5 + 2.0);  // the derived deadline
  CHECK_FALSE(robot.moveInProgress());
  CHECK((bench.truePose().translation() - target.translation()).norm() <= 0.1 + 1e-9);
  CHECK(robot.state() == RobotState::Ready);
  CHECK(bench.controller.programsAccepted() == 1);
}

TEST_CASE_METHOD(test::UrBenchRobot,
                 "poseAt a past time is where the arm was then, from the stamped RTDE stream") {
  const Eigen::Vector3d dir(0.0, 1.0, 0.0);
  // 80 mm at 100 mm/s: 0.9 s of motion, 0.6 s of it at 100 mm/s.
  REQUIRE(robot.startMove(shifted(start, 80.0 * dir), limits(100.0)));
  // The true pose and the steady clock at the same instants, while the arm moves.
  struct Truth {
    double t_s;
    Eigen::Vector3d p;
  };
  std::vector<Truth> truth;
  while (robot.moveInProgress()) {
    std::this_thread::sleep_for(20ms);
    std::lock_guard lk(bench.controller.worldMutex());
    const double t1 = steadyNowS();
    bench.controller.snapshot();  // the world at this instant
    const Eigen::Vector3d p = bench.controller.world().robot().truePose().translation();
    truth.push_back({0.5 * (t1 + steadyNowS()), p});
  }
  REQUIRE(truth.size() > 20);
  int moving = 0;
  for (const Truth& tr : truth) {
    const auto p = robot.poseAt(tr.t_s);
    REQUIRE(p.has_value());
    const double along = (p->translation() - tr.p).dot(dir);
    // Reported-pose noise 0.03 mm per axis, 5 sigma: 0.15 mm; the stamps' error, the smallest
    // RTDE latency on loopback (well under 1 ms): at most 0.1 mm at 100 mm/s. A pose paired by
    // receipt time instead, one 2 ms RTDE period late, is 0.2 mm off at speed.
    INFO("t " << tr.t_s << " along " << along);
    CHECK(std::abs(along) <= 0.15 + 0.1);
    const double progress = (tr.p - start.translation()).dot(dir);
    if (progress > 10.0 && progress < 70.0) ++moving;
  }
  CHECK(moving > 10);  // most of the checks were made at speed
  // Older than the 2 s history: none.
  CHECK_FALSE(robot.poseAt(steadyNowS() - 10.0).has_value());
}

TEST_CASE_METHOD(test::UrBenchRobot,
                 "a protective stop during startMove's motion ends it and state() says so") {
  bench.controller.scheduleProtectiveStopInMove(1, 0.4);
  // 60 mm at 50 mm/s: 1.3 s of motion, the stop at 40 % of it.
  REQUIRE(robot.startMove(shifted(start, {60.0, 0.0, 0.0}), limits(50.0)));
  const auto t0 = std::chrono::steady_clock::now();
  while (robot.moveInProgress() && secondsSince(t0) < 10.0) std::this_thread::sleep_for(5ms);
  CHECK(secondsSince(t0) < 5.0);  // ended by the stop, not by the 10 s guard
  CHECK(robot.state() == RobotState::ProtectiveStop);
  const double stopped_at = (bench.truePose().translation() - start.translation()).norm();
  CHECK(stopped_at > 1.0);
  CHECK(stopped_at < 59.0);
  CHECK_THROWS_WITH(robot.startMove(start, limits(50.0)), Catch::Contains("protective stop"));
}

TEST_CASE_METHOD(test::UrBenchRobot,
                 "stop() ends a startMove, and the next startMove runs after the stopl") {
  REQUIRE(robot.startMove(shifted(start, {0.0, 60.0, 0.0}), limits(50.0)));
  std::this_thread::sleep_for(400ms);
  robot.stop();
  CHECK_FALSE(robot.moveInProgress());
  CHECK_FALSE(robot.lastStopError());
  // Back to the start: startMove waits for the stopl program to end, then runs its own.
  REQUIRE(robot.startMove(start, limits(100.0)));
  CHECK(robot.moveInProgress());
  const auto t0 = std::chrono::steady_clock::now();
  while (robot.moveInProgress() && secondsSince(t0) < 10.0) std::this_thread::sleep_for(5ms);
  CHECK((bench.truePose().translation() - start.translation()).norm() <= 0.1 + 1e-9);
  CHECK(robot.state() == RobotState::Ready);
}

TEST_CASE_METHOD(test::LocalControlUr,
                 "startMove on a controller in local control fails like moveTo, without a hang") {
  const auto t0 = std::chrono::steady_clock::now();
  CHECK_THROWS_WITH(robot.startMove(shifted(robot.pose(), {10.0, 0.0, 0.0}), limits(50.0)),
                    Catch::Contains("remote control"));
  CHECK(secondsSince(t0) < 2.0);
  CHECK_FALSE(robot.moveInProgress());
}
