// The AE sensitivity under program control (collect/sensitivity.hpp, docs/collect.md "AE
// sensitivity"): the rules on their own, then whole runs of the wide (+-45 deg) protocol on the
// simulator with and without the control, the setting recorded per observation and carried by
// the journal.
#include <algorithm>
#include <cmath>
#include <filesystem>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/collect/sensitivity.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) { return aecal::test::scratchFile("collect_sens", name); }

const AeSensor::SensitivityRange kRange{0, 20, 1, 10};

/// The true elevational offset of the AE in the image of each recorded pose [mm].
std::vector<double> midplaneErrors(const Collector& c, const sim::World& world) {
  std::vector<double> e;
  for (const Observation& ob : c.observations())
    e.push_back(
        std::abs(((ob.base_T_tool * world.trueToolTImage()).inverse() * world.trueAeBase()).y()));
  return e;
}

/// An AE board without a sensitivity command, forwarding the simulator's readings.
class HandSetAe final : public AeSensor {
 public:
  explicit HandSetAe(AeSensor& inner) : inner_(inner) {}
  AeReading read(std::chrono::milliseconds t) override { return inner_.read(t); }
  std::string name() const override { return "hand-set AE"; }

 private:
  AeSensor& inner_;
};

}  // namespace

TEST_CASE("sensitivity modes parse and print", "[collect][sensitivity]") {
  CHECK(parseSensitivityMode("off").mode == SensitivityMode::Off);
  CHECK(parseSensitivityMode("auto").mode == SensitivityMode::Auto);
  const AeSensitivityOptions f = parseSensitivityMode("fixed:17.5");
  CHECK(f.mode == SensitivityMode::Fixed);
  CHECK(f.fixed_level == 17.5);
  CHECK(toString(f) == "fixed:17.5");
  CHECK(toString(parseSensitivityMode("auto")) == "auto");
  CHECK_THROWS_WITH(parseSensitivityMode("max"),
                    Catch::Contains("'max'") && Catch::Contains("fixed:LEVEL"));
  CHECK_THROWS_AS(parseSensitivityMode("fixed:"), InvalidArgument);
  CHECK_THROWS_AS(parseSensitivityMode("fixed:high"), InvalidArgument);
}

TEST_CASE("a target's tilt is the angle its image z turns from the origin's",
          "[collect][sensitivity]") {
  ProtocolTarget t;
  CHECK(targetTiltDeg(t) == 0.0);
  t.rotation_rad = Eigen::Vector3d(0, 0, 45.0 * M_PI / 180.0);  // about image z: the beam stays
  CHECK(targetTiltDeg(t) == Approx(0.0).margin(1e-9));
  t.rotation_rad = Eigen::Vector3d(-30.0 * M_PI / 180.0, 0, 0);
  CHECK(targetTiltDeg(t) == Approx(30.0).epsilon(1e-12));
  t.rotation_rad = Eigen::Vector3d(0, 45.0 * M_PI / 180.0, 0);
  CHECK(targetTiltDeg(t) == Approx(45.0).epsilon(1e-12));
}

TEST_CASE("auto raises after dim searches, lowers after bright ones, keeps what worked",
          "[collect][sensitivity]") {
  const AeSensitivityOptions o = parseSensitivityMode("auto");  // 40..200 counts, 2 steps
  CHECK(chooseSensitivity({}, 30.0, 10.0, kRange, o) == 10.0);  // nothing seen: as it is
  const std::vector<SensitivitySample> h{{0.0, 10.0, 120.0}, {30.0, 10.0, 30.0}};
  CHECK(chooseSensitivity(h, 0.0, 10.0, kRange, o) == 10.0);   // 120 counts: in the band
  CHECK(chooseSensitivity(h, 30.0, 10.0, kRange, o) == 12.0);  // 30 < 40: raise
  CHECK(chooseSensitivity(h, 26.0, 10.0, kRange, o) == 12.0);  // same window (7.5 deg)
  CHECK(chooseSensitivity(h, 45.0, 10.0, kRange, o) == 12.0);  // none near: the nearest, 30
  // The latest in the window wins: after the raise the 30 deg search saw 90 counts.
  std::vector<SensitivitySample> h2 = h;
  h2.push_back({30.0, 12.0, 90.0});
  CHECK(chooseSensitivity(h2, 30.0, 10.0, kRange, o) == 12.0);
  h2.push_back({0.0, 19.0, 255.0});  // saturated: lower
  CHECK(chooseSensitivity(h2, 0.0, 10.0, kRange, o) == 17.0);
  // Clamped to the board's range and its grid.
  CHECK(chooseSensitivity({{45.0, 20.0, 10.0}}, 45.0, 10.0, kRange, o) == 20.0);
  CHECK(stepSensitivity(0.5, -2, kRange) == 0.0);
  CHECK(stepSensitivity(10.0, 3, AeSensor::SensitivityRange{0, 10, 0, 5}) == 10.0);
  CHECK(stepSensitivity(4.0, 1, AeSensor::SensitivityRange{0, 10, 0, 5}) == 4.5);
}

TEST_CASE("history: the origin and each recorded search with its target's tilt",
          "[collect][sensitivity]") {
  const Protocol p = wideProtocol();
  JournalObservation origin;
  origin.observation.ae_sensitivity = 10.0;
  origin.observation.tc_profile = {{-0.5, 40}, {0.0, 118}, {0.5, 37}};
  JournalObservation a;
  a.target = 0;  // rot_x-45_p1
  a.observation.ae_sensitivity = 18.0;
  a.observation.tc_profile = {{0.0, 61}};
  JournalObservation unset;  // a board that reports no setting: not a sample
  unset.target = 1;
  const auto h = sensitivityHistory(origin, {a, unset}, p);
  REQUIRE(h.size() == 2);
  CHECK(h[0].tilt_deg == 0.0);
  CHECK(h[0].brightest_tc == 118.0);
  CHECK(h[1].tilt_deg == Approx(45.0).epsilon(1e-12));
  CHECK(h[1].level == 18.0);
  CHECK(h[1].brightest_tc == 61.0);
}

TEST_CASE("wide protocol on the simulator: off pauses at 45 deg, auto completes and records",
          "[collect][sensitivity][sim]") {
  sim::SimConfig cfg;
  cfg.seed = 2;
  const Protocol wide = wideProtocol();
  {
    INFO("off: the board stays at its nominal setting, beyond the 40 deg cut-off at 45 deg");
    sim::World world(cfg);
    const fs::path path = scratch("wide_off.jsonl");
    fs::remove(path);
    CollectOptions opt = aecal::test::optionsFor(world);
    JournalWriter journal = JournalWriter::create(path, wide, world.teach(), opt.probe, "fast", {});
    Collector c(world.robot(), world.ae(), world.clock(), wide, world.teach(), opt, journal);
    const CollectReport rep = c.run();
    CHECK(rep.status == Status::NotFound);
    REQUIRE(rep.paused_target.has_value());
    CHECK(std::abs(targetTiltDeg(wide.targets[*rep.paused_target]) - 45.0) < 1e-6);
    for (const Observation& ob : c.observations()) CHECK(ob.ae_sensitivity == 10.0);
    fs::remove(path);
  }
  sim::World world(cfg);
  const fs::path path = scratch("wide_auto.jsonl");
  fs::remove(path);
  CollectOptions opt = aecal::test::optionsFor(world);
  opt.ae_sensitivity = parseSensitivityMode("auto");
  JournalWriter journal = JournalWriter::create(path, wide, world.teach(), opt.probe, "fast", {});
  Collector c(world.robot(), world.ae(), world.clock(), wide, world.teach(), opt, journal);
  const CollectReport rep = c.run();
  REQUIRE(rep.status == Status::Completed);
  const auto obs = c.observations();
  REQUIRE(obs.size() == 14);
  const JournalContents jc = readJournal(path);
  REQUIRE(jc.observations.size() == 14);
  const std::vector<double> e = midplaneErrors(c, world);
  for (std::size_t i = 0; i < obs.size(); ++i) {
    INFO(obs[i].tags.at(0));
    REQUIRE(obs[i].ae_sensitivity.has_value());
    // The journal says what the board was set to, to the bit.
    CHECK(jc.observations[i].observation.ae_sensitivity == obs[i].ae_sensitivity);
    const ProtocolTarget& t = wide.targets[static_cast<std::size_t>(jc.observations[i].target)];
    const double tilt = targetTiltDeg(t);
    // 45 deg needs a gain g with 40 + 8.57 ln g >= 45 (docs/simulator.md): g >= 1.79, a setting
    // of at least 10 + 20 log10(1.79) / 1.5 = 13.4, so 14 on the board's grid; at 0 deg the
    // nominal setting's 120 counts are in the band already.
    if (tilt > 40.0) CHECK(*obs[i].ae_sensitivity >= 14.0);
    if (tilt < 1.0) CHECK(*obs[i].ae_sensitivity == 10.0);
    // Mid-plane error. Tilted 45 deg about image x, the beam angle changes along the search by
    // atan(y / z): beyond the cut-off the amplitude falls as exp(-theta / tail), so the profile
    // is a Gaussian times exp(-k y), k = 1 / (z tail_rad), whose peak is k sigma(z)^2 off the
    // mid-plane (0.18 mm at z = 18, 0.27 mm at z = 30). The rest: 3 sigma of the peak fit from
    // the counting noise (0.04 mm, SearchOptions::fast_sweep_sd_mm) and a little for the
    // planning X that moves the recorded pose onto the peak: 0.15 mm.
    const double z = t.ae_xz_mm.y();
    const double sigma = 0.6 + 0.05 * std::abs(z - 20.0);
    const bool about_x = std::abs(t.rotation_rad.x()) > 0.1;
    const double bias = about_x ? sigma * sigma / (z * 8.57 * M_PI / 180.0) : 0.0;
    CHECK(e[i] <= bias + 0.15);
    // The tail's slope is the steepest the profile can have, so the bound above holds always;
    // the one below only when the whole profile (+-2 sigma, atan(2 sigma / z) of beam angle)
    // lies beyond the cut-off, which the gain moves out to 40 + 8.57 ln g deg (docs/simulator.md
    // "AE sensitivity"; g = 10^(1.5 (setting - 10) / 20)). At the setting auto picks here (14,
    // cut-off 45.9 deg) the profile straddles the cut-off, where the directivity is flatter and
    // the shift anywhere between none and the tail's (the old lower bound failed on 3 of
    // seeds 1-8).
    const double g = std::pow(10.0, 1.5 * (*obs[i].ae_sensitivity - 10.0) / 20.0);
    const double cutoff_deg = 40.0 + 8.57 * std::log(g);
    const double spread_deg = std::atan(2.0 * sigma / z) * 180.0 / M_PI;
    if (about_x && tilt - spread_deg > cutoff_deg) CHECK(e[i] >= bias - 0.15);
  }
  fs::remove(path);
}

TEST_CASE("a paused run resumed with auto continues with the recorded settings",
          "[collect][sensitivity][sim]") {
  sim::SimConfig cfg;
  cfg.seed = 4;
  const Protocol wide = wideProtocol();
  sim::World world(cfg);
  const fs::path path = scratch("wide_resume.jsonl");
  fs::remove(path);
  CollectOptions off = aecal::test::optionsFor(world);
  std::size_t before = 0;
  {
    JournalWriter journal = JournalWriter::create(path, wide, world.teach(), off.probe, "fast", {});
    Collector c(world.robot(), world.ae(), world.clock(), wide, world.teach(), off, journal);
    REQUIRE(c.run().status == Status::NotFound);
    before = c.observations().size();
  }
  const JournalContents jc = readJournal(path);
  REQUIRE(jc.observations.size() == before);
  for (const auto& o : jc.observations) CHECK(o.observation.ae_sensitivity == 10.0);
  CollectOptions autoo = off;
  autoo.ae_sensitivity = parseSensitivityMode("auto");
  JournalWriter journal = JournalWriter::resume(path, jc);
  Collector resumed(world.robot(), world.ae(), world.clock(), jc, autoo, journal);
  CHECK(resumed.run().status == Status::Completed);
  const auto obs = resumed.observations();
  CHECK(obs.size() == 14);
  for (std::size_t i = 0; i < before; ++i) CHECK(obs[i].ae_sensitivity == 10.0);
}

TEST_CASE("fixed on a board without the command pauses naming it, auto leaves it alone",
          "[collect][sensitivity][sim]") {
  sim::World world;
  HandSetAe ae(world.ae());
  const fs::path path = scratch("handset.jsonl");
  fs::remove(path);
  CollectOptions opt = aecal::test::optionsFor(world);
  opt.ae_sensitivity = parseSensitivityMode("fixed:20");
  {
    JournalWriter journal =
        JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
    Collector c(world.robot(), ae, world.clock(), quickProtocol(), world.teach(), opt, journal);
    const CollectReport rep = c.run();
    CHECK(rep.status == Status::AeSilent);
    CHECK_THAT(rep.message, Catch::Contains("hand-set AE") && Catch::Contains("no sensitivity"));
    CHECK(rep.recorded == 0);
  }
  fs::remove(path);
  opt.ae_sensitivity = parseSensitivityMode("auto");
  Protocol two = quickProtocol();
  two.targets.resize(2);
  JournalWriter journal = JournalWriter::create(path, two, world.teach(), opt.probe, "fast", {});
  Collector c(world.robot(), ae, world.clock(), two, world.teach(), opt, journal);
  CHECK(c.run().status == Status::Completed);
  for (const Observation& ob : c.observations()) CHECK_FALSE(ob.ae_sensitivity.has_value());
  CHECK(world.ae().sensitivity() == 10.0);
  fs::remove(path);
}
