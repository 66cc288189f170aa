#pragma once
/// \file
/// Can a data set determine X? The verdict comes from the singular values of the column-scaled
/// closed-form design (docs/solvers.md "Closed form"); the cause, when it cannot, is named in words
/// from the structure of the data (rotations, AE image positions).
///
/// Design (paper Eq. 3 rearranged, one 3-row block per observation i, 12 unknowns):
///
///     [x_i R_Bi, z_i R_Bi, R_Bi, -I] (c1; c3; t_X; P) = -t_Bi
///
/// c1, c3 are the first and third columns of R_X (times the lateral / axial scale), t_X the
/// translation of X (tool_T_image), P the AE in the base. y_i is 0 for an in-plane point, so
/// the second column of R_X does not enter.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "aecal/core/dataset.hpp"
#include "aecal/core/error.hpp"
#include "aecal/core/result.hpp"

namespace aecal {

/// Thresholds of the observability verdict.
struct ObservabilityOptions {
  /// A data set is observable when sigma_min / sigma_max of the column-scaled design is at
  /// least this. The singular values come from the 12x12 normal matrix, whose eigenvalues are
  /// resolved to about eps * lambda_max, i.e. singular values to sqrt(eps) ~ 1.5e-8 relative:
  /// an exact degeneracy shows up at or below that (measured: 0 to 3e-8 for translations only).
  /// Random tilts of +-30 deg about every axis give ~0.1, +-1 deg ~5e-3 (it grows about as
  /// 0.27 x the rotation spread in rad). 1e-4 flags data whose weakest direction amplifies
  /// noise by more than 1e4, e.g. "translations only" with 0.01 deg of robot orientation noise.
  double min_relative_singular_value = 1e-4;
  /// Structural checks, used to name the cause. Rotations whose relative rotation vectors
  /// all lie within this angle [rad] of zero count as "translations only"; whose second
  /// principal spread is below it, as "about one axis only". 0.2 deg is ten times the robot's
  /// orientation noise (0.01 deg in docs/simulator.md) and far below any useful protocol's
  /// rotations.
  double min_rotation_spread_rad = 0.2 * M_PI / 180.0;
  /// AE image positions whose spread (standard deviation) across / along their principal line
  /// is below this [mm, or px for pixel data] count as "on one line" / "at one position".
  /// 0.1 mm is a quarter pitch of the default 128-element, 38 mm probe.
  double min_point_spread_mm = 0.1;
};

namespace detail {

/// The closed-form design in normal-equation form, accumulated one observation at a time so
/// 10^5 observations need 12x12 storage. Column scaling (to unit column norms) makes the
/// singular values comparable across unknowns in mm, unitless and px.
struct ClosedFormDesign {
  Eigen::Matrix<double, 12, 12> normal = Eigen::Matrix<double, 12, 12>::Zero();  ///< A^T A
  Eigen::Matrix<double, 12, 1> rhs = Eigen::Matrix<double, 12, 1>::Zero();       ///< A^T b
  std::size_t count = 0;
};

/// The 3x12 block A_i and right side b_i of observation `o` (see the file comment).
void designBlock(const Observation& o, Eigen::Matrix<double, 3, 12>& A_i, Eigen::Vector3d& b_i);

/// Throws InvalidArgument naming the first observation with a non-finite pose or point.
void checkFinite(const std::vector<Observation>& observations);

/// sum_i A_i^T A_i and sum_i A_i^T b_i of designBlock(), from the blocks' structure instead of
/// 12 x 3 x 12 products: with G_i = R_i^T R_i (kept exact, not taken as I, so poses read with
/// rounded rotations give the same normal matrix as the products), the 4 x 4 blocks are
///   [x^2 G, xz G, x G, -x R^T; ., z^2 G, z G, -z R^T; ., ., G, -R^T; ., ., ., I] summed,
/// and the right side is (-x R^T t, -z R^T t, -R^T t, t) summed. A quarter of the products'
/// arithmetic; equal to them to rounding (tests/unit/core/solvers/test_closed_form.cpp).
ClosedFormDesign accumulateDesign(const std::vector<Observation>& observations);

/// Spread of the tool orientations: singular values (descending) of the 3xN matrix of
/// rotation vectors log(R_mean^T R_i) / sqrt(N), R_mean the chordal mean [rad, RMS].
Eigen::Vector3d rotationSpreadRad(const std::vector<Observation>& observations);

/// Spread of the AE image points (x, z): standard deviations along and across their
/// principal line (descending), and the spread of z alone [mm or px].
struct PointSpread {
  double along = 0, across = 0, depth = 0;
};

PointSpread pointSpread(const std::vector<Observation>& observations);

/// v with 3 significant digits, as printf's "%.3g" (and an ostream with precision 3) print
/// it: the one number format of the solvers' messages. std::to_chars instead of an
/// ostringstream or snprintf: formatting was 8 % of a 50-observation auto solve (callgrind).
std::string formatNumber(double v);

/// The verdict from an accumulated design; `observations` is only read for naming the cause.
/// `singular_values`: of the column-scaled design, descending (ScaledNormal::singularValues).
Observability assessDesign(std::size_t count, const std::vector<double>& singular_values,
                           const std::vector<Observation>& observations,
                           const ObservabilityOptions& opt);

}  // namespace detail

/// The chordal mean of the image orientations R_i = base_R_tool tool_R_image over
/// `observations`: the rotation nearest (Frobenius) to their sum. With tool_R_image = I, the
/// mean tool orientation.
Eigen::Matrix3d meanImageRotation(const std::vector<Observation>& observations,
                                  const Eigen::Matrix3d& tool_R_image);

/// The observation's image orientation against `base_R_reference_image`, as the rotation vector
/// so3::log(R_ref^T R_i) in that frame's axes: x is the tilt about image x, (x, y) the beam's
/// tilt from the reference beam direction.
Eigen::Vector3d imageRotationFrom(const Observation& observation,
                                  const Eigen::Matrix3d& tool_R_image,
                                  const Eigen::Matrix3d& base_R_reference_image);

/// Whether the closed-form design of `observations` determines X and P, and if not, why.
///
/// Observable iff sigma_min / sigma_max of the column-scaled 3N x 12 design (see the file
/// comment) is at least `opt.min_relative_singular_value`. Fills the singular values
/// (descending, of the scaled design), the condition number sigma_max / sigma_min, the
/// threshold, a short verdict ("observable", "too few observations", "translations only",
/// "rotations about one axis only", "AE points at one depth", "AE points on one line",
/// "AE at one image position", "ill-conditioned") and a sentence with the numbers and what to
/// do. The linear design is the same with and without scale estimation (c1, c3 are free
/// 3-vectors either way), so `estimate_scale` only adds the scale to the message.
/// Never throws for degenerate data; throws InvalidArgument for a non-finite observation.
Observability assessObservability(const std::vector<Observation>& observations, bool estimate_scale,
                                  const ObservabilityOptions& opt);

/// As above with the default thresholds.
Observability assessObservability(const std::vector<Observation>& observations,
                                  bool estimate_scale = false);

}  // namespace aecal
