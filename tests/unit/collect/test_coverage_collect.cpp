// Coverage of the predicted corner sigma on full-protocol collections (issue 13): the
// mid-plane systematic of the TC-peak search is in the covariance (docs/solvers.md "Mid-plane
// systematic"), so the RMS true corner error over the mean predicted sigma is 1 within its
// sampling spread, for both strategies. The judged table on 200 sets is bench_coverage's
// (docs/benchmarks.md "Coverage of the predicted uncertainty").
#include <cmath>
#include <filesystem>
#include <string>

#include <catch2/catch.hpp>

#include "aecal/collect/engine.hpp"
#include "aecal/collect/journal.hpp"
#include "aecal/core/protocol.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/solve/pipeline.hpp"
#include "aecal_test/scratch_dir.hpp"
#include "aecal_test/sim_collect.hpp"

using namespace aecal;
namespace fs = std::filesystem;

namespace {

struct Coverage {
  double ratio = 0;
  int systematic = 0;  ///< solves whose noise model names the mid-plane systematic
};

/// The data set of one collection of `protocol` on `world` with `strategy`.
Dataset collected(sim::World& world, const std::string& strategy, const Protocol& protocol) {
  const collect::CollectOptions opt = test::optionsFor(world, strategy);
  // The journal fsyncs every line: on tmpfs (/dev/shm) that costs nothing.
  const std::string name =
      "aecal_coverage_" + protocol.name + strategy + std::to_string(world.config().seed) + ".jsonl";
  const fs::path journal = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") / name
                                                        : test::scratchFile("coverage", name);
  fs::remove(journal);
  Dataset d;
  {
    collect::JournalWriter w =
        collect::JournalWriter::create(journal, protocol, world.teach(), opt.probe, strategy, {});
    collect::Collector col(world.robot(), world.ae(), world.clock(), protocol, world.teach(), opt,
                           w);
    REQUIRE(col.run(nullptr, nullptr).status == collect::Status::Completed);
    d.observations = col.observations();
  }
  fs::remove(journal);
  d.probe = opt.probe;
  return d;
}

sim::World seededWorld(int seed) {
  sim::SimConfig cfg;
  cfg.seed = static_cast<std::uint64_t>(seed);
  return sim::World(cfg);
}

Coverage fullCollectionCoverage(const std::string& strategy, int sets) {
  double ss = 0, sum_sigma = 0;
  Coverage c;
  for (int seed = 1; seed <= sets; ++seed) {
    sim::World world = seededWorld(seed);
    const Dataset d = collected(world, strategy, fullProtocol());
    const CalibrationResult r = calibrate(d);
    REQUIRE(r.summary.converged);
    REQUIRE(r.corner_sigma_mm);
    REQUIRE(r.noise_model);
    if (r.noise_model->reason.find("mid-plane systematic") != std::string::npos) ++c.systematic;
    const Eigen::Isometry3d X_true = world.groundTruth().tool_T_image;
    const auto corners = d.probe.corners();
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d& ck = corners[static_cast<std::size_t>(k)];
      ss += (r.tool_T_image * ck - X_true * ck).squaredNorm();
      sum_sigma += (*r.corner_sigma_mm)[k];
    }
  }
  c.ratio = std::sqrt(ss / (4.0 * sets)) / (sum_sigma / (4.0 * sets));
  return c;
}

}  // namespace

TEST_CASE("coverage on full simulated collections: the mid-plane systematic is in the sigma",
          "[collect][coverage]") {
  // Sampling spread of the ratio over K collections, as in the solve's coverage test
  // (test_noise_model.cpp): per collection the squared corner error is sigma_c^2 times a
  // chi-square with d >= 1 dof over d (1 when one direction dominates, the worst case), so
  // the RMS over K has relative sd <= sqrt(1 / (2K)): 7.1 % at K = 100, and 3 sd = 21 % is the
  // tolerance. Before the systematic entered the covariance the ratios were 1.62 (fast) and
  // 1.84 (paper) on 200 sets, far outside it. A collection costs ~0.01 CPU-s (the wall time is
  // the journal's fsync).
  const int K = 100;
  const double tol = 3.0 * std::sqrt(1.0 / (2.0 * K));
  for (const std::string strategy : {"fast", "paper"}) {
    INFO("strategy " << strategy);
    const Coverage c = fullCollectionCoverage(strategy, K);
    CHECK(c.systematic == K);  // every collection recorded its TC profiles
    CHECK(c.ratio == Approx(1.0).margin(tol));
  }
}

TEST_CASE("quick simulated collections: the directivity's tilted observations are not outliers",
          "[collect][outliers]") {
  // The outlier test comes before the directivity correction: a quick collection's 4
  // observations tilted 30 deg about image x sit 0.05-0.09 mm off the plane, its 10 others within
  // ~0.01 mm after the closed form, so the per-axis robust (median-based) elevational sigma is
  // ~0.008 mm. World seed 1 had 4 residuals at 6-9 such sigmas, and RANSAC then rejected 8 of its
  // 14 good observations. The outlier test allows each observation its expected directivity shift
  // (noise_model.hpp uncorrectedDirectivityShiftMm). On clean data the trigger fires with
  // probability alpha = 1e-3 per set: over 100 sets P(Bin(100, 1e-3) >= 2) = 0.5 %, so at most 1
  // run, and a run rejects only what stood out (the trigger at n = 14 needs 1-2 residuals beyond ~6
  // sigma): at most 2 rejected in all. ~1 CPU-s.
  int runs = 0, rejected = 0;
  for (int seed = 1; seed <= 100; ++seed) {
    sim::World world = seededWorld(seed);
    const CalibrationResult r = calibrate(collected(world, "fast", quickProtocol()));
    INFO("seed " << seed << ": " << r.summary.message);
    REQUIRE(r.summary.converged);
    for (const SolverSummary& st : r.stages) runs += st.solver == "ransac" ? 1 : 0;
    rejected += static_cast<int>(r.rejected.size());
  }
  CHECK(runs <= 1);
  CHECK(rejected <= 2);
}
