// Reduced versions of the paper's experiments (examples/paper/paper.hpp) on the simulator,
// asserting what the paper's findings and the simulator's noise model imply. Every bound is
// derived in the comment next to it from the simulator's defaults (docs/simulator.md) or from
// the operator model (ManualOptions); none is read off this program's output.
#include <cmath>

#include <catch2/catch.hpp>

#include "aecal/sim/config.hpp"
#include "aecal_test/predicted_spread.hpp"
#include "paper.hpp"

using namespace aecal;
using namespace aecal::paper;

namespace {

/// Noise floor of norm(RP) with the right X: the RMS 3-D error of one reconstructed point,
/// sqrt(sigma_x^2 + sigma_y^2 + sigma_z^2 + sigma_pose^2) with the simulator's defaults:
///   lateral: ES quantises x to the pitch 38/128 = 0.297 mm, uniform error: 0.297 / sqrt(12);
///   axial: DLY rounded to a sample (1/sqrt(12)) plus 0.5 sample jitter, one sample =
///     1000 x 1482.4 / 40e6 = 0.0371 mm;
///   elevational: the fast search's mid-plane error, at most 0.1 mm on average (the paper's
///     0.1 mm accuracy claim, which docs/benchmarks.md "Collection" shows it meets);
///   pose: 0.03 mm per axis reported-pose noise, averaged over 8 samples, and 0.01 deg per axis
///     at a ~130 mm lever (tooltip to AE), also averaged: sqrt(3) x ~0.025 / sqrt(8).
double noiseFloorMm() {
  const double pitch = 38.0 / 128.0;
  const double sample_mm = 1000.0 * 1482.4 / 40e6;
  const double lateral = pitch / std::sqrt(12.0);
  const double axial = sample_mm * std::sqrt(1.0 / 12.0 + 0.25);
  const double elevational = 0.1;
  const double pose = std::sqrt(3.0) * 0.025 / std::sqrt(8.0);
  return std::sqrt(lateral * lateral + axial * axial + elevational * elevational + pose * pose);
}

}  // namespace

TEST_CASE("protocols and options of the experiments", "[paper]") {
  CHECK(evaluationProtocol(20).targets.size() == 20);
  CHECK(evaluationProtocol(40).targets.size() == 40);
  CHECK(calibrationProtocol50().targets.size() == 50);
  CHECK_THROWS_AS(evaluationProtocol(7), InvalidArgument);
  ManualOptions m;
  m.bright_fraction = 0;
  CHECK_THROWS_AS(m.validate(), InvalidArgument);
  m = ManualOptions{};
  m.z_min_mm = 40;
  CHECK_THROWS_AS(m.validate(), InvalidArgument);
}

TEST_CASE("Experiment I (reduced): a remount shows in the cross-evaluation", "[paper][exp1]") {
  Exp1Options o;
  o.seed = 3;
  o.calibration = fullProtocol();  // 40 instead of 50 calibration points: faster, same finding
  const Exp1Result r = runExperiment1(o);
  REQUIRE(r.completed);
  INFO("table " << r.table << "\nremount " << r.remount_mm << " mm, " << r.remount_deg << " deg");
  // Precondition of the paper's finding: the remount is larger than the noise. The simulator
  // draws |t| uniform in [remount_min_mm, remount_max_mm] and a remount_deg rotation.
  const sim::HolderConfig holder;
  CHECK(r.remount_mm >= holder.remount_min_mm - 1e-9);
  CHECK(r.remount_mm <= holder.remount_max_mm + 1e-9);
  CHECK(r.remount_deg == Approx(holder.remount_deg).epsilon(1e-6));
  // With the right X, norm(RP) is the per-point noise (noiseFloorMm(), ~0.14 mm); twice that
  // covers the sampling spread of a standard deviation from 20 points (relative sd
  // 1/sqrt(2 x 19) = 16 %) many times over.
  const double floor_mm = noiseFloorMm();
  CHECK(r.table(0, 0) < 2.0 * floor_mm);
  CHECK(r.table(1, 1) < 2.0 * floor_mm);
  // The paper's Table 1 finding: each calibration fits its own case's evaluation points better.
  // A wrong X by >= 1 mm and 1 deg moves points seen from poses tilted by +-20 deg by different
  // amounts (a 1 deg error alone displaces a point 14-34 mm deep by 0.24-0.6 mm), well above
  // the floor.
  CHECK(r.table(0, 0) < r.table(0, 1));
  CHECK(r.table(1, 1) < r.table(1, 0));
}

TEST_CASE("Experiment II (reduced): automatic beats the by-eye operator", "[paper][exp2]") {
  Exp2Options o;
  o.seed = 5;
  const Exp2Result r = runExperiment2(o);
  REQUIRE(r.completed);
  CHECK(r.automatic.points == 40);
  CHECK(r.manual.points == 40);
  CHECK(r.evaluation_points == 80);
  INFO("RP auto " << r.automatic.rp_norm_mm << " manual " << r.manual.rp_norm_mm
                  << "; mid-plane auto " << r.automatic.midplane_error_mm << " manual "
                  << r.manual.midplane_error_mm << "; corner error auto "
                  << r.automatic.corner_error_mm << " manual " << r.manual.corner_error_mm);
  // The by-eye rule stops at the first 0.5 mm jog with TC >= 50 % of the peak. With the beam
  // sigma(z) = 0.6 + 0.05 |z - 20| mm >= 0.6 mm, TC at |y| = 0.5 mm is >= 120 x
  // exp(-0.5^2 / (2 x 0.6^2)) = 85 counts on axis, so the operator stops 0.5 mm or more from the
  // plane unless the AE is dimmed by the tilt; less the arm's 0.1 mm repeatability, the mean
  // is above 0.4 mm. The automatic search's mean is at most 0.1 mm (the paper's claim, met on
  // the simulator: docs/benchmarks.md).
  const ManualOptions manual;
  CHECK(r.manual.midplane_error_mm > 0.4);
  CHECK(r.automatic.midplane_error_mm < 0.1);
  // Data further from the mid-plane give a worse X (against the truth)...
  CHECK(r.automatic.corner_error_mm < r.manual.corner_error_mm);
  // ...and, on the same 80 evaluation points (a paired comparison: their own noise is common
  // to both), a larger spread of the reconstructed points.
  CHECK(r.automatic.rp_norm_mm <= r.manual.rp_norm_mm);
  // Time: the operator spends operator_pose_s per pose on top of the arm's motion, so 40 poses
  // take at least 40 x operator_pose_s; the engine has no such term.
  CHECK(r.manual.sim_time_s >= 40 * manual.operator_pose_s);
  CHECK(r.automatic.sim_time_s < r.manual.sim_time_s);
}

TEST_CASE("Experiment III (reduced): repeatability of short calibrations", "[paper][exp3]") {
  Exp3Options o;
  o.seed = 7;
  o.collections = 5;
  const Exp3Result r = runExperiment3(o);
  REQUIRE(r.completed);
  REQUIRE(r.rows.size() == (kHaveAdaptive ? 9u : 6u));
  auto row = [&](const std::string& collection, Exp3Solver solver) {
    for (const Exp3Row& x : r.rows) {
      if (x.collection == collection && x.solver == solver) return x;
    }
    FAIL("no row " << collection << " / " << toString(solver));
    return Exp3Row{};
  };
  const Exp3Row pipeline = row("automatic", Exp3Solver::Pipeline);
  const Exp3Row gd_identity = row("automatic", Exp3Solver::GdFromIdentity);
  const Exp3Row manual_pipeline = row("manual", Exp3Solver::Pipeline);
  INFO("pipeline " << pipeline.repeatability_mm.transpose() << "; GD from I "
                   << gd_identity.repeatability_mm.transpose() << " reached " << gd_identity.reached
                   << "; manual pipeline " << manual_pipeline.repeatability_mm.transpose());
  // The default pipeline needs no initial guess (closed form first): every automatic run
  // reaches X_true. (Not required of the manual runs: ~11 points in 15 min, each 0.5-1 mm off
  // the mid-plane, can miss by more than kReachedCornerErrorMm.)
  CHECK(pipeline.reached == o.collections);
  // The repeatability of the pipeline is well under the paper's best, 0.80 mm at the worst
  // corner...
  CHECK(pipeline.repeatability_mm.maxCoeff() < 0.80);
  // ...and within the sampling spread of what the noise model predicts. The design: one more
  // quick collection in the first world. The spread of the pipeline's estimator (weighted
  // with its default sigmas) under the simulator's noise, to first order
  // (aecal_test/predicted_spread.hpp), with per-axis image noise [mm, 1 sigma]:
  //   pose (reported, one sample): 0.03 per axis and 0.01 deg over <= 140 mm (tooltip to the
  //     AE) = 0.024, together 0.038 (conservative if the engine averages samples);
  //   lateral: sqrt((pitch / sqrt 12)^2 + pose^2) = sqrt(0.0857^2 + 0.038^2) = 0.094;
  //   axial: sqrt((sample sqrt(1/12 + 1/4))^2 + pose^2) = sqrt(0.0214^2 + 0.038^2) = 0.044;
  //   elevational: sqrt(rms(|y|)^2 + pose^2), |y| the run's true mid-plane errors.
  // The repeatability of K runs is a sample sd (norm over 3 axes): its relative sd is at most
  // 1/sqrt(2 (K - 1)) (one axis dominating), 0.35 for K = 5; 3 sd above the prediction is
  // 2.06 x. The five worlds' designs differ a little from this one (their own teach-in).
  {
    sim::SimConfig cfg;
    cfg.seed = o.seed;
    sim::World world(cfg);
    const CollectionRun design = collectAutomatic(world, quickProtocol());
    REQUIRE(design.completed);
    double ss = 0;
    for (double y : design.midplane_error_mm) ss += y * y;
    const double rms_y = std::sqrt(ss / static_cast<double>(design.midplane_error_mm.size()));
    const double pose = std::hypot(0.03, 0.01 * M_PI / 180.0 * 140.0);
    const double pitch = 38.0 / 128.0, sample_mm = 1000.0 * 1482.4 / 40e6;
    const Eigen::Vector3d noise(std::hypot(pitch / std::sqrt(12.0), pose), std::hypot(rms_y, pose),
                                std::hypot(sample_mm * std::sqrt(1.0 / 12.0 + 0.25), pose));
    const Eigen::Vector4d predicted = test::predictedCornerSigmaMm(
        design.observations, world.trueToolTImage(), pipelineOptions(0).refine.sigma.vector(),
        noise, ProbeGeometry{});
    const double k_spread = 1.0 + 3.0 / std::sqrt(2.0 * (o.collections - 1));
    INFO("predicted corner sigma " << predicted.transpose() << " (rms |y| " << rms_y << ")");
    for (int k = 0; k < 4; ++k) CHECK(pipeline.repeatability_mm[k] < k_spread * predicted[k]);
  }
  // GD from X0 = I starts 135 deg from X_true (the simulator's holder): within its default
  // iterations it does not get there, so it is worse than the pipeline both against the truth
  // and in the scatter of its X over the runs.
  CHECK(gd_identity.reached < o.collections);
  CHECK(gd_identity.mean_corner_error_mm > pipeline.mean_corner_error_mm);
  CHECK(gd_identity.repeatability_mm.maxCoeff() > pipeline.repeatability_mm.maxCoeff());
  // The operator's points are further from the mid-plane (Experiment II), so its calibrations
  // scatter more.
  CHECK(manual_pipeline.repeatability_mm.maxCoeff() > pipeline.repeatability_mm.maxCoeff());
  if (kHaveAdaptive) {
    // The adaptive protocol (issue #8) also starts from the closed form; its target is a
    // largest corner sigma at or below the paper's best automatic repeatability, 0.80 mm.
    const Exp3Row adaptive = row("adaptive", Exp3Solver::Pipeline);
    INFO("adaptive " << adaptive.repeatability_mm.transpose());
    CHECK(adaptive.reached == o.collections);
    CHECK(adaptive.repeatability_mm.maxCoeff() < 0.80);
  }
}
