// `aecal collect --robot --ae --teach --tracker HOST:PORT` end to end: the real binary against
// the simulator's UR and AE servers and a PlusServer-like OpenIGTLink server streaming the same
// world's tracker (aecal::igtl::TrackerServer), all on loopback; every recorded marker pose is
// checked against the simulator's frames (docs/collect.md "Tracked marker").
#if AECAL_TEST_HAVE_IGTL

#include <catch2/catch.hpp>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "aecal/collect/journal.hpp"
#include "aecal/core/se3.hpp"
#include "aecal/igtl/tracker.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "bench_child.hpp"
#include "bench_sim.hpp"

using namespace aecal;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using test::BenchSim;
using test::Child;

TEST_CASE("aecal collect --tracker records PlusServer-like marker poses on the simulated bench",
          "[bench][tracker]") {
  BenchSim bench(20.0, 9);
  igtl::TrackerServerOptions so;
  so.rate_hz = 200.0;  // 21 messages per observation: 0.1 s of wall time
  igtl::TrackerServer tracker(
      [&bench]() -> std::optional<Eigen::Isometry3d> {
        std::lock_guard lk(bench.controller.worldMutex());
        return bench.controller.world().tracker().sampleNow().tracker_T_marker;
      },
      so);
  aecal::test::ScratchDir dir("bench_tracker");
  io::TeachFile teach;
  double water_c = 0;
  Eigen::Isometry3d base_T_tracker, tool_T_marker;
  sim::TrackerConfig noise;
  {
    std::lock_guard lk(bench.controller.worldMutex());
    const sim::World& w = bench.controller.world();
    static_cast<Teach&>(teach) = w.teach();
    teach.probe = w.config().probe;
    water_c = w.config().water.temperature_c;
    base_T_tracker = w.trueBaseTTracker();
    tool_T_marker = w.trueToolTMarker();
    noise = w.config().tracker;
  }
  io::writeTeach(teach, dir / "teach.json");
  const fs::path result = dir / "run" / "result.json";
  const std::string where = "127.0.0.1:" + std::to_string(tracker.port());
  std::vector<std::string> args = {AECAL_EXE,      "collect",
                                   "--ae",         bench.ae.devicePath(),
                                   "--teach",      (dir / "teach.json").string(),
                                   "--water-temp", std::to_string(water_c),
                                   "--protocol",   "quick",
                                   "--tracker",    where,
                                   "-o",           result.string()};
  for (const std::string& a : bench.robotArgs()) args.push_back(a);
  Child child(args, false);
  const std::optional<int> status = child.wait(180s);
  INFO(child.output());
  REQUIRE(status.has_value());
  REQUIRE((*status == 0 || *status == 5));  // collected and solved (the gate decides 0 or 5)
  CHECK(child.output().find("OpenIGTLink tracker at " + where + " (tool ProbeToTracker)") !=
        std::string::npos);
  CHECK(child.output().find("ProbeToTracker") != std::string::npos);

  const collect::JournalContents journal =
      collect::readJournal(dir / "run" / "result.journal.jsonl");
  CHECK(journal.ended);
  CHECK(journal.context.value("tracker", "") == where);
  CHECK(journal.context.value("tracker_tool", "") == "ProbeToTracker");
  REQUIRE(journal.observations.size() == 14);
  // Each marker pose against the simulator's frames at the recorded tooltip pose: the tracker's
  // accuracy error of the still pose (per axis 0.144 mm, 0.165 deg) plus the window's mean
  // jitter, the robot's report noise and float32 on the wire (each below 0.02 mm); per axis
  // within 5 sigma.
  const double sigma_t = std::hypot(noise.accuracy_mm, noise.jitter_mm / std::sqrt(20.0));
  const double sigma_r =
      std::hypot(noise.accuracy_deg, noise.jitter_deg / std::sqrt(20.0)) * M_PI / 180.0;
  for (const auto& jo : journal.observations) {
    const Observation& ob = jo.observation;
    REQUIRE(ob.tracker_T_marker.has_value());
    const Eigen::Isometry3d want = base_T_tracker.inverse() * ob.base_T_tool * tool_T_marker;
    CHECK((ob.tracker_T_marker->translation() - want.translation()).cwiseAbs().maxCoeff() <
          5.0 * sigma_t);
    CHECK(so3::log(Eigen::Matrix3d(want.linear().transpose() * ob.tracker_T_marker->linear()))
              .cwiseAbs()
              .maxCoeff() < 5.0 * sigma_r);
  }
}

#endif
