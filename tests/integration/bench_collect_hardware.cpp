// `aecal teach` and `aecal collect --robot --ae --teach` end to end: the real binary against the
// simulator's servers (RTDE + URScript + dashboard on free loopback ports, the AE board on a
// pseudo-terminal) in 20x scaled time, checked against the simulator's ground truth.

#include <catch2/catch.hpp>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <fmt/format.h>

#include "aecal/collect/journal.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/se3.hpp"
#include "aecal/io/result_io.hpp"
#include "aecal/io/teach_io.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "bench_child.hpp"
#include "bench_sim.hpp"

using namespace aecal;
using namespace std::chrono_literals;
namespace fs = std::filesystem;
using test::aecalArgv;
using test::BenchSim;
using test::Child;

namespace {

constexpr double kTimeScale = 20.0;

struct Scratch : aecal::test::ScratchDir {
  Scratch() : ScratchDir("bench") {}
};

/// Blocks until the RTDE server has sent data packages from two ticks that began after this
/// call, so every later package reports the world as it is now (a tick in progress at the call
/// may have taken its snapshot before; the tick after it cannot have).
void waitForFreshRtde(const sim_servers::UrServers& servers) {
  const auto deadline = std::chrono::steady_clock::now() + 10s;
  std::uint64_t last = servers.rtdeStats().data_packages;
  for (int increments = 0; increments < 2 && std::chrono::steady_clock::now() < deadline;) {
    std::this_thread::sleep_for(2ms);
    const std::uint64_t n = servers.rtdeStats().data_packages;
    if (n > last) {
      ++increments;
      last = n;
    }
  }
}

}  // namespace

TEST_CASE("aecal teach records O, Px, Py from the controller while the arm is still", "[teach]") {
  BenchSim bench(kTimeScale);
  Scratch dir;
  const fs::path teach_path = dir.path / "teach.json";
  sim::TaughtPoses taught;
  double noise_mm = 0;
  {
    std::lock_guard lk(bench.controller.worldMutex());
    taught = bench.controller.world().taught();
    noise_mm = bench.controller.world().config().robot.pose_noise_mm;
  }
  const Eigen::Vector3d off = taught.tool_t_image_offset;
  // Another probe than ProbeGeometry's default, so the file can only hold it from the options.
  Child teach(aecalArgv({"teach", "--offset", fmt::format("{},{},{}", off.x(), off.y(), off.z()),
                         "--elements", "192", "--aperture-mm", "50", "--sampling-rate-mhz", "62.5",
                         "--depth-mm", "55", "-o", teach_path.string()},
                        bench.robotArgs()),
              false);
  const std::vector<std::pair<std::string, Eigen::Isometry3d>> poses = {
      {"O:", taught.base_T_tool_O}, {"Px:", taught.base_T_tool_Px}, {"Py:", taught.base_T_tool_Py}};
  for (const auto& [prompt, pose] : poses) {
    // The user jogs the arm there (the simulator has no pendant: put it there), waits until
    // it is there, then presses Enter. Pressing Enter before the controller has streamed the
    // new pose makes the still window straddle the jump: teach then rightly reports "the arm
    // moved" and asks again (that was this test's stall: it pressed Enter within one RTDE
    // period of the jump and then waited for a tooltip line that could not come).
    {
      std::lock_guard lk(bench.controller.worldMutex());
      bench.controller.world().robot().setTruePose(pose);
    }
    waitForFreshRtde(bench.servers);
    if (!teach.waitFor(prompt, 20s)) FAIL("no prompt '" << prompt << "':\n" << teach.output());
    if (!teach.waitFor("press Enter", 5s)) FAIL("no 'press Enter':\n" << teach.output());
    teach.write("\n");
    // The client may still hold a package from before the jump on a loaded machine (its io
    // thread not yet scheduled): a user who sees "press Enter again" presses it again; the
    // pose is still checked against the truth below. At most two more presses.
    bool taught_it = false;
    for (int press = 0; press < 2 && !taught_it; ++press) {
      const auto got = teach.waitForAny({"= tooltip at", "press Enter again"}, 20s);
      if (!got) FAIL("no tooltip line for " << prompt << ":\n" << teach.output());
      taught_it = *got == 0;
      if (!taught_it) {
        REQUIRE(teach.waitFor("press Enter", 5s));
        teach.write("\n");
      }
    }
    INFO(teach.output());
    REQUIRE(taught_it);
  }
  const std::optional<int> status = teach.wait(20s);
  INFO(teach.output());
  REQUIRE(status == 0);
  CHECK(teach.output().find("right-handed") != std::string::npos);

  const io::TeachFile t = io::readTeach(teach_path);
  // Each taught position is the mean of 25 reported poses, each off the true one by the
  // reported-pose noise (pose_noise_mm per axis); 5 sigma of a single sample's 3-D error
  // (5 sqrt(3) sigma) bounds the mean with room to spare.
  const double tol_mm = 5.0 * std::sqrt(3.0) * noise_mm;
  CHECK((t.base_T_tool_O.translation() - taught.base_T_tool_O.translation()).norm() < tol_mm);
  CHECK((t.base_t_Px - taught.base_T_tool_Px.translation()).norm() < tol_mm);
  CHECK((t.base_t_Py - taught.base_T_tool_Py.translation()).norm() < tol_mm);
  // Orientation noise 0.01 deg per axis: 5 sqrt(3) sigma = 0.087 deg.
  const double rot_deg = so3::log(Eigen::Matrix3d(t.base_T_tool_O.linear().transpose() *
                                                  taught.base_T_tool_O.linear()))
                             .norm() *
                         180.0 / M_PI;
  CHECK(rot_deg < 0.087);
  CHECK(t.tool_t_image_offset == off);
  CHECK(t.robot.find("127.0.0.1") != std::string::npos);
  REQUIRE(t.probe.has_value());
  CHECK(t.probe->element_count == 192);
  CHECK(t.probe->aperture_mm == 50.0);
  CHECK(t.probe->sampling_rate_hz == 62.5e6);  // exact: 62.5 and 1e6 are both exact in binary
  CHECK(t.probe->depth_mm == 55.0);
  CHECK(teach.output().find("probe: 192 elements, 50 mm aperture, 62.5 MHz") != std::string::npos);
}

TEST_CASE("aecal collect --robot --ae --teach calibrates the simulated UR5 over real bytes") {
  // A bench with another probe than ProbeGeometry's default: only the teach file says so. With
  // the default's 38 mm aperture every lateral position would shrink by 38/50 (2.9 mm at the
  // protocol's x = 12 mm) and with its 40 MHz the depths would grow by 50/40. Measured with the
  // probe left out of the teach file: RP 4.4 mm instead of 0.16 mm, predicted corner sigma
  // 7-9 mm instead of 0.5-0.8 mm; the 4-sigma check below still passes then (the covariance is
  // scaled up by the residuals), so the probe is checked where it is used: the journal.
  sim::SimConfig world_config = test::seededSimConfig(7);
  world_config.probe.element_count = 192;
  world_config.probe.aperture_mm = 50.0;
  world_config.probe.sampling_rate_hz = 50e6;
  BenchSim bench(kTimeScale, world_config);
  Scratch dir;
  const BenchSim::Taught taught = bench.taught();
  io::writeTeach(taught.teach, dir.path / "teach.json");
  std::ofstream(dir.path / "bench8.json") << BenchSim::kBench8Protocol;
  const fs::path result_path = dir.path / "run" / "result.json";

  const auto t0 = std::chrono::steady_clock::now();
  // The search sweeps (UrRobot::startMove), each frame paired with the stamped RTDE pose at the
  // default AE latency (the one aecal-sim's board has: docs/simulator.md "aecal-sim's AE timing").
  std::vector<std::string> devices = bench.robotArgs();
  Child child(
      aecalArgv({"collect", "--ae", bench.ae.devicePath(), "--teach",
                 (dir.path / "teach.json").string(), "--water-temp", std::to_string(taught.water_c),
                 "--protocol", (dir.path / "bench8.json").string(), "-o", result_path.string()},
                devices),
      false);
  const std::optional<int> status = child.wait(90s);
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  INFO(child.output());
  INFO("wall time " << wall_s << " s");
  // Eight poses keep the run short; whether they calibrate well enough is the quality gate's
  // call (docs/solvers.md), and the exit status must say what the result's verdict says.
  REQUIRE(status.has_value());
  REQUIRE((*status == 0 || *status == 5));
  CHECK(
      (*status == 5) ==
      (nlohmann::json::parse(std::ifstream(result_path)).at("gate").at("verdict") == "not usable"));
  CHECK(child.output().find("UR at 127.0.0.1") != std::string::npos);
  CHECK(child.output().find("ground truth") == std::string::npos);  // hardware has no truth

  const collect::JournalContents journal =
      collect::readJournal(dir.path / "run" / "result.journal.jsonl");
  CHECK(journal.ended);
  CHECK(journal.observations.size() == 8);
  CHECK(journal.context.value("world", "") == "hardware");
  // The teach file's probe is the journal's (a resumed run localises with the journal's).
  CHECK(child.output().find("probe 192 elements, 50 mm aperture, 50 MHz AE receiver") !=
        std::string::npos);
  CHECK(journal.probe.element_count == 192);
  CHECK(journal.probe.aperture_mm == 50.0);
  CHECK(journal.probe.sampling_rate_hz == 50e6);
  CHECK(journal.probe.depth_mm == taught.probe.depth_mm);

  const CalibrationResult result = io::readResult(result_path);
  REQUIRE(result.corner_sigma_mm.has_value());
  const TruthErrors err = compareToTruth(result.tool_T_image, taught.X_true, taught.probe);
  // The predicted corner 1-sigma comes from the covariance under the default noise model,
  // scaled up when the residuals say the noise is larger (CovarianceScaling::Conservative), so
  // a corner more than 4 predicted sigma from the truth would be a 4-sigma event (p ~ 6e-5)
  // under that model: a wiring fault (units, frames, stale poses), not noise.
  for (int c = 0; c < 4; ++c) {
    INFO("corner " << c << ": error " << err.corner_mm[c] << " mm, sigma "
                   << (*result.corner_sigma_mm)[c] << " mm");
    CHECK(err.corner_mm[c] <= 4.0 * (*result.corner_sigma_mm)[c]);
  }
}

TEST_CASE("aecal collect stops, not pauses, when the AE board's element count is not the probe's") {
  // The bench's board counts the default 128 elements; the teach file says 192 over 50 mm (a
  // teach file made for another probe). The first valid AE frame must stop the run before
  // anything is recorded, say why with the numbers and what to do, and not offer --resume
  // (which would keep the journal's wrong probe).
  BenchSim bench(kTimeScale, test::seededSimConfig(8));
  Scratch dir;
  BenchSim::Taught taught = bench.taught();
  REQUIRE(taught.probe.element_count == 128);
  ProbeGeometry other;
  other.element_count = 192;
  other.aperture_mm = 50.0;
  taught.teach.probe = other;
  io::writeTeach(taught.teach, dir.path / "teach.json");
  const fs::path result_path = dir.path / "run" / "result.json";
  Child child(
      aecalArgv({"collect", "--ae", bench.ae.devicePath(), "--teach",
                 (dir.path / "teach.json").string(), "--water-temp", std::to_string(taught.water_c),
                 "--protocol", "quick", "-o", result_path.string()},
                bench.robotArgs()),
      false);
  REQUIRE(child.wait(60s) == 1);
  INFO(child.output());
  CHECK(child.output().find("stopped (probe mismatch)") != std::string::npos);
  CHECK(child.output().find("ntotal = 128") != std::string::npos);
  CHECK(child.output().find("configured with 192") != std::string::npos);
  CHECK(child.output().find("aecal teach --elements") != std::string::npos);
  CHECK(child.output().find("--resume") == std::string::npos);
  CHECK_FALSE(fs::exists(result_path));
  const collect::JournalContents journal =
      collect::readJournal(dir.path / "run" / "result.journal.jsonl");
  CHECK(journal.observations.empty());
  CHECK_FALSE(journal.origin.has_value());
}

TEST_CASE("aecal collect names the host and the device it cannot reach") {
  Scratch dir;
  io::TeachFile teach;
  teach.base_t_Px = Eigen::Vector3d(30, 0, 0);
  teach.base_t_Py = Eigen::Vector3d(0, 30, 0);
  io::writeTeach(teach, dir.path / "teach.json");
  SECTION("no controller") {
    // Port 1 (tcpmux) is not served on a test machine: the connection is refused.
    Child child(aecalArgv({"collect", "--robot", "127.0.0.1:1", "--ae", "/dev/null", "--teach",
                           (dir.path / "teach.json").string(), "--sos", "1480", "--protocol",
                           "quick", "-o", (dir.path / "r.json").string()}),
                false);
    REQUIRE(child.wait(30s) == 1);
    CHECK(child.output().find("cannot reach the UR controller at 127.0.0.1") != std::string::npos);
    CHECK(child.output().find("what to do") != std::string::npos);
  }
  SECTION("no AE board") {
    BenchSim bench(kTimeScale);
    Child child(aecalArgv({"collect", "--ae", (dir.path / "ttyUSB9").string(), "--teach",
                           (dir.path / "teach.json").string(), "--sos", "1480", "--protocol",
                           "quick", "-o", (dir.path / "r.json").string()},
                          bench.robotArgs()),
                false);
    REQUIRE(child.wait(30s) == 1);
    CHECK(child.output().find("cannot open the AE board on " + (dir.path / "ttyUSB9").string()) !=
          std::string::npos);
  }
  SECTION("no teach file") {
    Child child(aecalArgv({"collect", "--robot", "127.0.0.1:1", "--ae", "/dev/null", "--sos",
                           "1480", "--protocol", "quick", "-o", (dir.path / "r.json").string()}),
                false);
    REQUIRE(child.wait(30s) == 1);
    CHECK(child.output().find("--teach FILE") != std::string::npos);
  }
  SECTION("a teach file with a probe that cannot be") {
    // Read before connecting: port 1 would refuse, but the teach file is named first.
    std::string text = io::teachToJsonText(teach);
    const auto end = text.rfind('}');
    text.insert(end - 1,
                ",\n  \"probe\": {\"element_count\": 192, \"aperture_mm\": 0, "
                "\"sampling_rate_hz\": 4e7, \"depth_mm\": 40}");
    std::ofstream(dir.path / "bad.json") << text;
    Child child(aecalArgv({"collect", "--robot", "127.0.0.1:1", "--ae", "/dev/null", "--teach",
                           (dir.path / "bad.json").string(), "--sos", "1480", "--protocol", "quick",
                           "-o", (dir.path / "r.json").string()}),
                false);
    REQUIRE(child.wait(30s) == 1);
    INFO(child.output());
    CHECK(child.output().find((dir.path / "bad.json").string()) != std::string::npos);
    CHECK(child.output().find("/probe/aperture_mm") != std::string::npos);
    CHECK(child.output().find("cannot reach") == std::string::npos);
  }
  SECTION("aecal teach: a probe option that is not positive") {
    Child child(aecalArgv({"teach", "--robot", "127.0.0.1:1", "--aperture-mm", "-50", "--offset",
                           "0,0,45", "-o", (dir.path / "t.json").string()}),
                false);
    REQUIRE(child.wait(30s) == 2);  // a command-line error, before connecting
    CHECK(child.output().find("--aperture-mm") != std::string::npos);
    CHECK_FALSE(fs::exists(dir.path / "t.json"));
  }
}
