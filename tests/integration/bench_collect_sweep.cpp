// The fast search's sweep on the real adapters (issue 18 §2): a collection through UrRobot
// (RTDE + URScript + dashboard on loopback) and the serial AE adapter (the board on a pty)
// against the simulator's servers in scaled time, each AE frame paired with the stamped RTDE
// pose at its time (UrRobot::poseAt), checked against the simulator's truth; and a protective
// stop in the middle of a sweep.

#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/forwarding_robot.hpp"
#include "aecal/core/steady_clock.hpp"
#include "aecal/io/protocol_io.hpp"
#include "aecal/serial_ae/serial_ae_sensor.hpp"
#include "aecal/ur/ur_robot.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "bench_sim.hpp"

using namespace aecal;
namespace fs = std::filesystem;
using test::BenchSim;

namespace {

// 5x real time: a sweep's 8 mm/s is 40 mm/s of wall time, an AE frame every 6.7 ms; the
// collection of bench8 takes about 5 s.
constexpr double kTimeScale = 5.0;

/// Counts the sweeps (startMove) and, when asked, strikes a protective stop early in the n-th
/// one: 0.25 simulated s after it is sent, 0.15 s into its motion (the program starts after
/// 0.1 s), before any search could have stopped it (a sweep runs for seconds towards its far
/// end and is stopped once past the peak, so a fraction of its planned duration may never
/// come).
class SweepWatch final : public ForwardingRobot {
 public:
  SweepWatch(Robot& robot, sim_servers::SimController& controller)
      : ForwardingRobot(robot), controller_(controller) {}
  bool startMove(const Eigen::Isometry3d& T, const MoveLimits& limits) override {
    ++sweeps;
    if (stop_in_sweep && *stop_in_sweep == sweeps)
      controller_.scheduleProtectiveStop(controller_.snapshot().t_s + 0.25);
    return robot_.startMove(T, limits);
  }
  std::optional<Eigen::Isometry3d> poseAt(double t_s) override {
    auto p = robot_.poseAt(t_s);
    ++asked;
    if (p) ++answered;
    return p;
  }
  int sweeps = 0;
  int asked = 0, answered = 0;  ///< poseAt calls (one per sweep frame), and those answered
  std::optional<int> stop_in_sweep;

 private:
  sim_servers::SimController& controller_;
};

/// A collection of bench8 on the simulated bench through the real adapters.
struct UrCollection {
  explicit UrCollection(std::uint64_t seed) : bench(kTimeScale, seed) {}

  collect::CollectReport run(std::optional<int> stop_in_sweep = std::nullopt) {
    ur::UrRobotOptions ro;
    ro.rtde_port = bench.servers.rtdePort();
    ro.secondary_port = bench.servers.secondaryPort();
    ro.dashboard_port = bench.servers.dashboardPort();
    ur::UrRobot ur_robot(ro);
    // The pose history starts with the RTDE stream: a frame read in its first tens of ms asks
    // for a time before it (the default latency before a sweep has measured the frame period
    // is 18.4 ms) and is paired with the pose after it instead (docs/hardware.md). A collection
    // reaches its first sweep after the origin's approach; here, wait 0.1 s so the test is
    // about the sweeps' pairing, not the first 20 ms after a connect.
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    serial_ae::SerialAeOptions ao;
    ao.device = bench.ae.devicePath();
    serial_ae::SerialAeSensor ae(ao);
    SteadyClock clock;  // the time base both adapters stamp with by default
    SweepWatch robot(ur_robot, bench.controller);
    robot.stop_in_sweep = stop_in_sweep;

    collect::CollectOptions opt;
    opt.applyStrategyPreset();  // fast
    Teach teach;
    {
      std::lock_guard lk(bench.controller.worldMutex());
      const sim::World& w = bench.controller.world();
      opt.probe = w.localisingProbe();
      teach = w.teach();
    }
    // The default AE latency (half the measured frame period and a 115200-baud line): aecal-sim
    // takes each frame at the wall time it ends and holds its line for just that long
    // (docs/simulator.md "aecal-sim's AE timing"), as the default models a board.
    const Protocol protocol = io::parseProtocol(BenchSim::kBench8Protocol, "bench8");
    const fs::path path = dir.path / "sweep.journal.jsonl";
    fs::remove(path);
    collect::JournalWriter journal =
        collect::JournalWriter::create(path, protocol, teach, opt.probe, opt.strategy, {});
    collect::Collector c(robot, ae, clock, protocol, teach, opt, journal);
    const collect::CollectReport rep = c.run();
    sweeps = robot.sweeps;
    pose_at_asked = robot.asked;
    pose_at_answered = robot.answered;
    costs = c.costs();
    observations = c.observations();
    state_after = ur_robot.state();
    journal_path = path;
    return rep;
  }

  /// |y|, y the AE's true elevational offset in the image of each recorded pose.
  std::vector<double> midPlaneErrors() {
    std::lock_guard lk(bench.controller.worldMutex());
    const sim::World& w = bench.controller.world();
    std::vector<double> e;
    for (const Observation& ob : observations)
      e.push_back(std::abs(((ob.base_T_tool * w.trueToolTImage()).inverse() * w.trueAeBase()).y()));
    return e;
  }

  BenchSim bench;
  aecal::test::ScratchDir dir{"bench_sweep"};
  int sweeps = 0;
  int pose_at_asked = 0, pose_at_answered = 0;
  std::vector<collect::SearchCost> costs;
  std::vector<Observation> observations;
  RobotState state_after = RobotState::Ready;
  fs::path journal_path;
};

}  // namespace

TEST_CASE("a fast collection through UrRobot sweeps, and its poses are on the true mid-plane",
          "[bench][sweep]") {
  UrCollection run(11);
  const collect::CollectReport rep = run.run();
  INFO(rep.message);
  REQUIRE(rep.status == collect::Status::Completed);
  REQUIRE(run.observations.size() == 8);
  CHECK(collect::readJournal(run.journal_path).ended);
  // Sweeps were used: at least one per search (origin included), and the journal's costs are
  // a sweep's: 1-2 moves through the beam reading every frame, where stop and go makes 4+
  // moves of 4 frames each (docs/collect.md "Search while moving").
  CHECK(run.sweeps >= 9);
  // Every frame of every sweep was paired from the stamped stream, none by the fallback (the
  // pose read after the frame).
  CHECK(run.pose_at_asked >= 9 * 10);
  CHECK(run.pose_at_answered == run.pose_at_asked);
  for (const collect::SearchCost& c : run.costs) {
    CHECK(c.moves <= collect::SearchOptions{}.fast_max_sweeps);
    CHECK(c.reads >= 10);
  }
  // The bound. A recorded pose is a sweep's frame moved onto the fitted peak. Its error: the
  // peak fit's, from the counting noise (a sweep ends at fast_sweep_sd_mm = 0.04 mm, or within
  // 1.5 times that: sd <= 0.06 mm); the shift of the TC peak by the AE's directivity on the
  // two targets turned 20 deg about image x (about 0.05 mm each, between the 15 and 30 deg
  // figures of docs/benchmarks.md; at most 0.1 mm); and the pairing: with each frame on its
  // stamp less the default latency none, one frame off (1/30 s at up to 8 mm/s) 0.27 mm. Mean
  // of 8: E|y| = 0.8 sd = 0.048 mm, plus 2/8 of 0.05 mm, 0.06 mm; 0.1 mm leaves room for one
  // frame in seven paired a frame off, and fails a pairing that is off throughout (a latency a
  // frame off, or the pose read after the frame: 0.2 mm, docs/benchmarks.md "Through the UR
  // adapter"). Worst: 3 sd + 0.1 mm = 0.28 mm.
  const std::vector<double> e = run.midPlaneErrors();
  double mean = 0;
  for (double x : e) mean += x / static_cast<double>(e.size());
  const double worst = *std::max_element(e.begin(), e.end());
  INFO("mid-plane error mean " << mean << " mm, worst " << worst << " mm");
  CHECK(mean <= 0.1);
  CHECK(worst <= 0.28);
}

TEST_CASE("a protective stop during a sweep on the UR pauses the run as a protective stop",
          "[bench][sweep]") {
  UrCollection run(12);
  // The origin search's first sweep.
  const collect::CollectReport rep = run.run(1);
  INFO(rep.message);
  CHECK(rep.status == collect::Status::ProtectiveStop);
  CHECK(run.sweeps == 1);
  CHECK(run.state_after == RobotState::ProtectiveStop);
  CHECK(rep.recorded == 0);
  CHECK_THAT(rep.what_to_do, Catch::Contains("unlock the protective stop"));
}
