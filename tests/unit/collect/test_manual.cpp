// Manual mode's logic (collect/manual.hpp) on the simulator's devices and on fakes: the
// stillness check, record / undo / finish with everything journaled, refusals that say what
// to do, jogs along and about the image axes, resuming a manual journal.

#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include <unistd.h>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/collect/manual.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

namespace {

fs::path scratch(const std::string& name) {
  return aecal::test::scratchFile("manual", name + ".jsonl");
}

Eigen::Matrix3d lookingDown() {
  Eigen::Matrix3d R;
  R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  return R;
}

/// A Clock that only advances when told to.
class StepClock final : public Clock {
 public:
  double nowS() const override { return t_; }
  void sleepForS(double d) override { t_ += d; }

 private:
  double t_ = 0;
};

/// A Robot whose reported position drifts at a constant speed along base x with clock time.
class DriftingRobot final : public Robot {
 public:
  DriftingRobot(const Clock& clock, double speed_mm_per_s) : clock_(clock), v_(speed_mm_per_s) {}
  Eigen::Isometry3d pose() override {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translation().x() = v_ * clock_.nowS();
    return T;
  }
  void moveTo(const Eigen::Isometry3d&, const MoveLimits&, std::chrono::milliseconds) override {}
  void stop() noexcept override {}
  RobotState state() override { return RobotState::Ready; }
  std::string name() const override { return "drifting robot"; }

 private:
  const Clock& clock_;
  double v_;
};

/// The world with the arm placed so the AE appears at p (in the mid-plane, y = 0).
void placeAe(sim::World& w, const Eigen::Vector3d& p) {
  w.robot().setTruePose(w.toolPoseSeeing(p, lookingDown()));
}

ManualOptions optionsFor(const sim::World& w) {
  ManualOptions o;
  o.probe = w.localisingProbe();
  return o;
}

JournalWriter manualJournal(const fs::path& path, const sim::World& w, const ManualOptions& o) {
  return JournalWriter::create(path, Protocol{"manual", "", {}}, w.teach(), o.probe, "manual",
                               {{"world", "sim"}});
}

/// A simulated world, the manual options for it and a new manual journal at scratch(name).
struct ManualRig {
  explicit ManualRig(const std::string& name)
      : opt(optionsFor(world)), path(scratch(name)), journal(manualJournal(path, world, opt)) {}
  sim::World world;
  ManualOptions opt;
  fs::path path;
  JournalWriter journal;
};

}  // namespace

TEST_CASE("measureStillPose: a still arm is still, a drifting one is caught") {
  StepClock clock;
  StillnessOptions o;  // 10 samples over 0.3 s
  SECTION("still") {
    DriftingRobot robot(clock, 0.0);
    const StillPose p = measureStillPose(robot, clock, o);
    CHECK(p.still);
    CHECK(p.spread_mm == 0.0);
    CHECK(clock.nowS() == Approx(0.3));  // the window was waited through
  }
  SECTION("drifting at 2 mm/s") {
    // Samples at 0, W/9, ..., W along a line: the mean is the middle, the farthest sample is
    // v W / 2 = 2 * 0.3 / 2 = 0.3 mm from it, over the 0.2 mm tolerance.
    DriftingRobot robot(clock, 2.0);
    const StillPose p = measureStillPose(robot, clock, o);
    CHECK_FALSE(p.still);
    CHECK(p.spread_mm == Approx(0.3).epsilon(1e-12));
    CHECK(p.base_T_tool.translation().x() == Approx(0.3).epsilon(1e-12));
  }
  SECTION("drifting at 1 mm/s is within the tolerance (0.15 mm)") {
    DriftingRobot robot(clock, 1.0);
    CHECK(measureStillPose(robot, clock, o).still);
  }
  SECTION("bad options") {
    DriftingRobot robot(clock, 0.0);
    o.samples = 1;
    CHECK_THROWS_AS(measureStillPose(robot, clock, o), InvalidArgument);
  }
}

TEST_CASE("measureStillPose on the simulated arm: the mean pose is the executed one") {
  sim::World world;  // default noise: 0.03 mm, 0.01 deg per axis on every reported pose
  placeAe(world, {0.0, 0.0, 20.0});
  const StillPose p = measureStillPose(world.robot(), world.clock(), StillnessOptions{});
  CHECK(p.still);
  // Mean of 10 samples with 0.03 mm per axis: 3-D error sigma 0.03 sqrt(3/10) = 0.016 mm;
  // 5 sigma = 0.08 mm.
  CHECK((p.base_T_tool.translation() - world.robot().truePose().translation()).norm() < 0.08);
}

TEST_CASE("ManualSession records, undoes and finishes, journaling each step") {
  ManualRig rig("record");
  auto& [world, opt, path, journal] = rig;
  ManualSession s(world.robot(), world.ae(), world.clock(), opt, journal, world.trueToolTImage());

  const std::vector<Eigen::Vector3d> spots = {{-10, 0, 18}, {5, 0, 25}, {12, 0, 32}};
  // Localisation bounds (Eq. 1-2, as in the simulator's reading tests): lateral within half a
  // pitch (ES is the nearest element), axial within rounding + 5 sigma of trigger jitter in
  // samples times mm per sample.
  const double pitch = opt.probe.pitchMm();
  const double mm_per_sample = 1000.0 * opt.probe.sos_m_per_s / opt.probe.sampling_rate_hz;
  const double z_bound =
      (0.5 + 5.0 * world.config().ae.trigger_jitter_samples) * mm_per_sample + 0.01;
  for (std::size_t k = 0; k < spots.size(); ++k) {
    placeAe(world, spots[k]);
    const ManualEvent ev = s.handleKey('\n');
    INFO(ev.message);
    REQUIRE(ev.kind == ManualEvent::Kind::Recorded);
    CHECK(s.recorded() == k + 1);
    const Observation ob = s.observations().back();
    CHECK(std::abs(ob.p_image.x() - spots[k].x()) <= pitch / 2 + 1e-9);
    CHECK(std::abs(ob.p_image.z() - spots[k].z()) <= z_bound);
    REQUIRE(ob.reading.has_value());
    CHECK(ob.reading->tc > 0);
    // The recorded pose is the robot's report itself (the mean while still), moved nowhere:
    // nothing to keep beside it (docs/collect.md "Manual mode").
    CHECK_FALSE(ob.reported_base_T_tool);
  }
  CHECK(s.handleKey('u').kind == ManualEvent::Kind::Undone);
  CHECK(s.recorded() == 2);
  placeAe(world, {0, 0, 22});
  REQUIRE(s.handleKey('\r').kind == ManualEvent::Kind::Recorded);
  CHECK(s.handleKey('q').kind == ManualEvent::Kind::Finished);
  CHECK(s.finished());
  journal.close();

  // The journal holds exactly what the session holds: 4 recorded, 1 withdrawn.
  const JournalContents c = readJournal(path);
  REQUIRE(c.observations.size() == 3);
  CHECK(c.protocol.targets.size() == 4);  // one target per record, the withdrawn one included
  CHECK(c.strategy == "manual");
  const std::vector<Observation> mine = s.observations();
  for (std::size_t k = 0; k < 3; ++k) {
    CHECK(c.observations[k].observation.base_T_tool.isApprox(mine[k].base_T_tool, 1e-12));
    CHECK(c.observations[k].observation.p_image == mine[k].p_image);
  }
  CHECK(c.observations[2].target == 3);
  CHECK(c.observations[2].observation.tags == std::vector<std::string>{"manual4"});
  fs::remove(path);
}

TEST_CASE("ManualSession refuses what it cannot record, and says what to do") {
  ManualRig rig("refuse");
  auto& [world, opt, path, journal] = rig;
  ManualSession s(world.robot(), world.ae(), world.clock(), opt, journal, world.trueToolTImage());
  SECTION("nothing to undo") {
    const ManualEvent ev = s.undo();
    CHECK(ev.kind == ManualEvent::Kind::Refused);
    CHECK(ev.message.find("nothing to undo") != std::string::npos);
  }
  SECTION("the AE far off the image plane") {
    // 10 mm along elevation is over 10 beam sigmas (0.6-1.6 mm) away: TC is 0 in every frame.
    placeAe(world, {0, 10, 20});
    const ManualEvent ev = s.record();
    CHECK(ev.kind == ManualEvent::Kind::Refused);
    CHECK(ev.message.find("not in the image plane") != std::string::npos);
    CHECK(s.recorded() == 0);
  }
  SECTION("the arm moving") {
    StepClock clock;
    DriftingRobot robot(clock, 5.0);
    ManualSession moving(robot, world.ae(), clock, opt, journal, world.trueToolTImage());
    const ManualEvent ev = moving.record();
    CHECK(ev.kind == ManualEvent::Kind::Refused);
    CHECK(ev.message.find("hold it still") != std::string::npos);
  }
  SECTION("a probe configured with another element count than the board's") {
    // The AE in the plane, so frames are lit, but the probe says 192 elements: recording
    // would scale x by the wrong pitch.
    placeAe(world, {0, 0, 20});
    ManualOptions other = opt;
    other.probe.element_count = 192;
    ManualSession wrong(world.robot(), world.ae(), world.clock(), other, journal,
                        world.trueToolTImage());
    const ManualEvent ev = wrong.record();
    CHECK(ev.kind == ManualEvent::Kind::Refused);
    CHECK(ev.message.find("ntotal = 128") != std::string::npos);
    CHECK(ev.message.find("aecal teach --elements") != std::string::npos);
    CHECK(wrong.recorded() == 0);
  }
  SECTION("jogs are off") {
    CHECK(s.handleKey('X').kind == ManualEvent::Kind::Refused);
    CHECK(s.handleKey('+').kind == ManualEvent::Kind::Ignored);
  }
  SECTION("an unknown key") { CHECK(s.handleKey('w').kind == ManualEvent::Kind::Ignored); }
  journal.close();
  CHECK(readJournal(path).observations.empty());  // nothing refused reached the journal
  fs::remove(path);
}

TEST_CASE("ManualSession jogs move the image along and about its own axes") {
  sim::SimConfig config;
  config.robot.repeatability_mm = 0.0;  // executed = commanded, so the checks are geometric
  sim::World world(config);
  ManualOptions opt = optionsFor(world);
  opt.allow_jog = true;
  const fs::path path = scratch("jog");
  JournalWriter journal = manualJournal(path, world, opt);
  // Jogs with the true X: the image moves exactly as asked.
  ManualSession s(world.robot(), world.ae(), world.clock(), opt, journal, world.trueToolTImage());
  placeAe(world, {0, 0, 20});
  s.refresh(std::chrono::milliseconds(200));
  // Jogs start from the *reported* pose (noise 0.03 mm, 0.01 deg per axis): the AE lands within
  // 5 sigma of that, 0.15 mm * sqrt(3) + 20 mm * 0.05 deg * sqrt(3) (the angle error seen at
  // 20 mm) = 0.29 mm; 0.3 mm.
  constexpr double kTol = 0.3;
  SECTION("X moves the image +1 mm along its x: the AE appears 1 mm further to -x") {
    REQUIRE(s.handleKey('X').kind == ManualEvent::Kind::Moved);
    CHECK((world.aeInImageTrue() - Eigen::Vector3d(-1, 0, 20)).norm() < kTol);
  }
  SECTION("+ doubles the step; y moves the image -2 mm along its y") {
    REQUIRE(s.handleKey('+').kind == ManualEvent::Kind::Moved);
    CHECK(s.jogStepMm() == 2.0);
    CHECK(s.jogStepDeg() == 4.0);
    REQUIRE(s.handleKey('y').kind == ManualEvent::Kind::Moved);
    CHECK((world.aeInImageTrue() - Eigen::Vector3d(0, 2, 20)).norm() < kTol);
  }
  SECTION("K rotates about the image z through the seen AE: the AE stays where it is") {
    const Eigen::Matrix3d R0 = (world.robot().truePose() * world.trueToolTImage()).linear();
    REQUIRE(s.handleKey('K').kind == ManualEvent::Kind::Moved);
    // Pivot = the localised AE, within half a pitch laterally and ~0.1 mm axially of the true
    // one; a 2 deg rotation moves the AE by pivot error * 2 sin(1 deg) < 0.01 mm.
    CHECK((world.aeInImageTrue() - Eigen::Vector3d(0, 0, 20)).norm() < kTol);
    const Eigen::Matrix3d R1 = (world.robot().truePose() * world.trueToolTImage()).linear();
    const Eigen::AngleAxisd turn(R0.transpose() * R1);
    CHECK(turn.angle() == Approx(2.0 * M_PI / 180.0).margin(0.05 * M_PI / 180.0 * 3));
    CHECK(std::abs(turn.axis().z()) > 0.99);
  }
  SECTION("a jog outside the workspace is refused before it is sent") {
    ManualOptions tight = opt;
    const Eigen::Vector3d here = world.robot().truePose().translation();
    tight.safety.box_min_base = here - Eigen::Vector3d::Constant(0.5);
    tight.safety.box_max_base = here + Eigen::Vector3d::Constant(0.5);
    ManualSession boxed(world.robot(), world.ae(), world.clock(), tight, journal,
                        world.trueToolTImage());
    const std::uint64_t moves = world.robot().movesAccepted();
    boxed.handleKey('+');
    const ManualEvent ev = boxed.handleKey('Z');  // 2 mm along image z: out of the 1 mm box
    CHECK(ev.kind == ManualEvent::Kind::Refused);
    CHECK(world.robot().movesAccepted() == moves);
  }
  journal.close();
  fs::remove(path);
}

TEST_CASE("a manual journal resumes: old observations kept, new targets numbered after them") {
  sim::World world;
  const ManualOptions opt = optionsFor(world);
  const fs::path path = scratch("resume");
  {
    JournalWriter journal = manualJournal(path, world, opt);
    ManualSession s(world.robot(), world.ae(), world.clock(), opt, journal, world.trueToolTImage());
    placeAe(world, {-5, 0, 20});
    REQUIRE(s.record().kind == ManualEvent::Kind::Recorded);
    placeAe(world, {5, 0, 26});
    REQUIRE(s.record().kind == ManualEvent::Kind::Recorded);
    REQUIRE(s.undo().kind == ManualEvent::Kind::Undone);
  }  // the session ends without 'q' (a crash, Ctrl-C)
  const JournalContents before = readJournal(path);
  REQUIRE(before.observations.size() == 1);
  JournalWriter journal = JournalWriter::resume(path, before);
  ManualSession s(world.robot(), world.ae(), world.clock(), opt, journal, world.trueToolTImage(),
                  &before);
  CHECK(s.recorded() == 1);
  placeAe(world, {8, 0, 30});
  REQUIRE(s.record().kind == ManualEvent::Kind::Recorded);
  journal.close();
  const JournalContents after = readJournal(path);
  REQUIRE(after.observations.size() == 2);
  CHECK(after.observations[0].target == 0);
  CHECK(after.observations[1].target == 2);
  fs::remove(path);
}
