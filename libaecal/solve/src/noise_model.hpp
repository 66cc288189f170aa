#pragma once
// Private to aecal::solve: the noise model and the scale test of calibrate() (docs/solvers.md
// "Noise model", "Scale test"), used by pipeline.cpp and defined in noise_model.cpp.

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

#include "aecal/core/dataset.hpp"
#include "aecal/core/directivity.hpp"
#include "aecal/core/probe.hpp"
#include "aecal/core/result.hpp"
#include "aecal/core/uncertainty.hpp"
#include "aecal/solve/refine.hpp"

namespace aecal::detail {

/// An estimated sigma below this fraction of the stated one is taken as that (noise-free data:
/// the weights keep the stated proportions instead of rounding noise's).
constexpr double kNoiseFloor = 1e-3;

using Matrix11 = Eigen::Matrix<double, 11, 11>;

/// Per-axis sigmas of the image-frame residuals of `r` for the outlier test [mm], and their
/// degrees of freedom: a first robust estimate (1.4826 x median |e_a|, the normal's MAD
/// factor), then the RMS per axis over the observations whose norm whitened by it is within
/// 4.03 (the core; the MAD alone has only ~40 % of the RMS's efficiency), each times
/// sqrt(m / (m - k/3)) for the fitted parameters (m core observations); floored at
/// kNoiseFloor of the stated sigma and at `floor_mm` (quantisationFloorMm).
struct TestSigmas {
  NoiseSigmas sigma;
  double dof = 0;
};

TestSigmas robustAxisSigmas(const std::vector<Observation>& obs, const CalibrationResult& r,
                            double k_params, const NoiseSigmas& stated,
                            const Eigen::Vector3d& floor_mm);

/// H^-1 of the leading K x K block (K = 9 or 11) with the rank test of refine.cpp's covariance
/// (eigenvalues lambda_min / lambda_max >= 1e-14), zero-padded to 11 x 11, or nullopt.
/// Fixed-size: a dynamic-size eigensolver costs ~3x as much here.
template <int K>
std::optional<Matrix11> invertChecked(const Matrix11& H) {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, K, K>> es(H.topLeftCorner<K, K>());
  if (es.info() != Eigen::Success) return std::nullopt;
  const Eigen::Matrix<double, K, 1> l = es.eigenvalues();
  if (!(l(K - 1) > 0) || !(l(0) > 1e-14 * l(K - 1))) return std::nullopt;
  Matrix11 out = Matrix11::Zero();
  out.topLeftCorner<K, K>() =
      es.eigenvectors() * l.cwiseInverse().asDiagonal() * es.eigenvectors().transpose();
  return out;
}

/// The noise components at one solution (one pass over the observations), for the k = 9 or
/// 11 fitted parameters.
struct Components {
  NoiseComponents c;
  int k = 9;
  double n = 0;
  std::optional<Matrix11> H_inv;                         // k x k block, zero elsewhere
  Eigen::Vector3d redundancy = Eigen::Vector3d::Zero();  // per axis: n - trace(H^-1 M_a)

  /// `invert` false: no H^-1 (no covariance; redundancy n - k/3), for the stated model.
  Components(NoiseComponents components, int k_params, bool invert = true)
      : c(std::move(components)), k(k_params), n(static_cast<double>(c.n)) {
    const Matrix11 H = c.M[0] + c.M[1] + c.M[2];
    if (invert) H_inv = k == 11 ? invertChecked<11>(H) : invertChecked<9>(H);
    for (int a = 0; a < 3; ++a) {
      redundancy[a] = H_inv ? n - (*H_inv).cwiseProduct(c.M[a]).sum() : n - k / 3.0;
    }
  }
  Components(const std::vector<Observation>& obs, const CalibrationResult& at,
             const RefineOptions& ro, int k_params, bool invert = true)
      : Components(noiseComponents(obs, at, ro), k_params, invert) {}

  /// Variance-component estimate of the sigmas [mm], given the weights `w` the solution used:
  /// sigma_a^2 = w_a^2 sum_i (e_ia / w_a)^2 / redundancy_a (Helmert / Foerstner).
  Eigen::Vector3d estimate(const NoiseSigmas& w) const {
    Eigen::Vector3d s;
    for (int a = 0; a < 3; ++a) {
      s[a] = w.vector()[a] * std::sqrt(c.sum_sq[a] / std::max(0.5, redundancy[a]));
      s[a] = std::max(s[a], kNoiseFloor * w.vector()[a]);
    }
    return s;
  }

  /// Covariance of the k parameters (zero-padded) when the noise is `ratio` times the
  /// weights' sigmas per axis: H^-1 (sum_a ratio_a^2 M_a) H^-1 (the sandwich; H^-1 when
  /// ratio = 1).
  std::optional<Matrix11> covariance(const Eigen::Vector3d& ratio) const {
    if (!H_inv) return std::nullopt;
    Matrix11 A = Matrix11::Zero();
    for (int a = 0; a < 3; ++a) A += ratio[a] * ratio[a] * c.M[a];
    const Matrix11 HA = H_inv->lazyProduct(A);
    return Matrix11(HA.lazyProduct(*H_inv));
  }
};

/// The elevational shift [mm] the paper's directivity gives each observation's TC peak when
/// nothing corrects it, 2 (1 - kDirectivityAtCutoff) sigma_b^2 theta_x /
/// (kDirectivityCutoffRad^2 z rel) (the mid-plane systematic's uncorrected directivity term),
/// with the image orientation R_image; all 0 with fewer than 3 usable TC profiles (not a
/// searched collection). The outlier test allows it on top of the elevational sigma: a tilted
/// observation of an uncorrected collection is that far off the plane by design.
std::vector<double> uncorrectedDirectivityShiftMm(const std::vector<Observation>& obs,
                                                  const Eigen::Matrix3d& R_image);

/// The mid-plane systematic of observations placed on the image mid-plane by a TC-peak
/// search (docs/solvers.md "Mid-plane systematic"): errors shared by every observation of a
/// collection, which leave no residual and so are not in comp.covariance(). Three consider
/// parameters, each an elevational offset pattern over the observations:
///  - a common offset and
///  - an offset growing with depth, both of the size the TC profiles themselves show (the
///    fitted peak of each recorded profile against where its search stopped: the mean and the
///    depth slope over the collection, each with its standard error);
///  - the AE's directivity moving the TC peak off the geometric mid-plane: with `corrected`
///    (the observations' y already moved by it), the correction's own uncertainty, its
///    pattern times a_sigma / a; without, the whole shift of an AE with the paper's
///    directivity, 2 (1 - kDirectivityAtCutoff) sigma_b^2 theta / (kDirectivityCutoffRad^2 z)
///    for a probe tilted by theta about image x (sigma_b the beam width fitted to the
///    profile).
/// Each pattern a moves the parameters by H^-1 J^T W a; the covariance adds sigma^2 of that
/// outer product. nullopt with fewer than 3 usable profiles (then the data did not come from a
/// search, or it recorded too little).
struct MidPlaneSystematic {
  Matrix11 covariance = Matrix11::Zero();     ///< to add to comp.covariance()
  int profiles = 0;                           ///< profiles that entered the estimate
  double offset_mm = 0, offset_sigma_mm = 0;  ///< common elevational offset and its sigma
  double slope = 0, slope_sigma = 0;          ///< its growth with depth [mm/mm]
  double coupling_mm = 0;  ///< the directivity term's size for a 1 rad tilt, mean over obs
  std::string text;        ///< one clause for the noise-model line
};

std::optional<MidPlaneSystematic> midPlaneSystematic(const std::vector<Observation>& obs,
                                                     const CalibrationResult& at,
                                                     const RefineOptions& ro,
                                                     const Components& comp,
                                                     const DirectivityCorrection* corrected);

/// The readings' resolution floor for the estimated sigmas [mm] (lateral, elevational, axial;
/// 0 where there is none; docs/solvers.md "Noise model"). An AE's lateral position is read on
/// the element grid, x = pitch (ES - (n + 1) / 2), and its depth, when the board reports whole
/// samples, on the sample grid, z = 1000 DLY sos / f_s. Rounding to a grid of step q errs by
/// up to q / 2, with sd q / sqrt(12) over positions spread across a step. Observations that
/// revisit a position (a protocol's targets) share its rounding: X absorbs it, the residuals
/// do not show it, and the next position (a check's, a new collection's) rounds afresh. So
/// where every observation's coordinate lies on the probe's grid (within 1e-3 of a step; a
/// continuous coordinate passes for 3 observations with probability 1e-8), the floor on that
/// axis is q / sqrt(12).
Eigen::Vector3d quantisationFloorMm(const std::vector<Observation>& obs,
                                    const ProbeGeometry& probe);

/// Water temperature [C] whose speed of sound (Marczak 1997) is `sos`, if within 0..74 C
/// (where the formula rises monotonically).
std::optional<double> waterTemperatureForSos(double sos);
/// v with `decimals` decimals (std::to_chars).
std::string fixed(double v, int decimals);
/// "lateral A, elevational B, axial C mm".
std::string sigmaText(const Eigen::Vector3d& s);
/// The score test of scale = (1, 1) (docs/solvers.md "Scale test"; noise_model.cpp).
ScaleTestReport scaleTest(const NoiseComponents& c, const Eigen::Vector3d& ratio, double alpha);
/// The scale test's verdict in words; `t.scale`, `t.sigma`, `t.z` are the final estimate's
/// when the scale was then estimated.
std::string scaleMessage(ScaleTestReport& t, double alpha, const ProbeGeometry& probe);

}  // namespace aecal::detail
