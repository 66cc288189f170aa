#pragma once
/// \file
/// The default way from a data set to a calibration: `calibrate(dataset)`. With the default
/// SolverKind::Auto it needs no initial guess and no luck:
///
///   1. closed form (linear, no guess; docs/math.md) — and its observability verdict: data that
///      cannot determine X end here with observability.observable = false, no matrix;
///   2. outlier test: more large whitened image-frame residuals of the closed form than
///      chance predicts at this n (outlierEvidence, binomial tail; the sigmas estimated per
///      axis from the residuals when there are enough) -> RANSAC over minimal sets of 4
///      (aecal/core/ransac.hpp) on the rest;
///   3. refinement (refine.hpp) on the inliers: image-frame, whitened, covariance of X
///      and P, predicted corner sigmas;
///   4. noise model: with enough observations the per-axis noise is estimated from the
///      residuals (variance components), the weights re-solved when they were off, and the
///      covariance taken under the estimate; the scales tested against 1 and estimated when
///      the data reject 1 (docs/solvers.md "Noise model", "Scale test").
///
/// The other solver kinds run one solver alone, for comparison (the paper's GD) or control.

#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "aecal/core/dataset.hpp"
#include "aecal/core/gradient_descent.hpp"
#include "aecal/core/ransac.hpp"
#include "aecal/core/result.hpp"
#include "aecal/solve/refine.hpp"

namespace aecal {

/// Which solver calibrate() runs.
enum class SolverKind {
  Auto,             ///< closed form -> RANSAC if outliers are suspected -> refinement + covariance
  ClosedForm,       ///< the linear solver alone (no guess, no covariance)
  GradientDescent,  ///< the paper's GD on SE(3) from the initial guess (no scale)
  /// The refinement alone from the initial guess (+ covariance), no RANSAC; which
  /// implementation runs is RefineOptions::engine (dense LM by default, or Ceres).
  Refine,
  /// 0.1's name of Refine (CHANGELOG.md), kept through 0.2. It never meant the Ceres engine:
  /// that is RefineOptions::engine = RefineEngine::Ceres.
  Ceres [[deprecated("use SolverKind::Refine (the engine is RefineOptions::engine)")]] = Refine,
};

/// Where the iterative solvers start.
enum class InitKind {
  Identity,    ///< X = I (the paper's default guess; P = mean of B_i p_i)
  ClosedForm,  ///< the closed-form solution (default)
  Given,       ///< PipelineOptions::initial_tool_T_image (e.g. from the taught poses)
};

/// When SolverKind::Auto runs RANSAC.
enum class OutlierPolicy {
  /// when the closed form has more large residuals than chance predicts at this n
  /// (outlierEvidence(), ransac.hpp; default)
  WhenSuspected,
  Always,
  Never,
};

/// Which image noise model the auto solver's weights, outlier threshold and covariance use
/// (docs/solvers.md "Noise model").
enum class NoiseMode {
  /// Estimated from the residuals when there are at least min_noise_dof residual degrees of
  /// freedom per axis (n - k/3, k = 9 or 11 parameters), else the stated sigmas. Default.
  Auto,
  Estimated,  ///< always estimated (a warning in the reason when the dof are few)
  Stated,     ///< RefineOptions::sigma as given (the covariance scaled up, never down)
};

/// Names as the CLI spells them: "auto", "closed-form", "gd", "refine".
const char* toString(SolverKind kind);
/// Inverse of toString(SolverKind), also taking 0.1's "ceres" for "refine"; nullopt for an
/// unknown name.
std::optional<SolverKind> solverKindFromString(std::string_view name);
/// "auto", "estimated", "stated".
const char* toString(NoiseMode mode);
std::optional<NoiseMode> noiseModeFromString(std::string_view name);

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
  /// RANSAC's inlier threshold on the whitened residual norm [sigmas] (chi_3 at 99.9 %).
  double outlier_threshold_sigma = kChi3Sigma999;
  /// Outliers are suspected when the closed form's residuals hold more large values than
  /// chance predicts at this n with probability below this (outlierEvidence(), ransac.hpp).
  double outlier_alpha = 1e-3;
  /// Noise model of the auto solver; RefineOptions::sigma is the prior / the stated model.
  NoiseMode noise = NoiseMode::Auto;
  /// Fewest residual degrees of freedom per image axis for NoiseMode::Auto to estimate the
  /// noise: with 8 the estimated sigma is within about +-25 % (1 / sqrt(2 dof)).
  double min_noise_dof = 8.0;
  /// The auto solver tests the lateral and axial scale against 1 when it does not estimate
  /// them, and estimates them when the test rejects 1 at this level (docs/solvers.md).
  bool test_scale = true;
  double scale_test_alpha = 1e-3;
  /// The auto solver estimates the AE's directivity from the TC profiles of a searched
  /// collection and moves each observation's AE off the image plane by the shift it gives
  /// the TC peak, then re-solves (docs/solvers.md "Directivity correction"); false keeps
  /// y = 0 and counts the whole shift as uncertainty.
  bool correct_directivity = true;
  /// RANSAC stage; its sigma, threshold and estimate_scale are set from this struct.
  RansacOptions ransac;
  GdOptions gd;  ///< GradientDescent stage
  /// The quality gate's bounds, stored in the result (aecal/core/gate.hpp).
  GateCriteria gate;

  /// True when every field is usable; otherwise `why` (if given) says which and why.
  bool isValid(std::string* why = nullptr) const;
};

/// Calibrates `dataset` (see the file comment). The result's `summary` describes the whole
/// run (solver "auto", "closed-form", "gd", or the refine engine's name), `stages` each step,
/// `residuals_mm` every observation in input order, `rejected` the observations RANSAC left
/// out, `warnings` the data set's, `gate` options.gate. Unobservable data: observability.observable
/// = false, summary.converged = false, termination "unobservable", X identity, nothing else filled.
/// Never throws for bad data or non-convergence; throws InvalidArgument for invalid options (e.g.
/// GD on pixel data).
CalibrationResult calibrate(const Dataset& dataset, const PipelineOptions& options = {});

/// Robust estimate of how much larger the noise is than `sigma` says: the median of the
/// whitened residual norms of `result` divided by 1.5382, the median of a chi distribution
/// with 3 DOF (so 1 when the sigmas are right and there are < 50 % outliers).
double noiseScaleFactor(const std::vector<Observation>& observations,
                        const CalibrationResult& result, const NoiseSigmas& sigma);

}  // namespace aecal
