// End to end: a simulated automatic collection (aecal::sim + aecal::collect) through
// PublishingRobot while an OpenIGTLink client watches and a second one hangs up mid-run. The
// run must be the one it is without the view (same observations, bit for bit), and the viewer
// must end on the last pose read, the latest estimate of X and the AE position.
#include <atomic>
#include <chrono>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/forwarding_robot.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/igtl/live_view.hpp"
#include "aecal/igtl/pace.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/sim_collect.hpp"
#include "igtl_client.hpp"

using namespace aecal;
using namespace aecal::collect;
using aecal::test::asSent;
using aecal::test::IgtlClient;
namespace fs = std::filesystem;
using SteadyClock = std::chrono::steady_clock;

using aecal::test::optionsFor;

namespace {

/// A Robot that forwards every call to another and remembers the last pose it returned.
class LastPoseRobot final : public ForwardingRobot {
 public:
  explicit LastPoseRobot(Robot& r) : ForwardingRobot(r) {}
  Eigen::Isometry3d pose() override { return last = robot_.pose(); }
  Eigen::Isometry3d last = Eigen::Isometry3d::Identity();
};

struct Run {
  CollectReport report;
  std::vector<Observation> observations;
};

/// One quick-protocol run on a fresh world with seed 5; `robot_for` may wrap the sim robot.
template <class Wrap, class OnProgress>
Run runCollection(const std::string& name, Wrap robot_for, OnProgress on_progress) {
  sim::SimConfig cfg;
  cfg.seed = 5;
  sim::World world(cfg);
  const fs::path path = fs::temp_directory_path() /
                        ("aecal_igtl_" + std::to_string(::getpid()) + "_" + name + ".jsonl");
  fs::remove(path);
  const CollectOptions opt = optionsFor(world);
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
  Robot& robot = robot_for(world.robot());
  Collector c(robot, world.ae(), world.clock(), quickProtocol(), world.teach(), opt, journal);
  Run run;
  run.report = c.run(nullptr, [&](const Progress& p) { on_progress(c, p); });
  run.observations = c.observations();
  fs::remove(path);
  return run;
}

}  // namespace

TEST_CASE("a simulated collection through PublishingRobot, watched over OpenIGTLink",
          "[igtl][collect][sim]") {
  const Run plain = runCollection(
      "plain", [](Robot& r) -> Robot& { return r; }, [](const Collector&, const Progress&) {});
  REQUIRE(plain.report.status == Status::Completed);

  aecal::igtl::LiveViewOptions o;
  o.port = 0;
  aecal::igtl::LiveViewServer server(o);

  // The viewer keeps the last matrix of each device until told to stop.
  std::mutex m;
  std::map<std::string, Eigen::Matrix4f> last;
  std::map<std::string, int> count;
  std::atomic<bool> stop{false};
  IgtlClient viewer(server.port());
  REQUIRE(viewer.connected());
  std::thread watching([&] {
    while (!stop) {
      const auto msg = viewer.next(std::chrono::milliseconds(50));
      if (!msg) continue;
      std::lock_guard lk(m);
      last[msg->device] = msg->matrix;
      ++count[msg->device];
    }
  });
  // A second viewer leaves after its first message, mid-run.
  IgtlClient leaving(server.port());
  REQUIRE(leaving.connected());
  std::thread hang_up([&] {
    leaving.next(std::chrono::seconds(10));
    leaving.close();
  });

  std::optional<LastPoseRobot> recorder;
  std::optional<aecal::igtl::PublishingRobot> publishing;
  Eigen::Isometry3d last_X = Eigen::Isometry3d::Identity();
  Eigen::Vector3d last_P = Eigen::Vector3d::Zero();
  std::size_t estimates = 0;
  const Run viewed = runCollection(
      "viewed",
      [&](Robot& r) -> Robot& {
        recorder.emplace(r);
        publishing.emplace(*recorder, server);
        return *publishing;
      },
      // What `aecal collect --igtl-port` does with each progress step: show the estimate.
      [&](const Collector& c, const Progress&) {
        if (const auto est = c.onlineEstimate()) {
          server.publishImageToTool(est->tool_T_image);
          server.publishAe(est->P_base);
          last_X = est->tool_T_image;
          last_P = est->P_base;
          ++estimates;
        }
      });
  hang_up.join();
  REQUIRE(viewed.report.status == Status::Completed);
  REQUIRE(estimates > 0);

  // The view does not change the run: the same poses and image points, bit for bit.
  REQUIRE(viewed.observations.size() == plain.observations.size());
  for (std::size_t i = 0; i < plain.observations.size(); ++i) {
    INFO("observation " << i);
    CHECK(viewed.observations[i].base_T_tool.matrix() ==
          plain.observations[i].base_T_tool.matrix());
    CHECK(viewed.observations[i].p_image == plain.observations[i].p_image);
  }

  // The viewer ends on the last pose the engine read, the latest X and the AE.
  Eigen::Matrix4d base_T_ae = Eigen::Matrix4d::Identity();
  base_T_ae.topRightCorner<3, 1>() = last_P;
  const std::map<std::string, Eigen::Matrix4f> wanted = {
      {"ToolToBase", asSent(recorder->last.matrix())},
      {"ImageToTool", asSent(last_X.matrix())},
      {"AeToBase", asSent(base_T_ae)},
      {"AePoint", asSent(base_T_ae)}};
  const auto end = SteadyClock::now() + std::chrono::seconds(10);
  bool all_there = false;
  while (!all_there && SteadyClock::now() < end) {
    {
      std::lock_guard lk(m);
      all_there = true;
      for (const auto& [device, matrix] : wanted) {
        const auto it = last.find(device);
        all_there = all_there && it != last.end() && it->second == matrix;
      }
    }
    if (!all_there) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  stop = true;
  watching.join();
  CHECK(all_there);
  CHECK(count["GoalToBase"] >= 1);  // the moves the engine sent
  // The server notices the hang-up on its own thread: wait for it.
  const auto end_close = SteadyClock::now() + std::chrono::seconds(10);
  while (server.clients() != 1 && SteadyClock::now() < end_close)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  CHECK(server.clients() == 1);
  const auto s = server.stats();
  CHECK(s.clients_accepted == 2);
  CHECK(s.clients_closed + s.clients_dropped == 1);
  CHECK(s.errors == 0);
}

namespace {

/// A clock whose time the test sets [s].
class SetClock final : public Clock {
 public:
  double nowS() const override { return t; }
  void sleepForS(double d) override { t += d; }
  double t = 0;
};

/// An AeSensor that forwards and remembers the simulated time after its last reading.
class TimedAe final : public AeSensor {
 public:
  TimedAe(AeSensor& ae, const Clock& clock) : ae_(ae), clock_(clock) {}
  AeReading read(std::chrono::milliseconds timeout) override {
    AeReading r = ae_.read(timeout);
    last_s = clock_.nowS();
    return r;
  }
  std::string name() const override { return ae_.name(); }
  double last_s = 0;

 private:
  AeSensor& ae_;
  const Clock& clock_;
};

double wallSince(SteadyClock::time_point t0) {
  return std::chrono::duration<double>(SteadyClock::now() - t0).count();
}

}  // namespace

TEST_CASE("Pacer holds the caller until wall time catches up with the simulated clock",
          "[igtl][pace]") {
  SetClock clock;
  clock.t = 100;  // the epoch is the clock's time at construction
  const auto t0 = SteadyClock::now();
  const aecal::igtl::Pacer pacer(clock, 2.0);  // twice real time
  clock.t += 0.4;                              // 0.4 simulated s = 0.2 wall s at 2x
  pacer.pace();
  CHECK(wallSince(t0) >= 0.2);
  CHECK_THROWS_AS(aecal::igtl::Pacer(clock, 0.0), InvalidArgument);
  CHECK_THROWS_AS(aecal::igtl::Pacer(clock, -1.0), InvalidArgument);
}

TEST_CASE("a paced AE board keeps its sensitivity command", "[igtl][pace][sensitivity]") {
  // `aecal collect --pace` wraps the board in PacedAe; a run's --ae-sensitivity (auto by
  // default) must reach the board through it, as without pacing.
  sim::World world(sim::SimConfig{});
  const aecal::igtl::Pacer pacer(world.clock(), 1000.0);
  aecal::igtl::PacedAe paced(world.ae(), pacer);
  REQUIRE(world.ae().supportsSensitivity());
  CHECK(paced.supportsSensitivity());
  CHECK(paced.sensitivityRange().max == world.ae().sensitivityRange().max);
  paced.setSensitivity(14.0);
  CHECK(world.ae().sensitivity() == std::optional<double>(14.0));
  CHECK(paced.sensitivity() == std::optional<double>(14.0));
  CHECK(paced.name() == world.ae().name());
}

TEST_CASE("a paced simulated collection takes its simulated time over the speed-up, unchanged",
          "[igtl][pace][collect][sim]") {
  const Run plain = runCollection(
      "unpaced", [](Robot& r) -> Robot& { return r; }, [](const Collector&, const Progress&) {});
  REQUIRE(plain.report.status == Status::Completed);

  sim::SimConfig cfg;
  cfg.seed = 5;  // as runCollection
  sim::World world(cfg);
  const fs::path path =
      fs::temp_directory_path() / ("aecal_igtl_" + std::to_string(::getpid()) + "_paced.jsonl");
  fs::remove(path);
  const CollectOptions opt = optionsFor(world);
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
  constexpr double kSpeed = 200.0;  // the quick protocol's ~1 simulated minute in ~0.3 s
  const double sim0 = world.clock().nowS();
  const auto t0 = SteadyClock::now();
  const aecal::igtl::Pacer pacer(world.clock(), kSpeed);
  aecal::igtl::PacedRobot robot(world.robot(), pacer);
  aecal::igtl::PacedAe paced_ae(world.ae(), pacer);
  TimedAe ae(paced_ae, world.clock());
  Collector c(robot, ae, world.clock(), quickProtocol(), world.teach(), opt, journal);
  const CollectReport rep = c.run(nullptr, [](const Progress&) {});
  const double wall_s = wallSince(t0);
  fs::remove(path);
  REQUIRE(rep.status == Status::Completed);
  // PacedAe returns only once wall time >= simulated time / speed, so the wall time of the run
  // is at least the simulated time of its last AE reading over the speed-up (no tolerance: the
  // pacer sleeps until exactly then, and steady_clock never goes back).
  INFO("simulated " << ae.last_s - sim0 << " s, wall " << wall_s << " s");
  REQUIRE(ae.last_s - sim0 > 10.0);  // a real run, not a trivially short one
  CHECK(wall_s >= (ae.last_s - sim0) / kSpeed);
  // Pacing only waits: the same observations, bit for bit.
  const std::vector<Observation> paced = c.observations();
  REQUIRE(paced.size() == plain.observations.size());
  for (std::size_t i = 0; i < paced.size(); ++i) {
    INFO("observation " << i);
    CHECK(paced[i].base_T_tool.matrix() == plain.observations[i].base_T_tool.matrix());
    CHECK(paced[i].p_image == plain.observations[i].p_image);
  }
}
