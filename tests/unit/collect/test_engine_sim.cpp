// The engine against the simulator: a whole quick-protocol run, mid-plane accuracy, pauses on
// faults and their resumption with every observation kept exactly once, the not-found pause,
// workspace refusal before sending, and Ctrl-C.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <set>

#include <unistd.h>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/localisation.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
namespace fs = std::filesystem;

using aecal::test::optionsFor;
using aecal::test::seededSimConfig;

namespace {

fs::path scratch(const std::string& name) { return aecal::test::scratchFile("collect_sim", name); }

/// A Robot that forwards to another and remembers every target it was sent.
class RecordingRobot final : public Robot {
 public:
  explicit RecordingRobot(Robot& r) : r_(r) {}
  Eigen::Isometry3d pose() override { return r_.pose(); }
  void moveTo(const Eigen::Isometry3d& T, const MoveLimits& l,
              std::chrono::milliseconds t) override {
    sent.push_back(T);
    r_.moveTo(T, l, t);
  }
  void stop() noexcept override { r_.stop(); }
  RobotState state() override { return r_.state(); }
  std::string name() const override { return r_.name(); }
  std::vector<Eigen::Isometry3d> sent;

 private:
  Robot& r_;
};

}  // namespace

TEST_CASE("quick protocol on the simulator: sub-millimetre X, mid-plane to 0.1 mm on average",
          "[collect][engine][sim]") {
  double fast_mean = 0;
  for (const std::string strategy : {"fast", "paper"}) {
    INFO(strategy);
    sim::World world(seededSimConfig(3));
    const fs::path path = scratch("quick_" + strategy + ".jsonl");
    const CollectOptions opt = optionsFor(world, strategy);
    JournalWriter journal =
        JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, strategy, {});
    Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
                journal);
    CHECK(c.teachEstimate().z_points_down);
    bool saw_sigma = false;
    const CollectReport rep = c.run(nullptr, [&](const Progress& p) {
      saw_sigma = saw_sigma || p.corner_sigma_mm.has_value();
    });
    REQUIRE(rep.status == Status::Completed);
    CHECK(rep.recorded == 14);
    // Each observation's mid-plane error: the AE's true y in the image of the pose it records.
    std::vector<double> y_error;
    for (const Observation& ob : c.observations())
      y_error.push_back(
          std::abs(((ob.base_T_tool * world.trueToolTImage()).inverse() * world.trueAeBase()).y()));
    REQUIRE(y_error.size() == 14);
    const double worst = *std::max_element(y_error.begin(), y_error.end());
    double mean = 0;
    for (double e : y_error) mean += e / static_cast<double>(y_error.size());
    if (strategy == "fast") {
      // The default strategy's promise: on the mid-plane to 0.1 mm on average. A single
      // observation can be off by 3 sigma of the peak fit (the sweep aims at 0.04 mm from the
      // counting noise, SearchOptions::fast_sweep_sd_mm) plus the shift of the TC peak off the
      // mid-plane by the AE's directivity at 30 deg (up to ~0.1 mm, docs/benchmarks.md): 0.25 mm.
      CHECK(mean <= 0.1);
      CHECK(worst <= 0.25);
      CHECK(saw_sigma);  // the online estimate reported a predicted corner sigma
      fast_mean = mean;
    } else {
      // The paper's search picks the largest of 6 single noisy TC reads 0.1 mm apart: with
      // sqrt(TC) noise on a beam of sigma >= 0.6 mm it lands within the beam's half width.
      CHECK(worst <= 1.5);
      CHECK(fast_mean < mean);  // the default is at least as accurate as the paper's
    }
    const auto est = estimateCalibration(c.observations(), opt.probe);
    REQUIRE(est.has_value());
    const TruthErrors err = compareToTruth(est->tool_T_image, world.trueToolTImage(), opt.probe);
    // Sub-millimetre calibration from 14 observations (the paper's repeatability is 0.8 mm).
    CHECK(err.translation_mm < 1.0);
    CHECK(err.corner_mm.maxCoeff() < 1.0);
    const JournalContents jc = readJournal(path);
    CHECK(jc.ended);
    CHECK(jc.observations.size() == 14);
    fs::remove(path);
  }
}

TEST_CASE("faults pause the run, and resuming keeps every observation exactly once",
          "[collect][engine][sim][faults]") {
  struct Case {
    sim::FaultKind kind;
    Status expected;
  };
  for (const Case fc : {Case{sim::FaultKind::ProtectiveStop, Status::ProtectiveStop},
                        Case{sim::FaultKind::ConnectionLoss, Status::ConnectionLost},
                        Case{sim::FaultKind::AeUnplugged, Status::AeSilent}}) {
    INFO(toString(fc.expected));
    sim::World world(seededSimConfig(4));
    // Strike in the middle of the protocol: move 16 of the arm (about two per observation:
    // the approach and a sweep through the beam, which the fault stops half-way), or AE
    // frame 150.
    if (fc.kind == sim::FaultKind::AeUnplugged)
      world.addFault(sim::Fault::byCount(fc.kind, 150, 0));
    else
      world.addFault(sim::Fault::byCount(fc.kind, 16, 1));
    const fs::path path = scratch("fault.jsonl");
    const CollectOptions opt = optionsFor(world, "fast");
    std::size_t before = 0;
    {
      JournalWriter journal =
          JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
      Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
                  journal);
      const CollectReport rep = c.run();
      REQUIRE(rep.status == fc.expected);
      CHECK_FALSE(rep.what_to_do.empty());
      before = rep.recorded;
      CHECK(before > 0);
      CHECK(before < 14);
    }
    // The user fixes it...
    world.clearFaults();
    world.robot().unlockProtectiveStop();
    world.robot().reconnect();
    world.ae().replug();
    // ...and resumes from the journal, as `aecal collect --resume` does.
    JournalContents jc = readJournal(path);
    CHECK(jc.observations.size() == before);
    {
      JournalWriter journal = JournalWriter::resume(path, jc);
      Collector c(world.robot(), world.ae(), world.clock(), jc, opt, journal);
      const CollectReport rep = c.run();
      REQUIRE(rep.status == Status::Completed);
      CHECK(rep.recorded == 14);
    }
    jc = readJournal(path);  // throws if any target were recorded twice
    std::set<int> targets;
    for (const auto& o : jc.observations) targets.insert(o.target);
    CHECK(jc.observations.size() == 14);
    CHECK(targets.size() == 14);
    CHECK(*targets.begin() == 0);
    CHECK(*targets.rbegin() == 13);
    CHECK(jc.ended);
    fs::remove(path);
  }
}

TEST_CASE("an AE that never lights pauses with what to do", "[collect][engine][sim]") {
  sim::SimConfig cfg = seededSimConfig(5);
  // 1 count on the mid-plane, threshold 5: reaching it takes a 4-sigma counting fluctuation.
  cfg.ae.tc_max = 1.0;
  sim::World world(cfg);
  const fs::path path = scratch("dark.jsonl");
  const CollectOptions opt = optionsFor(world, "paper");
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "paper", {});
  const Eigen::Vector3d start = world.robot().truePose().translation();
  Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
              journal);
  const CollectReport rep = c.run();
  INFO(rep.message);
  CHECK(rep.status == Status::NotFound);
  CHECK(rep.message.find("not found within 40.0 mm") != std::string::npos);
  CHECK(rep.what_to_do.find("resume") != std::string::npos);
  // The search stopped at its limit (plus the arm's 0.1 mm repeatability).
  CHECK((world.robot().truePose().translation() - start).norm() <= 40.0 + 0.1 + 1e-6);
  const JournalContents jc = readJournal(path);
  CHECK(jc.observations.empty());
  CHECK_FALSE(jc.origin.has_value());
  fs::remove(path);
}

TEST_CASE("a probe configured with another element count pauses before anything is recorded",
          "[collect][engine][sim]") {
  // The simulated board counts the world's 128 elements; the run is told the probe has 192
  // over 50 mm (a teach file for another probe). Every AE position would be scaled by
  // 50/38, so the first valid reading must pause the run with the numbers and what to do.
  sim::World world(seededSimConfig(6));
  REQUIRE(world.config().probe.element_count == 128);
  const fs::path path = scratch("probe_mismatch.jsonl");
  CollectOptions opt = optionsFor(world, "fast");
  opt.probe.element_count = 192;
  opt.probe.aperture_mm = 50.0;
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
  Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
              journal);
  const CollectReport rep = c.run();
  INFO(rep.message);
  CHECK(rep.status == Status::ProbeMismatch);
  CHECK(std::string(toString(rep.status)) == "probe mismatch");
  CHECK(rep.message.find("ntotal = 128") != std::string::npos);
  CHECK(rep.message.find("configured with 192") != std::string::npos);
  CHECK(rep.what_to_do.find("aecal teach --elements") != std::string::npos);
  CHECK(rep.recorded == 0);
  const JournalContents jc = readJournal(path);
  CHECK(jc.observations.empty());
  CHECK_FALSE(jc.origin.has_value());
  fs::remove(path);
}

TEST_CASE("a plan outside the workspace is refused before anything is sent",
          "[collect][engine][sim][safety]") {
  // paper: a ceiling 10 mm above O; the 20 mm raise of the first rotation's safe approach
  // breaks it. fast (no raise where the straight path is clear, zero rotations first): a
  // ceiling 3 mm above O; the first target, 5 mm deeper in the image than O's AE (image z
  // points down), lifts the tooltip by about that much.
  for (const auto& [strategy, above_mm] : {std::pair{"paper", 10.0}, std::pair{"fast", 3.0}}) {
    INFO(strategy);
    sim::World world(seededSimConfig(6));
    RecordingRobot arm(world.robot());
    CollectOptions opt = optionsFor(world, strategy);
    opt.safety.box_max_base.z() = world.taught().base_T_tool_O.translation().z() + above_mm;
    const fs::path path = scratch("box.jsonl");
    JournalWriter journal =
        JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, strategy, {});
    Collector c(arm, world.ae(), world.clock(), quickProtocol(), world.teach(), opt, journal);
    const CollectReport rep = c.run();
    CHECK(rep.status == Status::MoveRefused);
    CHECK(rep.message.find("workspace box along base z") != std::string::npos);
    CHECK(c.guardedRobot().refusals() == 1);
    for (const auto& T : arm.sent) CHECK(T.translation().z() <= opt.safety.box_max_base.z());
    fs::remove(path);
  }
}

TEST_CASE("fast approach: every straight move keeps the true AE in front of the probe face",
          "[collect][engine][sim][safety]") {
  // The engine decides with its estimates (taught X, then the online one) and a 5 mm margin;
  // judged with the simulator's true X and P, no move sent may bring the AE closer than the
  // margin less the plan's error (before the online estimate the predicted mid-plane was off
  // by < 3 mm in these runs: the learned gaps show it) to the face plane: 2 mm.
  for (const std::string protocol_name : {"quick", "full"}) {
    INFO(protocol_name);
    sim::World world(seededSimConfig(3));
    RecordingRobot arm(world.robot());
    const CollectOptions opt = optionsFor(world, "fast");
    const Protocol protocol = *namedProtocol(protocol_name);
    const fs::path path = scratch("clear.jsonl");
    JournalWriter journal =
        JournalWriter::create(path, protocol, world.teach(), opt.probe, "fast", {});
    const Eigen::Isometry3d start = world.robot().truePose();
    Collector c(arm, world.ae(), world.clock(), protocol, world.teach(), opt, journal);
    REQUIRE(c.run().status == Status::Completed);
    auto angle = [](const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
      return Eigen::AngleAxisd(a.linear().transpose() * b.linear()).angle();
    };
    int rotating_straight = 0;
    double worst = 1e9;
    for (std::size_t i = 0; i < arm.sent.size(); ++i) {
      const Eigen::Isometry3d& from = i == 0 ? start : arm.sent[i - 1];
      const Eigen::Isometry3d& to = arm.sent[i];
      const PathClearance cl =
          straightPathClearance(from, to, world.trueToolTImage(), world.trueAeBase(),
                                Eigen::Vector3d::UnitZ(), 0.5 * opt.probe.aperture_mm);
      worst = std::min(worst, cl.ae_depth_min_mm);
      // A rotating move not followed by a vertical descent (same orientation, straight down)
      // went straight to its goal.
      if (angle(from, to) > 0.1 && i + 1 < arm.sent.size()) {
        const Eigen::Vector3d d = arm.sent[i + 1].translation() - to.translation();
        const bool descent =
            angle(to, arm.sent[i + 1]) < 1e-9 && d.z() < 0 && d.head<2>().norm() < 1e-9 * d.norm();
        if (!descent) ++rotating_straight;
      }
    }
    CHECK(worst >= 2.0);
    CHECK(rotating_straight > 0);  // the straight approach was used for rotations
    fs::remove(path);
  }
}

TEST_CASE("Ctrl-C stops the robot and closes the journal", "[collect][engine][sim]") {
  sim::World world(seededSimConfig(8));
  const CollectOptions opt = optionsFor(world, "fast");
  const fs::path path = scratch("sigint.jsonl");
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
  Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
              journal);
  std::atomic<bool> stop{false};
  const CollectReport rep = c.run(&stop, [&](const Progress& p) {
    if (p.recorded >= 3) stop = true;  // as the SIGINT handler would
  });
  CHECK(rep.status == Status::Interrupted);
  CHECK_FALSE(world.robot().isMoving());
  CHECK(rep.recorded >= 3);
  CHECK_THROWS_AS(journal.writeEnd(0.0), IoError);  // closed
  const JournalContents jc = readJournal(path);
  CHECK(jc.observations.size() == rep.recorded);
  CHECK_FALSE(jc.ended);
  fs::remove(path);
}

TEST_CASE("a protective stop during a sweep pauses the run, and the resumed run sweeps again",
          "[collect][engine][sim][faults]") {
  sim::World world(seededSimConfig(6));
  // The arm starts at O, so the first move is the origin search's sweep through the beam
  // (Robot::startMove); the stop strikes a tenth of the way along it (the sweep heads for the
  // 40 mm limit, the AE's distance from O being unknown, and stops once past the beam).
  sim::Fault stop = sim::Fault::byCount(sim::FaultKind::ProtectiveStop, 0, 1);
  stop.at_fraction = 0.1;
  world.addFault(stop);
  const fs::path path = scratch("sweep_stop.jsonl");
  const CollectOptions opt = optionsFor(world, "fast");
  REQUIRE(opt.search.fast_sweep);
  {
    JournalWriter journal =
        JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
    Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
                journal);
    const CollectReport rep = c.run();
    REQUIRE(rep.status == Status::ProtectiveStop);
    CHECK(rep.recorded == 0);
    CHECK_FALSE(world.robot().isMoving());
    CHECK(world.robot().movesAccepted() == 1);  // the sweep, and nothing after it
  }
  world.clearFaults();
  world.robot().unlockProtectiveStop();
  JournalContents jc = readJournal(path);
  JournalWriter journal = JournalWriter::resume(path, jc);
  Collector c(world.robot(), world.ae(), world.clock(), jc, opt, journal);
  const CollectReport rep = c.run();
  REQUIRE(rep.status == Status::Completed);
  CHECK(rep.recorded == 14);
  // The last search swept: a sweep stops at least 1.5 fitted widths (>= 0.9 mm here) past the
  // peak and records a frame from before that, while stop and go ends within 0.3 mm of the
  // recorded pose.
  const Observation last = c.observations().back();
  CHECK((last.base_T_tool.translation() - world.robot().truePose().translation()).norm() > 0.5);
  fs::remove(path);
}

TEST_CASE("every observation keeps the robot's report: the recorded pose is it moved along image y",
          "[collect][engine][sim]") {
  // docs/collect.md "Search while moving": base_T_tool = reported X T(0, d, 0) X^-1 with the
  // planning X and |d| <= 0.3 mm (onPeak). The online estimate is off so the planning X is the
  // taught one for the whole run (Collector::planningToolTImage()). Both ways of searching:
  // the sweep (the frame's pose) and stop and go (the averaged pose where the probe stopped).
  for (const bool sweep : {true, false}) {
    INFO((sweep ? "sweep" : "stop and go"));
    sim::World world(seededSimConfig(11));
    const fs::path path = scratch(sweep ? "reported_sweep.jsonl" : "reported_stop.jsonl");
    CollectOptions opt = optionsFor(world, "fast");
    opt.online_estimate = false;
    opt.search.fast_sweep = sweep;
    Protocol protocol = quickProtocol();
    protocol.targets.resize(6);
    std::vector<Observation> obs;
    {
      JournalWriter journal =
          JournalWriter::create(path, protocol, world.teach(), opt.probe, "fast", {});
      Collector c(world.robot(), world.ae(), world.clock(), protocol, world.teach(), opt, journal);
      REQUIRE(c.run().status == Status::Completed);
      const Eigen::Isometry3d X = c.planningToolTImage();
      obs = c.observations();
      REQUIRE(obs.size() == 6);
      std::size_t moved = 0;
      for (const Observation& ob : obs) {
        REQUIRE(ob.reported_base_T_tool.has_value());
        // The move in the image frame: X^-1 reported^-1 base_T_tool X = T(0, d, 0). Entries
        // of the poses are at most ~1000 mm; the four products round each entry by a few ulp
        // of that (~1e-13 mm), so 1e-9 mm (and 1e-9 on the rotation) says "exactly, up to
        // double rounding" with a wide margin.
        const Eigen::Isometry3d M =
            X.inverse() * ob.reported_base_T_tool->inverse() * ob.base_T_tool * X;
        const double d = M.translation().y();
        CHECK((M.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() < 1e-9);
        CHECK(std::abs(M.translation().x()) < 1e-9);
        CHECK(std::abs(M.translation().z()) < 1e-9);
        CHECK(std::abs(d) <= 0.3 + 1e-9);
        if (std::abs(d) > 1e-6) ++moved;
      }
      // The fitted peak lies between the search's samples, so most records move: if none did,
      // the comparison above would not tell the two poses apart.
      CHECK(moved >= 1);
    }
    // The journal keeps the report bit for bit (the data set's field after a resume).
    const JournalContents jc = readJournal(path);
    REQUIRE(jc.origin);
    CHECK(jc.origin->observation.reported_base_T_tool.has_value());
    REQUIRE(jc.observations.size() == obs.size());
    for (std::size_t k = 0; k < obs.size(); ++k) {
      REQUIRE(jc.observations[k].observation.reported_base_T_tool.has_value());
      CHECK(jc.observations[k].observation.reported_base_T_tool->matrix() ==
            obs[k].reported_base_T_tool->matrix());
    }
    fs::remove(path);
  }
}
