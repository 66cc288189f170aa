#pragma once
/// \file
/// What a calibration produces: X, P, scales, uncertainty, diagnostics. Solvers fill it;
/// aecal::io writes and reads it as the canonical result JSON (docs/formats.md).

#include <cmath>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aecal/core/directivity.hpp"
#include "aecal/core/pose_source.hpp"

namespace aecal {

/// How a solver run ended. A solver never throws for "did not converge": it says so here.
struct SolverSummary {
  /// "closed-form", "gd", "dense-lm" or "ceres" (the refinement, by engine), "ransac", "auto"
  std::string solver;
  bool converged = false;  ///< reached its convergence criterion
  int iterations = 0;
  double initial_cost = 0;  ///< solver's own cost at start (see `message` for its units)
  double final_cost = 0;    ///< and at the end
  std::string termination;  ///< short reason: "converged", "max iterations", "rank deficient"
  std::string message;      ///< one human sentence
  double wall_time_s = 0;   ///< [s]
  std::vector<double> cost_history;  ///< cost per iteration, for the report

  /// True when the result can be used as a calibration.
  bool usable() const { return converged; }
};

/// Whether the data determine X, and why not.
struct Observability {
  bool observable = false;
  std::string verdict;                  ///< "observable", "translations only", ...
  std::vector<double> singular_values;  ///< of the (column-scaled) closed-form design matrix
  double condition_number = 0;
  /// sigma_min / sigma_max below which the data count as unobservable (observability.hpp).
  double threshold = 0;
  /// One sentence with the cause, the numbers and what to do.
  std::string message;
};

/// The bounds of the quality gate (aecal/core/gate.hpp; docs/solvers.md "The quality gate").
/// Stored with the result, so `export` and `report` judge a file by the bounds it was solved
/// with.
struct GateCriteria {
  /// Worst predicted image-corner 1-sigma [mm]. 0.8 mm is the paper's best automatic
  /// repeatability (Exp. III, GD from X_1: worst corner 0.80 mm): a calibration less certain
  /// than that is worse than the method's published result.
  double max_corner_sigma_mm = 0.8;
  /// Largest rotation 1-sigma of X [deg]. Inside the image the corner bound is exact (an image
  /// point's error is affine in the point, so its largest is at a corner); this bound guards
  /// what lies beyond the image, such as a needle path or a compounded volume, and catches a
  /// collection whose rotation is barely determined (six small rotations: 24.7 deg). 1.5 deg
  /// moves a point 90 mm from the image origin by 2.4 mm.
  double max_rotation_sigma_deg = 1.5;
  /// Largest ratio of the estimated lateral and axial scales (pixel spacings). A linear probe's
  /// scan-converted image has near-square pixels and an SOS error moves the axial scale by a
  /// few per cent; spacings 2x apart mean wrong units or a failed segmentation.
  double max_scale_ratio = 2.0;
  /// Largest ratio of the noise the residuals show (NoiseModelReport::used_mm) to the stated
  /// sigmas, per axis. The stated sigmas describe the AE's localisation (or what --sigma says);
  /// the example data's residuals are 2.2x them, a poor data set's (6 mm RMS against 0.1 mm) 60x:
  /// 10x means gross errors in units, frames or segmentation, not noise.
  double max_noise_ratio = 10.0;

  /// True when every bound is a positive finite number (the scale ratio >= 1); otherwise `why`
  /// names the field.
  bool isValid(std::string* why = nullptr) const {
    const auto check = [&](const char* name, double v, bool ok, const char* rule) {
      if (std::isfinite(v) && ok) return true;
      if (why) *why = std::string(name) + " = " + std::to_string(v) + " must be " + rule;
      return false;
    };
    return check("max_corner_sigma_mm", max_corner_sigma_mm, max_corner_sigma_mm > 0,
                 "a finite number > 0 mm") &&
           check("max_rotation_sigma_deg", max_rotation_sigma_deg, max_rotation_sigma_deg > 0,
                 "a finite number > 0 deg") &&
           check("max_scale_ratio", max_scale_ratio, max_scale_ratio >= 1,
                 "a finite number >= 1") &&
           check("max_noise_ratio", max_noise_ratio, max_noise_ratio >= 1, "a finite number >= 1");
  }
};

/// Which image noise model the weights, the outlier threshold and the covariance rest on
/// (docs/solvers.md "Noise model").
struct NoiseModelReport {
  /// "estimated": per-axis variance components of the residuals (enough observations);
  /// "stated": the given sigmas (--sigma or the default), the covariance scaled up by the
  /// reduced chi-square when the residuals are larger.
  std::string model = "stated";
  std::string reason;  ///< why this model, one sentence with the numbers
  Eigen::Vector3d stated_mm = Eigen::Vector3d::Zero();  ///< (lateral, elevational, axial) given
  /// The sigmas the covariance assumes (lateral, elevational, axial) [mm]: the estimate, or the
  /// stated ones times the covariance's factor.
  Eigen::Vector3d used_mm = Eigen::Vector3d::Zero();
  /// The weights' sigmas of the final fit [mm] (the stated ones, or the estimate when the fit
  /// was re-run with it): what a resampling of the same fit should use.
  Eigen::Vector3d weights_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d dof = Eigen::Vector3d::Zero();  ///< residual degrees of freedom per axis
  bool resolved = false;  ///< the refinement was re-run with the estimated weights
};

/// Whether the data say the lateral / axial scale of p differs from 1 (a wrong speed of sound,
/// a wrong aperture), tested by the default solve when it does not estimate the scale
/// (docs/solvers.md "Scale test").
struct ScaleTestReport {
  bool tested = false;
  /// One-step (score) estimate of the scales (lateral, axial) and their 1-sigma.
  Eigen::Vector2d scale = Eigen::Vector2d::Ones();
  Eigen::Vector2d sigma = Eigen::Vector2d::Zero();
  Eigen::Vector2d z = Eigen::Vector2d::Zero();  ///< (scale - 1) / sigma per axis
  double statistic = 0;  ///< score statistic, chi-square with 2 dof under scale = 1
  double p_value = 1;
  bool significant = false;        ///< p_value below the test's level: the scale was then estimated
  double implied_sos_m_per_s = 0;  ///< SOS used x axial scale, when significant
  std::string message;             ///< the verdict, with what to do
};

/// A calibration.
struct CalibrationResult {
  /// X: the image frame expressed in the tooltip frame; p in mm (after scaling) maps to tool.
  /// With `pose` Tracker it is marker_T_image, the image in the tracked marker's frame.
  Eigen::Isometry3d tool_T_image = Eigen::Isometry3d::Identity();
  /// P: the AE in the robot base [mm]; with `pose` Tracker, in the tracker's frame.
  Eigen::Vector3d P_base = Eigen::Vector3d::Zero();
  /// Which pose the solve used as B (aecal/core/pose_source.hpp; the result JSON's "pose").
  PoseSource pose = PoseSource::Robot;
  /// Scale of the image point: p_mm = (scale(0) * x, 0, scale(1) * z). 1 when p was in mm and
  /// scale was not estimated; the pixel spacing [mm/px] for pixel data.
  Eigen::Vector2d scale = Eigen::Vector2d::Ones();
  bool scale_estimated = false;
  /// Covariance of X on the tangent space with right perturbation X exp(delta^), delta ordered
  /// (rho [mm], omega [rad]) as in se3.hpp. Absent when not computed.
  std::optional<Eigen::Matrix<double, 6, 6>> covariance_X;
  /// Covariance of P [mm^2].
  std::optional<Eigen::Matrix3d> covariance_P;
  /// Predicted 1-sigma of the four image corners in the tool frame [mm] (norm of per-axis sigma).
  std::optional<Eigen::Vector4d> corner_sigma_mm;
  Observability observability;
  SolverSummary summary;              ///< of the whole pipeline
  std::vector<SolverSummary> stages;  ///< each stage in order (closed form, ransac, ceres, ...)
  std::vector<double> residuals_mm;   ///< |B_i X p_i - P| per observation, input order [mm]
  std::vector<std::size_t> rejected;  ///< 0-based indices of observations rejected as outliers
  std::string input_sha256;           ///< checksum(s) of the input data file(s), if known
  /// What the data's reader repaired or doubts (e.g. rotations projected to SO(3)), one
  /// sentence each; the gate shows them and marks the result amber.
  std::vector<std::string> warnings;
  GateCriteria gate;  ///< the bounds this result is judged by (gate.hpp)
  /// The noise model of the weights and covariance (set by calibrate()'s default solver).
  std::optional<NoiseModelReport> noise_model;
  /// The test of the scales against 1 (set by calibrate() when it did not estimate them).
  std::optional<ScaleTestReport> scale_test;
  /// The AE directivity calibrate() corrected the data for (docs/solvers.md "Directivity
  /// correction"); X holds the correction, so a check corrects its own observations with it.
  /// Absent: the data were solved as recorded.
  std::optional<DirectivityModel> directivity;
};

}  // namespace aecal
