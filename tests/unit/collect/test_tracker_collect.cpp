// The tracked marker in the engine (docs/collect.md "Tracked marker"): pose averaging on SO(3),
// the stillness test on the tracker stream, a whole simulated collection whose observations
// carry the marker pose (checked against the simulator's frames with tolerances from its noise
// model), the journal and resume keeping it, the progress naming the tool and rate, and the
// pauses when the marker leaves the view or does not hold still.
#include <chrono>
#include <cmath>
#include <functional>
#include <vector>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/collect/tracker.hpp"
#include "aecal/core/se3.hpp"
#include "aecal/sim/world.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
using namespace aecal::collect;
using aecal::test::optionsFor;
using std::chrono::milliseconds;

namespace {

constexpr double kDeg = M_PI / 180.0;

Eigen::Isometry3d pose(const Eigen::Vector3d& t, const Eigen::Vector3d& w) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = so3::exp(w);
  T.translation() = t;
  return T;
}

/// A Tracker that forwards to another and adds a drift of `speed` mm/s along x (a loose marker
/// sliding, a tracker stand creeping).
class DriftingTracker final : public Tracker {
 public:
  DriftingTracker(Tracker& t, double speed) : t_(t), speed_(speed) {}
  TrackerSample read(milliseconds timeout) override {
    TrackerSample s = t_.read(timeout);
    s.tracker_T_marker.translation().x() += speed_ * s.t_s;
    return s;
  }
  std::string toolName() const override { return t_.toolName(); }
  double rateHz() const override { return t_.rateHz(); }
  std::string name() const override { return "drifting " + t_.name(); }

 private:
  Tracker& t_;
  double speed_;
};

struct Run {
  CollectReport report;
  std::vector<Observation> observations;
  std::vector<Progress> progress;
};

Run runCollect(sim::World& world, Tracker* tracker, const std::filesystem::path& path,
            const std::function<void(const Progress&)>& on_progress = {}) {
  const CollectOptions opt = optionsFor(world);
  JournalWriter journal =
      JournalWriter::create(path, quickProtocol(), world.teach(), opt.probe, "fast", {});
  Collector c(world.robot(), world.ae(), world.clock(), quickProtocol(), world.teach(), opt,
              journal, tracker);
  Run run;
  run.report = c.run(nullptr, [&](const Progress& p) {
    run.progress.push_back(p);
    if (on_progress) on_progress(p);
  });
  run.observations = c.observations();
  return run;
}

}  // namespace

TEST_CASE("averagePoses: the Karcher mean of symmetric rotations and their RMS angle",
          "[collect][tracker]") {
  const Eigen::Isometry3d centre = pose({10, -20, 300}, {0.3, -1.1, 2.0});
  const double a = 0.5 * kDeg;
  std::vector<Eigen::Isometry3d> poses;
  // Pairs exp(+-a e_k) about the centre (right-multiplied), translations +-d along k: the
  // mean is the centre exactly, the RMS angle a and the RMS distance d (each pose is a or d
  // from it).
  const double d = 0.2;
  for (int k = 0; k < 3; ++k)
    for (double sign : {1.0, -1.0}) {
      Eigen::Isometry3d p =
          centre * pose(Eigen::Vector3d::Zero(), sign * a * Eigen::Vector3d::Unit(k));
      p.translation() += sign * d * Eigen::Vector3d::Unit(k);
      poses.push_back(p);
    }
  const PoseAverage avg = averagePoses(poses);
  CHECK((avg.mean.linear() - centre.linear()).norm() < 1e-12);
  CHECK((avg.mean.translation() - centre.translation()).norm() < 1e-12);
  CHECK(avg.rms_deg == Approx(0.5).epsilon(1e-9));
  CHECK(avg.rms_mm == Approx(d).epsilon(1e-9));
  // One pose: itself, no spread.
  const PoseAverage one = averagePoses({centre});
  CHECK(one.mean.matrix().isApprox(centre.matrix(), 1e-14));
  CHECK(one.rms_mm == 0.0);
  CHECK_THROWS_AS(averagePoses({}), InvalidArgument);
}

TEST_CASE("recordStillPose: a still marker averages, a moving one fails the stillness test",
          "[collect][tracker]") {
  sim::SimConfig cfg;
  cfg.tracker.accuracy_mm = 0.0;  // the jitter alone: the mean's error is jitter / sqrt(n)
  cfg.tracker.accuracy_deg = 0.0;
  sim::World world(cfg);
  const TrackerRecordOptions opt;
  const StillPoseRecord rec = recordStillPose(world.tracker(), opt);
  REQUIRE(rec.still);
  CHECK(rec.windows == 1);
  CHECK(world.tracker().framesRead() == static_cast<std::uint64_t>(opt.samples + 1));
  // Per axis the mean of n frames has sigma jitter / sqrt(n); 5 sigma.
  const double sigma_t = cfg.tracker.jitter_mm / std::sqrt(opt.samples);
  const Eigen::Vector3d err =
      rec.pose.mean.translation() - world.tracker().truePose().translation();
  CHECK(err.cwiseAbs().maxCoeff() < 5.0 * sigma_t);
  const Eigen::Vector3d err_r = so3::log(
      Eigen::Matrix3d(world.tracker().truePose().linear().transpose() * rec.pose.mean.linear()));
  CHECK(err_r.cwiseAbs().maxCoeff() < 5.0 * cfg.tracker.jitter_deg * kDeg / std::sqrt(opt.samples));
  // The still spread is the jitter's RMS, sqrt(3) jitter (3D) times sqrt((n-1)/n); well
  // inside the bound.
  CHECK(rec.pose.rms_mm < opt.still_rms_mm);

  // The arm moving at 10 mm/s: a window of 20 frames at 60 Hz spans 0.32 s, a spread of
  // 10 * 0.32 / sqrt(12) = 0.92 mm RMS > 0.3 mm: never still.
  Eigen::Isometry3d goal = world.robot().truePose();
  goal.translation().y() += 150.0;
  MoveLimits slow = world.robot().defaultLimits();
  slow.speed_mm_per_s = 10.0;
  world.robot().startMove(goal, slow);
  const StillPoseRecord moving = recordStillPose(world.tracker(), opt);
  CHECK_FALSE(moving.still);
  CHECK(moving.windows == opt.attempts);
  CHECK(moving.pose.rms_mm > 0.8);
  TrackerRecordOptions bad;
  bad.samples = 1;
  CHECK_THROWS_WITH(recordStillPose(world.tracker(), bad), Catch::Contains("samples"));
}

TEST_CASE("a simulated collection records the marker pose with every observation",
          "[collect][tracker][sim]") {
  aecal::test::ScratchDir dir("tracker_collect");
  sim::World world(aecal::test::seededSimConfig(5));
  const Run run = runCollect(world, &world.tracker(), dir / "run.jsonl");
  REQUIRE(run.report.status == Status::Completed);
  REQUIRE(run.observations.size() == quickProtocol().targets.size());
  // Each marker pose against the one the simulator's frames give at the recorded tooltip pose:
  // base_T_tracker^-1 base_T_tool tool_T_marker. The difference is the tracker's accuracy error
  // of that still pose (per axis 0.144 mm, 0.165 deg) plus the window's mean jitter and the
  // robot's averaged report noise (both below 0.02 mm); per axis and observation a normal draw
  // of sigma ~ sqrt(acc^2 + jit^2 / 20). Each below 5 sigma; their RMS over 14 x 3 draws
  // within 4 standard errors (1 / sqrt(2 (42 - 1)) relative) of sigma.
  const sim::TrackerConfig& t = world.config().tracker;
  const double sigma_t = std::hypot(t.accuracy_mm, t.jitter_mm / std::sqrt(20.0));
  const double sigma_r = std::hypot(t.accuracy_deg, t.jitter_deg / std::sqrt(20.0)) * kDeg;
  double ss_t = 0, ss_r = 0;
  int draws = 0;
  for (const Observation& ob : run.observations) {
    REQUIRE(ob.tracker_T_marker.has_value());
    // Recorded at rest where the arm stands: the robot's report is the recorded pose itself
    // (docs/collect.md "Search while moving").
    REQUIRE(ob.reported_base_T_tool.has_value());
    CHECK(ob.reported_base_T_tool->matrix() == ob.base_T_tool.matrix());
    const Eigen::Isometry3d want =
        world.trueBaseTTracker().inverse() * ob.base_T_tool * world.trueToolTMarker();
    const Eigen::Vector3d dt = ob.tracker_T_marker->translation() - want.translation();
    const Eigen::Vector3d dr =
        so3::log(Eigen::Matrix3d(want.linear().transpose() * ob.tracker_T_marker->linear()));
    CHECK(dt.cwiseAbs().maxCoeff() < 5.0 * sigma_t);
    CHECK(dr.cwiseAbs().maxCoeff() < 5.0 * sigma_r);
    ss_t += dt.squaredNorm();
    ss_r += dr.squaredNorm();
    draws += 3;
  }
  const double rel = 4.0 / std::sqrt(2.0 * (draws - 1));
  CHECK(std::sqrt(ss_t / draws) == Approx(sigma_t).epsilon(rel));
  CHECK(std::sqrt(ss_r / draws) == Approx(sigma_r).epsilon(rel));
  // The progress names the tool and its rate once frames have come.
  bool named = false;
  for (const Progress& p : run.progress)
    if (p.tracker_tool == "ProbeToTracker" && p.tracker_rate_hz == world.config().tracker.rate_hz)
      named = true;
  CHECK(named);
  // The journal keeps the marker poses bit for bit.
  const JournalContents jc = readJournal(dir / "run.jsonl");
  REQUIRE(jc.observations.size() == run.observations.size());
  for (std::size_t k = 0; k < jc.observations.size(); ++k) {
    REQUIRE(jc.observations[k].observation.tracker_T_marker);
    CHECK(jc.observations[k].observation.tracker_T_marker->matrix() ==
          run.observations[k].tracker_T_marker->matrix());
  }
  REQUIRE(jc.origin);
  CHECK(jc.origin->observation.tracker_T_marker.has_value());
}

TEST_CASE("without a tracker no observation has a marker pose", "[collect][tracker][sim]") {
  aecal::test::ScratchDir dir("tracker_none");
  sim::World world(sim::SimConfig{});
  const Run run = runCollect(world, nullptr, dir / "run.jsonl");
  REQUIRE(run.report.status == Status::Completed);
  for (const Observation& ob : run.observations) CHECK_FALSE(ob.tracker_T_marker);
  for (const Progress& p : run.progress) CHECK(p.tracker_tool.empty());
  CHECK(world.tracker().framesRead() == 0);
}

TEST_CASE("a marker out of view pauses the run, which resumes with the poses kept",
          "[collect][tracker][sim]") {
  aecal::test::ScratchDir dir("tracker_resume");
  const auto path = dir / "run.jsonl";
  sim::World world(aecal::test::seededSimConfig(8));
  const Run first = runCollect(world, &world.tracker(), path, [&](const Progress& p) {
    if (p.recorded == 4) world.tracker().hide();
  });
  REQUIRE(first.report.status == Status::TrackerLost);
  CHECK_THAT(first.report.message,
             Catch::Contains("sim tracker") && Catch::Contains("ProbeToTracker"));
  CHECK_THAT(first.report.what_to_do, Catch::Contains("view"));
  REQUIRE(first.observations.size() == 4);

  world.tracker().show();
  JournalContents jc = readJournal(path);
  REQUIRE(jc.observations.size() == 4);
  for (std::size_t k = 0; k < 4; ++k)
    CHECK(jc.observations[k].observation.tracker_T_marker->matrix() ==
          first.observations[k].tracker_T_marker->matrix());
  {
    JournalWriter journal = JournalWriter::resume(path, jc);
    Collector c(world.robot(), world.ae(), world.clock(), jc, optionsFor(world), journal,
                &world.tracker());
    const CollectReport rep = c.run();
    CHECK(rep.status == Status::Completed);
    const std::vector<Observation> all = c.observations();
    REQUIRE(all.size() == quickProtocol().targets.size());
    for (const Observation& ob : all) CHECK(ob.tracker_T_marker.has_value());
    CHECK(all[0].tracker_T_marker->matrix() == first.observations[0].tracker_T_marker->matrix());
  }
  jc = readJournal(path);
  CHECK(jc.ended);
}

TEST_CASE("a marker that does not hold still while the arm does pauses the run",
          "[collect][tracker][sim]") {
  aecal::test::ScratchDir dir("tracker_unsteady");
  sim::World world(sim::SimConfig{});
  // 5 mm/s of drift: 5 x 0.32 / sqrt(12) = 0.46 mm RMS per window, above the 0.3 mm bound.
  DriftingTracker drifting(world.tracker(), 5.0);
  const Run run = runCollect(world, &drifting, dir / "run.jsonl");
  REQUIRE(run.report.status == Status::TrackerUnsteady);
  CHECK_THAT(run.report.message,
             Catch::Contains("drifting sim tracker") && Catch::Contains("did not hold still"));
  CHECK(run.observations.empty());  // the origin's marker pose already failed
}
