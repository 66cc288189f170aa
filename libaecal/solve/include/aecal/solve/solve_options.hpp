#pragma once
/// \file
/// The options of `aecal solve`, by the names the CLI and the Python module use (docs/cli.md,
/// docs/python.md), and the one place they become PipelineOptions. Both front ends parse
/// their arguments into SolveOptions and call solveDataset(), so an option means the same
/// thing, with the same error message, from the shell and from Python.

#include <cstdint>
#include <optional>
#include <string>

#include <Eigen/Geometry>

#include "aecal/core/dataset.hpp"
#include "aecal/core/metrics.hpp"
#include "aecal/core/result.hpp"
#include "aecal/core/uncertainty.hpp"
#include "aecal/solve/pipeline.hpp"

namespace aecal {

/// `aecal solve`'s options (its --help and docs/cli.md explain each one).
struct SolveOptions {
  std::string solver = "auto";       ///< auto | closed-form | gd | refine (ceres: 0.1's refine)
  std::string engine = "dense-lm";   ///< --engine of the refinement: dense-lm | ceres
  bool scale = false;                ///< --scale
  std::string robust = "none";       ///< none | huber | cauchy
  double robust_scale = 3.0;         ///< --robust-scale [sigmas]
  std::string frame = "image";       ///< image | base
  std::string outliers = "auto";     ///< auto | ransac | keep
  std::string noise = "auto";        ///< auto | estimated | stated (docs/solvers.md "Noise model")
  /// --directivity: correct (the AE's directivity shift estimated and corrected) | consider
  /// (the data as recorded, the whole shift counted as uncertainty); docs/solvers.md
  /// "Directivity correction".
  std::string directivity = "correct";
  std::optional<NoiseSigmas> sigma;  ///< --sigma; unset: the library default
  /// --init: "identity", "closed-form", or "given" with init_tool_T_image (the CLI reads a
  /// result file's X into it).
  std::string init = "closed-form";
  Eigen::Isometry3d init_tool_T_image = Eigen::Isometry3d::Identity();
  int bootstrap = 0;           ///< --bootstrap N (0: none)
  bool leave_one_out = false;  ///< --leave-one-out
  std::uint64_t seed = 1;      ///< --seed of RANSAC and the bootstrap
  GateCriteria gate;           ///< --max-corner-sigma ... (aecal/core/gate.hpp)
  /// --pose: robot (base_T_tool, the default) | tracker (tracker_T_marker: X in the tracked
  /// marker's frame; aecal/core/pose_source.hpp, docs/collect.md "Tracked marker").
  std::string pose = "robot";
  /// --tracker-sigma [mm], with pose "tracker" only: the tracker's error of a point in the image,
  /// 1-sigma per axis, added in quadrature to every axis of the stated sigmas (withTrackerNoise).
  /// Unset: kDefaultTrackerSigmaMm.
  std::optional<double> tracker_sigma_mm;
};

/// An optical tracker's pose error as it moves a point of the image, 1-sigma per axis [mm]:
/// 0.1-0.25 mm RMS of the marker's position plus its rotation noise (~0.1 deg) over the ~100 mm
/// from the marker to the image (docs/solvers.md "Noise in the marker frame").
inline constexpr double kDefaultTrackerSigmaMm = 0.25;

/// The stated image sigmas of a marker-frame solve: each axis sqrt(s_a^2 + t^2), the AE's
/// localisation noise `image` and the tracker's `tracker_sigma_mm` t, independent.
NoiseSigmas withTrackerNoise(const NoiseSigmas& image, double tracker_sigma_mm);

/// Parses --sigma's "LAT,ELEV,AX" [mm]; InvalidArgument naming the bad item otherwise.
NoiseSigmas parseNoiseSigmas(const std::string& text);

/// The PipelineOptions `options` stand for. Throws InvalidArgument naming the option, the bad
/// value and the valid ones (e.g. "--robust 'hubr': not one of none, huber, cauchy").
PipelineOptions toPipelineOptions(const SolveOptions& options);

/// What `aecal solve` computes: the calibration and, when asked and the solve converged, the
/// resampled corner spreads, and the errors against ground truth when the data carry it.
struct SolveOutcome {
  CalibrationResult result;
  std::optional<CornerSpread> bootstrap;
  std::optional<CornerSpread> leave_one_out;
  std::optional<TruthErrors> truth_errors;
};

/// calibrate(dataset, toPipelineOptions(options)), then the bootstrap / leave-one-out spreads
/// (bootstrapRefine, leaveOneOutRefine with the options that produced the result) and the
/// truth errors. With pose "tracker" all of it runs on withPoses(dataset, Tracker) and the
/// result says so (CalibrationResult::pose), the stated sigmas with the tracker's noise
/// (withTrackerNoise). Throws as toPipelineOptions() and calibrate() do,
/// and InvalidArgument for another --pose or, before solving, a data set without tracker
/// poses (withPoses).
SolveOutcome solveDataset(const Dataset& dataset, const SolveOptions& options);

}  // namespace aecal
