// The experiments' drivers: Experiment I (experiment1.hpp), two cases around a remount,
// cross-evaluated; Experiment II (experiment2.hpp), automatic and manual collections in one
// world; Experiment III (experiment3.hpp), short collections in ten worlds, every solver.
#include "experiment1.hpp"
#include "experiment2.hpp"
#include "experiment3.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <fmt/format.h>
#include <Eigen/Geometry>

#include "aecal/core/error.hpp"
#include "aecal/core/gradient_descent.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/sim/config.hpp"
#include "aecal/sim/world.hpp"
#include "aecal/solve/pipeline.hpp"

namespace aecal::paper {

Exp1Result runExperiment1(const Exp1Options& options) {
  sim::World world(worldConfig(options.seed));
  std::mt19937_64 seg_rng = segmentationRng(options.seed);
  Exp1Result r;
  const double t0 = world.nowS();
  std::vector<CalibrationResult> calibrations;
  std::vector<std::vector<Observation>> evaluations;
  std::vector<Eigen::Isometry3d> truths;
  const ProbeGeometry probe = world.localisingProbe();
  for (int c = 0; c < 2; ++c) {
    if (c == 1) world.remount();
    truths.push_back(world.trueToolTImage());
    CollectionRun cal = collectAutomatic(world, options.calibration);
    CollectionRun ev =
        cal.completed ? collectAutomatic(world, options.evaluation) : CollectionRun{};
    if (!cal.completed || !ev.completed) {
      r.status = fmt::format("case {}: {}", c + 1, cal.completed ? ev.status : cal.status);
      return r;
    }
    addSegmentationNoise(cal.observations, options.segmentation_noise_mm, seg_rng);
    addSegmentationNoise(ev.observations, options.segmentation_noise_mm, seg_rng);
    calibrations.push_back(calibrate(asDataset(cal.observations, probe),
                                     pipelineOptions(options.segmentation_noise_mm)));
    if (!calibrations.back().summary.usable()) {
      r.status = fmt::format("case {}: calibration not usable: {}", c + 1,
                             calibrations.back().summary.message);
      return r;
    }
    r.corner_error_mm[c] =
        meanCornerErrorMm(calibrations.back().tool_T_image, truths.back(), probe);
    evaluations.push_back(std::move(ev.observations));
  }
  r.table = crossEvaluationMm(calibrations, evaluations);
  const Eigen::Isometry3d delta = truths[0].inverse() * truths[1];
  r.remount_mm = delta.translation().norm();
  r.remount_deg = Eigen::AngleAxisd(delta.linear()).angle() * 180.0 / M_PI;
  r.sim_time_s = world.nowS() - t0;
  r.completed = true;
  r.status = "completed";
  return r;
}

Exp2Result runExperiment2(const Exp2Options& options) {
  sim::World world(worldConfig(options.seed));
  std::mt19937_64 seg_rng = segmentationRng(options.seed);
  const ProbeGeometry probe = world.localisingProbe();
  Exp2Result r;
  CollectionRun a = collectAutomatic(world, options.automatic);
  if (!a.completed) {
    r.status = "automatic collection: " + a.status;
    return r;
  }
  CollectionRun m = collectManual(world, options.manual);
  if (!m.completed) {
    r.status = "manual collection: " + m.status;
    return r;
  }
  EvaluationSet ev = collectEvaluationSet(world, options.manual);
  if (!ev.completed) {
    r.status = ev.status;
    return r;
  }
  addSegmentationNoise(a.observations, options.segmentation_noise_mm, seg_rng);
  addSegmentationNoise(m.observations, options.segmentation_noise_mm, seg_rng);
  addSegmentationNoise(ev.observations, options.segmentation_noise_mm, seg_rng);
  auto side = [&](const CollectionRun& run, Exp2Side& s) {
    const CalibrationResult cal = calibrate(asDataset(run.observations, probe),
                                            pipelineOptions(options.segmentation_noise_mm));
    if (!cal.summary.usable()) return false;
    s.points = run.observations.size();
    s.rp_mm = reconstructionPrecisionMm(ev.observations, cal);
    s.rp_norm_mm = s.rp_mm.norm();
    s.sim_time_s = run.sim_time_s;
    s.corner_error_mm = meanCornerErrorMm(cal.tool_T_image, world.trueToolTImage(), probe);
    s.midplane_error_mm = mean(run.midplane_error_mm);
    return true;
  };
  if (!side(a, r.automatic) || !side(m, r.manual)) {
    r.status = "a calibration was not usable";
    return r;
  }
  r.evaluation_points = ev.observations.size();
  r.completed = true;
  r.status = "completed";
  return r;
}

const char* toString(Exp3Solver s) {
  switch (s) {
    case Exp3Solver::GdFromIdentity:
      return "GD, X0 = I";
    case Exp3Solver::GdFromNearGuess:
      return "GD, X0 = X1";
    case Exp3Solver::Pipeline:
      return "default pipeline";
  }
  return "?";
}

Eigen::Isometry3d solveExp3(const std::vector<Observation>& observations,
                            const ProbeGeometry& probe, Exp3Solver solver,
                            const Eigen::Isometry3d& near_guess, double segmentation_noise_mm) {
  switch (solver) {
    case Exp3Solver::GdFromIdentity:
      return solveGradientDescent(observations, Eigen::Isometry3d::Identity()).tool_T_image;
    case Exp3Solver::GdFromNearGuess:
      return solveGradientDescent(observations, near_guess).tool_T_image;
    case Exp3Solver::Pipeline:
      return calibrate(asDataset(observations, probe), pipelineOptions(segmentation_noise_mm))
          .tool_T_image;
  }
  return Eigen::Isometry3d::Identity();
}

Exp3Result runExperiment3(const Exp3Options& options) {
  Exp3Result r;
  if (options.collections < 2) {
    throw InvalidArgument(fmt::format(
        "experiment III: {} collections; repeatability needs at least 2", options.collections));
  }
  std::vector<Observation> eval;
  {
    sim::World world(worldConfig(options.seed + static_cast<std::uint64_t>(options.collections)));
    EvaluationSet ev = collectEvaluationSet(world, options.manual);
    if (!ev.completed) {
      r.status = ev.status;
      return r;
    }
    eval = std::move(ev.observations);
  }
  std::mt19937_64 seg_rng = segmentationRng(options.seed);
  addSegmentationNoise(eval, options.segmentation_noise_mm, seg_rng);
  const Exp3Solver solvers[] = {Exp3Solver::GdFromIdentity, Exp3Solver::GdFromNearGuess,
                                Exp3Solver::Pipeline};
  for (const std::string collection : {"automatic", "manual", "adaptive"}) {
    if (collection == "manual" && !options.with_manual) continue;
    if (collection == "adaptive" && !(kHaveAdaptive && options.with_adaptive)) continue;
    std::vector<std::vector<Eigen::Isometry3d>> X(3);
    std::vector<std::vector<double>> rp(3), err(3);
    std::vector<int> reached(3, 0);
    std::vector<double> points, times;
    ProbeGeometry probe;
    for (int k = 0; k < options.collections; ++k) {
      sim::World world(worldConfig(options.seed + static_cast<std::uint64_t>(k)));
      probe = world.localisingProbe();
      CollectionRun run;
      if (collection == "automatic") {
        run = collectAutomatic(world, options.automatic);
      } else if (collection == "manual") {
        run = collectManual(world, options.manual);
      } else {
        run = collectAdaptive(world);
      }
      if (!run.completed) {
        r.status = fmt::format("{} collection {}: {}", collection, k + 1, run.status);
        return r;
      }
      addSegmentationNoise(run.observations, options.segmentation_noise_mm, seg_rng);
      points.push_back(static_cast<double>(run.observations.size()));
      times.push_back(run.sim_time_s);
      for (int s = 0; s < 3; ++s) {
        const Eigen::Isometry3d Xk = solveExp3(run.observations, probe, solvers[s],
                                               nearGuess(world), options.segmentation_noise_mm);
        CalibrationResult asResult;
        asResult.tool_T_image = Xk;
        X[static_cast<std::size_t>(s)].push_back(Xk);
        rp[static_cast<std::size_t>(s)].push_back(reconstructionPrecisionNormMm(eval, asResult));
        const double e = meanCornerErrorMm(Xk, world.trueToolTImage(), probe);
        err[static_cast<std::size_t>(s)].push_back(e);
        if (std::getenv("AECAL_BENCH_VERBOSE"))
          fmt::print(stderr, "{} {} seed {}: mean corner error {:.3f} mm, {} points\n",
                     collection, toString(solvers[s]),
                     options.seed + static_cast<std::uint64_t>(k), e, run.observations.size());
        if (e < kReachedCornerErrorMm) ++reached[static_cast<std::size_t>(s)];
      }
    }
    for (std::size_t s = 0; s < 3; ++s) {
      Exp3Row row;
      row.collection = collection;
      row.solver = solvers[s];
      row.repeatability_mm = cornerRepeatabilityMm(X[s], probe);
      row.reached = reached[s];
      row.runs = options.collections;
      row.median_rp_mm = median(rp[s]);
      row.mean_corner_error_mm = mean(err[s]);
      r.rows.push_back(row);
    }
    if (collection == "automatic") {
      r.mean_points_automatic = mean(points);
      r.mean_time_automatic_s = mean(times);
    } else if (collection == "manual") {
      r.mean_points_manual = mean(points);
      r.mean_time_manual_s = mean(times);
    } else {
      r.mean_points_adaptive = mean(points);
      r.mean_time_adaptive_s = mean(times);
    }
  }
  r.completed = true;
  r.status = "completed";
  return r;
}

}  // namespace aecal::paper
