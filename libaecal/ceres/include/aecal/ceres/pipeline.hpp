#pragma once
/// \file
/// The default way from a data set to a calibration: `calibrate(dataset)`. With the default
/// SolverKind::Auto it needs no initial guess and no luck:
///
///   1. closed form (linear, no guess; MATH.md) — and its observability verdict: data that
///      cannot determine X end here with observability.observable = false, no matrix;
///   2. outlier test: whitened image-frame residuals of the closed form beyond
///      outlier_threshold_sigma (scaled up when the residuals say the noise is larger than the
///      stated sigmas) -> RANSAC over minimal sets of 4 (aecal/core/ransac.hpp) on the rest;
///   3. Ceres refinement (refine.hpp) on the inliers: image-frame, whitened, covariance of X
///      and P, predicted corner sigmas.
///
/// The other solver kinds run one solver alone, for comparison (the paper's GD) or control.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/ceres/refine.hpp"
#include "aecal/core/dataset.hpp"
#include "aecal/core/gradient_descent.hpp"
#include "aecal/core/ransac.hpp"
#include "aecal/core/result.hpp"

namespace aecal {

/// Which solver calibrate() runs.
enum class SolverKind {
  Auto,             ///< closed form -> RANSAC if outliers are suspected -> Ceres + covariance
  ClosedForm,       ///< the linear solver alone (no guess, no covariance)
  GradientDescent,  ///< the paper's GD on SE(3) from the initial guess (no scale)
  Ceres,            ///< Ceres refinement from the initial guess (+ covariance), no RANSAC
};

/// Where the iterative solvers start.
enum class InitKind {
  Identity,    ///< X = I (the paper's default guess; P = mean of B_i p_i)
  ClosedForm,  ///< the closed-form solution (default)
  Given,       ///< PipelineOptions::initial_tool_T_image (e.g. from the taught poses)
};

/// When SolverKind::Auto runs RANSAC.
enum class OutlierPolicy {
  WhenSuspected,  ///< if a closed-form residual exceeds the threshold (default)
  Always,
  Never,
};

/// Names as the CLI spells them: "auto", "closed-form", "gd", "ceres".
const char* toString(SolverKind kind);
/// Inverse of toString(SolverKind); nullopt for an unknown name.
std::optional<SolverKind> solverKindFromString(std::string_view name);

/// Options of calibrate().
struct PipelineOptions {
  SolverKind solver = SolverKind::Auto;
  /// Start of GD and Ceres. For Auto, InitKind::Given adds a second Ceres run from the guess
  /// and the lower cost wins (the closed-form start is always tried).
  InitKind init = InitKind::ClosedForm;
  Eigen::Isometry3d initial_tool_T_image = Eigen::Isometry3d::Identity();  ///< for Given
  /// Estimate the lateral and axial scale of p (SOS error). Always on for pixel data sets.
  bool estimate_scale = false;
  /// Ceres stage: residual frame, noise sigmas, robust loss, covariance. Its estimate_scale
  /// and probe are taken from this struct and the data set.
  RefineOptions refine;
  OutlierPolicy outliers = OutlierPolicy::WhenSuspected;
  /// Outlier test on the closed form's whitened residual norm [sigmas] (chi_3 at 99.9 %).
  double outlier_threshold_sigma = kChi3Sigma999;
  /// RANSAC stage; its sigma, threshold and estimate_scale are set from this struct.
  RansacOptions ransac;
  GdOptions gd;  ///< GradientDescent stage
  /// The quality gate's bounds, stored in the result (aecal/core/gate.hpp).
  GateCriteria gate;

  /// True when every field is usable; otherwise `why` (if given) says which and why.
  bool isValid(std::string* why = nullptr) const;
};

/// Calibrates `dataset` (see the file comment). The result's `summary` describes the whole
/// run (solver "auto", "closed-form", "gd" or "ceres"), `stages` each step in order,
/// `residuals_mm` every observation in input order, `rejected` the observations RANSAC left
/// out, `warnings` the data set's, `gate` options.gate. Unobservable data: observability.observable = false, summary.converged = false,
/// termination "unobservable", X identity, nothing else filled. Never throws for bad data or
/// non-convergence; throws InvalidArgument for invalid options (e.g. GD on pixel data).
CalibrationResult calibrate(const Dataset& dataset, const PipelineOptions& options = {});

/// Robust estimate of how much larger the noise is than `sigma` says: the median of the
/// whitened residual norms of `result` divided by 1.5382, the median of a chi distribution
/// with 3 DOF (so 1 when the sigmas are right and there are < 50 % outliers).
double noiseScaleFactor(const std::vector<Observation>& observations,
                        const CalibrationResult& result, const NoiseSigmas& sigma);

}  // namespace aecal
