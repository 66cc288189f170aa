// `aecal check --robot --ae` end to end: the real binary against the simulator's servers (RTDE +
// URScript + dashboard on free loopback ports, the AE board on a pseudo-terminal) in 5x scaled
// time: the searches sweep, pairing each AE frame with the RTDE pose at its stamp, and at 20x a
// host scheduling delay of 1 ms is 20 ms of the robot's motion (0.16 mm at 8 mm/s), enough on a
// loaded machine for the check of an unchanged probe to see the AE move (docs/hardware.md "On
// aecal-sim"). A hardware collection, a check of it (the devices, teach and probe from the
// calibration's journal), then a remount of the simulated probe and a check that finds it.
#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <string>
#include <vector>

#include "aecal/io/teach_io.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "bench_child.hpp"
#include "bench_sim.hpp"

using namespace aecal;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using test::BenchSim;

TEST_CASE("aecal check --robot --ae rechecks a hardware calibration and finds a remount",
          "[check][hardware]") {
  BenchSim bench(5.0, test::seededSimConfig(9));
  aecal::test::ScratchDir dir("check_hw");
  const BenchSim::Taught taught = bench.taught(/*with_probe=*/false);
  io::writeTeach(taught.teach, dir.path / "teach.json");
  const std::string run = (dir.path / "run" / "result.json").string();
  std::vector<std::string> dev = bench.robotArgs();
  dev.insert(dev.end(), {"--ae", bench.ae.devicePath()});
  {
    test::Child c(
        test::aecalArgv({"collect", "--teach", (dir.path / "teach.json").string(), "--water-temp",
                         std::to_string(taught.water_c), "--protocol", "quick", "-q", "-o", run},
                        dev),
        false);
    const std::optional<int> status = c.wait(120s);
    INFO(c.output());
    REQUIRE(status == 0);
  }
  {
    // Only the devices are given: the teach, the probe and the speed of sound come from the
    // calibration's journal. This run's timing varies with the machine's load, so its verdict
    // is a draw: a false "drifted" (exit 6) has probability alpha = 0.01 (1.5 % measured,
    // docs/benchmarks.md) and is accepted here; the rates are test_check.cpp's to test.
    test::Child c(
        test::aecalArgv({"check", "--calib", run, "-q", "-o", (dir.path / "same.json").string()},
                        dev),
        false);
    const std::optional<int> status = c.wait(120s);
    INFO(c.output());
    REQUIRE(status.has_value());
    CHECK((*status == 0 || *status == 3 || *status == 6));
    CHECK(c.output().find("UR at 127.0.0.1") == std::string::npos);  // -q: no progress lines
    CHECK(fs::exists(dir.path / "same.json") == (*status == 6));
  }
  {
    std::lock_guard lk(bench.controller.worldMutex());
    bench.controller.world().remount();  // 1-3 mm and 1 deg: corners 1.5-3 mm off
  }
  test::Child c(
      test::aecalArgv({"check", "--calib", run, "-o", (dir.path / "moved.json").string()}, dev),
      false);
  const std::optional<int> status = c.wait(120s);
  INFO(c.output());
  REQUIRE(status.has_value());
  CHECK((*status == 6 || *status == 5));
  CHECK(c.output().find("UR at 127.0.0.1") != std::string::npos);
  CHECK(c.output().find("check: drifted") != std::string::npos);
  if (*status == 6) {
    const nlohmann::json j = nlohmann::json::parse(std::ifstream(dir.path / "moved.json"));
    CHECK(j["collection"]["world"] == "hardware");
    CHECK(j["parent"]["file"] == run);
  }
}
