// simulateDataset: a data set as a collection would see it, with ground truth.
#include <cmath>

#include <catch2/catch.hpp>

#include "aecal/sim/physics.hpp"
#include "aecal/sim/simulate.hpp"
#include "sim_test_util.hpp"

using namespace aecal;
using namespace aecal::sim;
using namespace aecal::sim::test;

TEST_CASE("quick protocol: 14 observations consistent with the truth", "[sim][simulate]") {
  SimConfig c;  // all noise on
  c.seed = 5;
  c.probe.sos_m_per_s = trueSpeedOfSoundMPerS(c.water);  // no SOS mismatch: bound below
  World world(c);
  SimulateReport report;
  const Dataset d = simulateDataset(world, quickProtocol(), {}, &report);
  REQUIRE(d.observations.size() == 14);
  CHECK(report.skipped.empty());
  REQUIRE(d.truth.has_value());
  CHECK(d.truth->tool_T_image.isApprox(world.trueToolTImage()));
  CHECK(d.truth->P_base == world.trueAeBase());
  CHECK(d.truth->sos_true_m_per_s == world.sosTrueMPerS());
  CHECK(d.probe.sos_m_per_s == c.probe.sos_m_per_s);
  // |B X_true p - P| is bounded by the error sources (worst cases): lateral quantisation
  // pitch/2 = 0.148; axial rounding + 5-sigma jitter 3 samples = 0.111; the elevational
  // residual (5 x 0.05) + repeatability (0.1) = 0.35, which p does not carry; reported pose
  // noise 5 sqrt(3) 0.03 = 0.26 mm and 5 sqrt(3) 0.01 deg over a ~140 mm lever = 0.21 mm.
  const double bound = 0.148 + 0.111 + 0.35 + 0.26 + 0.21;
  double previous_t = -1.0;
  for (const Observation& ob : d.observations) {
    const Eigen::Vector3d P = ob.base_T_tool * d.truth->tool_T_image * ob.p_image;
    CHECK((P - d.truth->P_base).norm() < bound);
    REQUIRE(ob.reading.has_value());
    CHECK(ob.reading->tc > 0);
    CHECK(ob.p_image.y() == 0.0);
    CHECK(ob.time_s > previous_t);
    previous_t = ob.time_s;
    REQUIRE(ob.tags.size() == 1);
  }
  CHECK(d.observations.front().tags[0] == quickProtocol().targets.front().label);
  CHECK(report.simulated_time_s > 14 * 0.3);
}

TEST_CASE("with the default assumed SOS the data carry the axial scale error", "[sim][simulate]") {
  SimConfig c;  // assumed 1540 m/s, water at 20 C (1482.3 m/s)
  World world(c);
  const Dataset d = simulateDataset(world, fullProtocol());
  CHECK(d.observations.size() == 40);
  const double ratio = 1540.0 / world.sosTrueMPerS();
  for (const Observation& ob : d.observations) {
    // Where the AE truly is in the image at that (reported) pose, and what was localised.
    const Eigen::Vector3d p_true =
        (ob.base_T_tool * d.truth->tool_T_image).inverse() * d.truth->P_base;
    // z_loc = ratio z_true, up to:
    //  - DLY rounding (0.5 sample) + 5 sigma of the 0.5-sample trigger jitter = 3 samples,
    //    3 x 1000 x 1540 / 40e6 = 0.116 mm at the assumed SOS;
    //  - the reported pose (one sample, RobotConfig: 0.03 mm and 0.01 deg per axis, 1 sigma)
    //    against the true one at which the AE was heard: along image z, 0.03 mm from the
    //    translation and 1.75e-4 rad x at most 140 mm of lever (tooltip to the deepest AE) =
    //    0.024 mm from the rotation, together sigma = 0.039 mm; 5 sigma (a chance of 2e-5 that
    //    any of the 40 exceeds it) is 0.19 mm, scaled by the ratio 1.04: 0.20 mm;
    //  - the AE off the mid-plane by y <= 0.35 mm makes the flight path sqrt(z^2 + y^2), longer
    //    by at most y^2 / (2 z) = 0.006 mm at z >= 10 mm: 0.01 mm.
    CHECK(ob.p_image.z() == Approx(ratio * p_true.z()).margin(0.116 + 0.20 + 0.01));
  }
}

TEST_CASE("targets beyond the directivity cut-off are skipped and reported", "[sim][simulate]") {
  World world;
  Protocol p;
  p.name = "steep";
  ProtocolTarget ok;
  ok.label = "flat";
  ProtocolTarget steep;
  steep.rotation_rad = Eigen::Vector3d(deg(55.0), 0.0, 0.0);
  steep.label = "steep";
  p.targets = {ok, steep};
  SimulateReport report;
  const Dataset d = simulateDataset(world, p, {}, &report);
  CHECK(d.observations.size() == 1);
  REQUIRE(report.skipped.size() == 1);
  CHECK(report.skipped[0].find("steep") == 0);
}

TEST_CASE("simulateDataset is deterministic for a seed", "[sim][simulate][determinism]") {
  SimConfig c;
  c.seed = 21;
  World a(c);
  World b(c);
  const Dataset da = simulateDataset(a, quickProtocol());
  const Dataset db = simulateDataset(b, quickProtocol());
  REQUIRE(da.observations.size() == db.observations.size());
  for (std::size_t i = 0; i < da.observations.size(); ++i) {
    CHECK(da.observations[i].base_T_tool.matrix() == db.observations[i].base_T_tool.matrix());
    CHECK(da.observations[i].p_image == db.observations[i].p_image);
  }
}

TEST_CASE("garbled readings with fields out of range are re-read", "[sim][simulate]") {
  SimConfig c;
  c.faults.push_back(Fault::byCount(FaultKind::GarbageReading, 3, 12));
  World world(c);
  const Dataset d = simulateDataset(world, quickProtocol());
  CHECK(d.observations.size() == 14);
  for (const Observation& ob : d.observations) {
    REQUIRE(ob.reading.has_value());
    CHECK(ob.reading->es >= 1);
    CHECK(ob.reading->es <= 128);
  }
}
